"""Tests of Appendix B anemometer processing: Eq. (B1), Eq. (B2) batch and streaming, crosswind."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railwind_ros.errors import RailwindError
from railwind_ros.physics.anemometer import (
    GustError,
    SiteCorrection,
    StreamingGust3s,
    crosswind,
    crosswind_of,
    gust_3s,
    spatial_average,
    spatial_average_of,
    window_counts,
    wrap_angle,
    wrap_angle_of,
)


def test_eq_b1_spatial_average_is_rms_of_three_anemometers() -> None:
    u = np.array([[3.0, 10.0], [4.0, 10.0], [12.0, 10.0]])
    got = spatial_average(u, axis=0)
    assert got[0] == pytest.approx(math.sqrt((9 + 16 + 144) / 3), rel=1e-15)
    assert got[1] == pytest.approx(10.0, rel=1e-15)


def test_eq_b1_spatial_average_is_not_below_arithmetic_mean() -> None:
    rng = np.random.default_rng(1)
    u = rng.uniform(0, 30, size=(3, 500))
    assert (spatial_average(u, axis=0) >= u.mean(axis=0) - 1e-12).all()


def test_eq_b2_three_second_gust_matches_six_sample_mean_at_2hz() -> None:
    rng = np.random.default_rng(2)
    t = np.arange(0, 60, 0.5)  # 2 Hz, as the field test
    u = rng.uniform(0, 25, t.size)
    g = gust_3s(t, u)
    counts = window_counts(t)
    assert (counts[5:] == 6).all()
    for k in range(5, t.size):
        # Eq. (B2): mean of u(t - 3 + i/2), i = 1..6
        six = [u[np.argmin(abs(t - (t[k] - 3 + i / 2)))] for i in range(1, 7)]
        assert g[k] == pytest.approx(sum(six) / 6, abs=1e-12)


def test_eq_b2_window_is_trailing_and_partial_at_start() -> None:
    t = np.arange(10) * 0.5
    u = np.arange(10, dtype=float)
    g = gust_3s(t, u)
    assert g[0] == 0.0
    assert g[1] == pytest.approx(0.5)
    assert g[9] == pytest.approx(np.mean(u[4:10]))


def test_eq_b2_irregular_timestamps_use_samples_of_last_three_seconds() -> None:
    t = np.array([0.0, 0.3, 1.9, 2.95, 3.2, 6.0])
    u = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    g = gust_3s(t, u)
    assert g[4] == pytest.approx(np.mean([2.0, 3.0, 4.0, 5.0]))  # 0.0 is older than 3.2 - 3
    assert g[5] == pytest.approx(np.mean([5.0, 6.0]))  # 3.2 and 6.0 are in (3.0, 6.0]


def test_gust_3s_several_anemometers_along_leading_axis() -> None:
    t = np.arange(20) * 0.5
    u = np.vstack([np.full(20, 5.0), np.arange(20, dtype=float)])
    g = gust_3s(t, u)
    assert g.shape == (2, 20)
    np.testing.assert_allclose(g[0], 5.0)
    np.testing.assert_allclose(g[1], gust_3s(t, u[1]))


@pytest.mark.parametrize(
    ("speeds", "match"),
    [
        ([1.0, math.nan, 2.0], "not a finite"),
        ([1.0, -0.5, 2.0], "negative"),
        ([1.0, 91.0, 2.0], "plausibility"),
    ],
)
def test_bad_speed_raises_clear_gust_error(speeds: list[float], match: str) -> None:
    with pytest.raises(GustError, match=match):
        gust_3s([0.0, 0.5, 1.0], speeds)


def test_non_monotone_time_raises_gust_error_naming_sample() -> None:
    with pytest.raises(GustError, match="not strictly increasing at sample 2"):
        gust_3s([0.0, 0.5, 0.5], [1.0, 2.0, 3.0])
    assert issubclass(GustError, RailwindError)


def test_length_mismatch_raises() -> None:
    with pytest.raises(GustError, match="samples"):
        gust_3s([0.0, 0.5], [1.0, 2.0, 3.0])


def _stream(t: np.ndarray, u: np.ndarray, **kw: float) -> np.ndarray:
    s = StreamingGust3s(**kw)
    out = []
    for ti, ui in zip(t, u, strict=False):
        assert s.push(ti, ui)
        out.append(s.current().gust_mps)
    return np.array(out)


def test_streaming_and_batch_agree_to_1e12_on_long_20hz_record() -> None:
    rng = np.random.default_rng(3)
    t = np.arange(20_000) * 0.05 + 1.47e9  # epoch-like times
    u = np.abs(15 + 5 * rng.standard_normal(t.size))
    diff = np.max(np.abs(_stream(t, u, nominal_rate_hz=20.0) - gust_3s(t, u)))
    assert diff < 1e-12


@settings(deadline=None, max_examples=40)
@given(
    dts=st.lists(st.floats(0.01, 2.0), min_size=1, max_size=80),
    speeds=st.lists(st.floats(0.0, 90.0), min_size=80, max_size=80),
    window_s=st.floats(0.2, 5.0),
)
def test_streaming_and_batch_agree_for_irregular_times(
    dts: list[float], speeds: list[float], window_s: float
) -> None:
    t = np.cumsum(dts)
    u = np.array(speeds[: t.size])
    got = _stream(t, u, window_s=window_s)
    assert np.max(np.abs(got - gust_3s(t, u, window_s=window_s))) < 1e-12


def test_streaming_bad_sample_is_excluded_and_counted() -> None:
    s = StreamingGust3s(nominal_rate_hz=2.0)
    good = [(0.5 * k, 10.0) for k in range(1, 7)]
    for t, v in good[:3]:
        assert s.push(t, v)
    assert not s.push(1.6, math.nan)
    assert not s.push(1.7, -1.0)
    assert not s.push(1.8, 120.0)
    assert not s.push(1.0, 10.0)  # earlier than the last accepted sample
    for t, v in good[3:]:
        assert s.push(t, v)
    w = s.current()
    assert w.gust_mps == 10.0
    assert w.samples_used == 6
    assert not w.degraded
    assert s.rejected == 4
    assert s.rejected_by_reason == {
        "not_finite": 1,
        "negative": 1,
        "too_high": 1,
        "time_not_increasing": 1,
    }


def test_streaming_window_with_too_few_samples_is_degraded() -> None:
    s = StreamingGust3s(nominal_rate_hz=2.0, min_fraction=0.8)
    for k in range(1, 7):
        s.push(0.5 * k, 5.0 + k)
    assert not s.current().degraded
    # 4 s later with no new sample: the window is empty and says so
    w = s.current(7.0)
    assert w.samples_used == 0
    assert w.degraded
    # a dropout leaves 4 of 6 samples: 4 < 0.8 * 6 -> degraded, not silently averaged
    s2 = StreamingGust3s(nominal_rate_hz=2.0, min_fraction=0.8)
    for k in range(1, 7):
        s2.push(0.5 * k, math.nan if k in (2, 3) else 9.0)
    w2 = s2.current()
    assert w2.samples_used == 4
    assert w2.degraded
    assert w2.gust_mps == 9.0


def test_streaming_estimates_rate_when_not_given() -> None:
    s = StreamingGust3s()
    for k in range(1, 40):
        s.push(0.05 * k, 3.0)
    assert s.nominal_rate_hz == pytest.approx(20.0)
    assert s.current().degraded  # 39 samples < 0.8 * 60: the window is not yet full
    for k in range(40, 100):
        s.push(0.05 * k, 3.0)
    assert not s.current().degraded


def test_streaming_instantaneous_max_tracks_window() -> None:
    s = StreamingGust3s(nominal_rate_hz=1.0)
    vals = [1.0, 8.0, 2.0, 3.0, 1.0, 0.5]
    maxima = []
    for k, v in enumerate(vals):
        s.push(float(k), v)
        maxima.append(s.current().instantaneous_max_mps)
    assert maxima == [1.0, 8.0, 8.0, 8.0, 3.0, 3.0]


def test_crosswind_component_and_beta_w_conventions() -> None:
    # wind from the east, train heading north: wind from the right, beta_w = +90 deg
    c, b = crosswind(10.0, math.radians(90), 0.0)
    assert b == pytest.approx(math.pi / 2)
    assert c == pytest.approx(10.0)
    # head wind
    c, b = crosswind(10.0, math.radians(30), math.radians(30))
    assert b == pytest.approx(0.0)
    assert c == pytest.approx(0.0, abs=1e-12)
    # wind from the west, heading north: from the left
    c, b = crosswind([10.0, 5.0], math.radians(270), 0.0)
    np.testing.assert_allclose(b, -math.pi / 2)
    np.testing.assert_allclose(c, [-10.0, -5.0])


def test_site_correction_factors_of_section_3_2() -> None:
    site = SiteCorrection(height_factor=0.8, coefficient_factor_left=0.7)
    assert site.wind_at_vehicle(25.0) == pytest.approx(20.0)
    np.testing.assert_allclose(site.coefficient_factor([math.pi / 2, -math.pi / 2]), [1.0, 0.7])
    with pytest.raises(GustError):
        SiteCorrection(height_factor=-1.0)
    src = "Ishihara et al., Section 3.2"
    loaded = SiteCorrection.from_mapping(
        {
            "height_factor": {"value": 0.8, "unit": "1", "source": src},
            "coefficient_factor_left": {"value": 0.7, "unit": "1", "source": src},
        }
    )
    assert loaded == site


@settings(deadline=None, max_examples=50)
@given(
    dts=st.lists(st.floats(0.05, 1.5), min_size=2, max_size=60),
    speeds=st.lists(st.floats(0.0, 90.0), min_size=60, max_size=60),
)
def test_eq_b2_gust_lies_between_window_min_and_max(dts: list[float], speeds: list[float]) -> None:
    t = np.cumsum(dts)
    u = np.array(speeds[: t.size])
    g = gust_3s(t, u)
    for k in range(t.size):
        inside = (t > t[k] - 3.0 + 1e-6) & (t <= t[k])
        assert u[inside].min() - 1e-12 <= g[k] <= u[inside].max() + 1e-12


# --- the streaming estimator's plain-float forms equal the array forms ------------------------
speeds_ok = st.floats(0.0, 90.0)
angles = st.floats(-20.0, 20.0)


@settings(max_examples=300, deadline=None)
@given(st.lists(speeds_ok, min_size=1, max_size=8))
def test_spatial_average_of_floats_is_eq_b1(speeds: list[float]) -> None:
    assert spatial_average_of(speeds) == pytest.approx(float(spatial_average(np.array(speeds))), rel=1e-12, abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(speeds_ok, angles, angles)
def test_crosswind_of_floats_is_crosswind(u: float, direction: float, bearing: float) -> None:
    cw, beta = crosswind(u, direction, bearing)
    got_cw, got_beta = crosswind_of(u, direction, bearing)
    assert got_beta == pytest.approx(float(beta), abs=1e-12)
    assert got_cw == pytest.approx(float(cw), abs=1e-9)
    assert -math.pi < got_beta <= math.pi


@pytest.mark.parametrize("a", [-math.pi, math.pi, 3 * math.pi, 0.0, -0.0, 1e-300, -7.5, 2 * math.pi])
def test_wrap_angle_of_float_is_wrap_angle(a: float) -> None:
    assert wrap_angle_of(a) == float(wrap_angle(a))


@pytest.mark.parametrize("speeds", [[], [math.nan], [-1.0, 3.0], [91.0], [math.inf]])
def test_spatial_average_of_bad_floats_raises_as_eq_b1(speeds: list[float]) -> None:
    with pytest.raises(GustError):
        spatial_average(np.array(speeds) if speeds else np.zeros((0,)))
    with pytest.raises(GustError):
        spatial_average_of(speeds)


@pytest.mark.parametrize("args", [(math.nan, 1.0, 0.0), (-1.0, 1.0, 0.0), (95.0, 1.0, 0.0), (10.0, math.inf, 0.0),
                                  (10.0, 1.0, math.nan)])
def test_crosswind_of_bad_floats_raises_as_crosswind(args: tuple[float, float, float]) -> None:
    with pytest.raises(GustError):
        crosswind(*args)
    with pytest.raises(GustError):
        crosswind_of(*args)
