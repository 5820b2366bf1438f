"""The site gust estimator (the gust node's core) against the batch Eqs. (B1)-(B2)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from railwind_ros.monitoring.site import load_site
from railwind_ros.physics.anemometer import gust_3s, spatial_average
from railwind_ros.physics.site_gust import (
    QUALITY_DEGRADED,
    QUALITY_INVALID,
    QUALITY_OK,
    STATUS_FAILED,
    SiteGustEstimator,
)


@pytest.fixture
def site():
    return load_site("field-test")


def _feed(est, t, speeds, dirs):
    out = []
    for k in range(t.size):
        for i, a in enumerate(est.site.anemometers):
            out += est.add(a.sensor_id, float(t[k]), float(speeds[i, k]), float(dirs[i, k]))
    return out


def test_streamed_site_gust_equals_batch_eq_b2_on_reference_and_eq_b1_over_sensors(site) -> None:
    rng = np.random.default_rng(1)
    t = np.arange(400) * 0.5
    speeds = np.abs(rng.normal(15, 4, size=(3, t.size)))
    dirs = np.full_like(speeds, math.radians(350))
    k = site.correction.height_factor
    ref = [a.sensor_id for a in site.anemometers].index(site.reference_sensor)
    # without the cross-check: exactly Eq. (B2) on the reference
    plain = _feed(SiteGustEstimator(dataclasses.replace(site, cross_check=False), nominal_rate_hz=2.0), t, speeds, dirs)
    np.testing.assert_allclose([g.gust_3s_mps for g in plain], k * gust_3s(t, speeds[ref]), rtol=0, atol=1e-12)
    # with it (the default): Eq. (B2) on the reference, raised to the 2-out-of-3 vote
    est = SiteGustEstimator(site, nominal_rate_hz=2.0)
    out = _feed(est, t, speeds, dirs)
    assert [g.t_s for g in out] == pytest.approx(list(t))
    each = np.array([k * gust_3s(t, speeds[i]) for i in range(3)])
    voted = np.sort(each, axis=0)[1]  # second highest of three
    np.testing.assert_allclose([g.gust_3s_mps for g in out], np.maximum(each[ref], voted), rtol=0, atol=1e-12)
    np.testing.assert_allclose([g.spatial_average_mps for g in out], k * spatial_average(speeds, axis=0), atol=1e-12)
    # from the sixth sample on the window is full (six samples at 2 Hz) and the estimate OK
    assert all(g.samples_used == 6 and g.quality == QUALITY_OK for g in out[6:])


def test_crosswind_of_a_northerly_wind_on_an_eastbound_track_is_from_the_left(site) -> None:
    t = np.arange(20) * 0.5
    speeds = np.full((3, t.size), 10.0)
    dirs = np.full_like(speeds, 0.0)  # from due north; track runs east (bearing 90 deg)
    g = _feed(SiteGustEstimator(site, nominal_rate_hz=2.0), t, speeds, dirs)[-1]
    assert g.beta_w_rad == pytest.approx(-math.pi / 2)
    assert g.crosswind_mps == pytest.approx(-8.0)  # 10 m/s x height factor 0.8, from the left


def test_silent_sensor_degrades_and_all_failed_is_never_ok(site) -> None:
    est = SiteGustEstimator(site, nominal_rate_hz=2.0)
    t = np.arange(40) * 0.5
    out = []
    for k in range(t.size):
        for a in site.anemometers:
            if a.sensor_id == "a3" and t[k] > 5.0:
                continue  # a3 goes silent
            out += est.add(a.sensor_id, float(t[k]), 12.0, 0.0)
    late = [g for g in out if g.t_s > 5.0 + site.sensor_timeout_s + 0.5]
    assert late and all(g.quality == QUALITY_DEGRADED and "silent: a3" in g.quality_detail for g in late)
    assert all(g.sensors_reporting == 2 for g in late)


def test_reference_sensor_failing_uses_the_largest_other_gust(site) -> None:
    est = SiteGustEstimator(site, nominal_rate_hz=2.0)
    out = []
    for k in range(30):
        tk = k * 0.5
        out += est.add("a1", tk, 10.0, 0.0)
        out += est.add("a2", tk, 30.0, 0.0, STATUS_FAILED)  # reported failed: never used
        out += est.add("a3", tk, 14.0, 0.0)
    g = out[-1]
    assert g.gust_3s_mps == pytest.approx(14.0 * 0.8)
    assert g.quality == QUALITY_DEGRADED
    assert est.rejections()["sensor_status"] == 30


def test_bad_samples_are_counted_not_used(site) -> None:
    est = SiteGustEstimator(site, nominal_rate_hz=2.0)
    assert est.add("a2", 0.0, float("nan"), 0.0) == []
    assert est.add("a2", 0.5, -3.0, 0.0) == []
    assert est.add("zz", 0.5, 3.0, 0.0) == []
    r = est.rejections()
    assert r["not_finite"] == 1 and r["negative"] == 1 and r["unknown_sensor"] == 1


def test_invalid_when_no_sample_in_any_window(site) -> None:
    est = SiteGustEstimator(site, nominal_rate_hz=2.0)
    est.add("a1", 0.0, 5.0, 0.0)
    g = est._estimate(100.0, ["a1"])  # far later: the window is empty
    assert g.quality == QUALITY_INVALID and math.isnan(g.gust_3s_mps)


def test_one_sensor_clock_jumping_ahead_neither_silences_the_others_nor_bursts(site) -> None:
    est = SiteGustEstimator(site, nominal_rate_hz=2.0, resync_after=5)
    out = []
    for k in range(80):
        tk = k * 0.5
        out += est.add("a1", tk + (3600.0 if 10 <= tk < 20 else 0.0), 10.0, 0.0)
        out += est.add("a2", tk, 10.0, 0.0)
        out += est.add("a3", tk, 10.0, 0.0)
    assert len(out) == 80 and max(g.t_s for g in out) == pytest.approx(39.5)  # no burst of estimates 1 h ahead
    assert all(g.quality != QUALITY_INVALID and g.sensors_reporting >= 2 for g in out)
    assert est.rejections()["resyncs"] == 1  # a1 came back to the right time and was restarted on it
    assert out[-1].quality == QUALITY_OK and out[-1].sensors_reporting == 3


def test_a_start_up_burst_does_not_set_the_window_size_of_a_sensor_with_a_declared_rate(site) -> None:
    """Ingest's rate limit lets a full token bucket through at start-up, then thins a sensor that
    sends faster than its declared rate to the limit. Probed from the first 8 intervals, the burst's
    0.1 s made every later window "few samples" for good: a site DEGRADED, its trains fail-safe,
    for a whole multi-host test. The declared rate (2 Hz here) sets the count instead."""
    assert all(a.sample_rate_hz == 2.0 for a in site.anemometers)
    est = SiteGustEstimator(site)  # no rate given: the site file's
    t = [0.1 * k for k in range(1, 10)]  # the burst, 10 Hz
    t += [t[-1] + k / 3.0 for k in range(1, 60)]  # then 3 Hz, what the limit lets through
    out = []
    for tk in t:
        for a in site.anemometers:
            out += est.add(a.sensor_id, tk, 12.0, 0.0)
    late = [g for g in out if g.t_s > t[9] + 4.0]
    assert late and all(g.quality == 0 for g in late), {g.quality_detail for g in late}
    # with the probe (no declared rate) the same feed stays DEGRADED: what the test above guards against
    probed = SiteGustEstimator(dataclasses.replace(site, anemometers=tuple(
        dataclasses.replace(a, sample_rate_hz=None) for a in site.anemometers)))
    out = []
    for tk in t:
        for a in site.anemometers:
            out += probed.add(a.sensor_id, tk, 12.0, 0.0)
    assert all(g.quality != 0 for g in out if g.t_s > t[9] + 4.0)
