"""The gust forecast (railwind_ros/monitoring/forecast.py), its statistics core (physics/wind_stats.py) and its
calibration on the real Iowa records (railwind_ros/analysis/forecast_calibration.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from railwind_ros.monitoring.forecast import (
    ForecastParams,
    davenport_mean_peak_factor,
    forecast_max_gust,
    gust_process,
    horizon_s,
    load_forecast_params,
    peak_quantile,
    site_wind_stats,
)
from railwind_ros.monitoring.site import load_site
from railwind_ros.physics.params import ParameterError
from railwind_ros.physics.wind_stats import WindStats


def test_streaming_statistics_match_numpy_over_the_trailing_window() -> None:
    rng = np.random.default_rng(1)
    t = np.arange(0, 1500, 0.5)
    u = 20 + 4 * rng.standard_normal(t.size)
    st = WindStats(600.0)
    for ti, ui in zip(t, u, strict=True):
        st.add_sample(ti, ui)
        st.add_gust(ti, ui + 1.0)
    s = st.snapshot(t[-1])
    sel = t >= t[-1] - 600.0
    assert s.window_s == pytest.approx(600.0)
    assert s.mean_speed_mps == pytest.approx(u[sel].mean(), rel=1e-12)
    assert s.std_speed_mps == pytest.approx(u[sel].std(ddof=1), rel=1e-9)
    assert s.max_gust_3s_mps == pytest.approx(u[sel].max() + 1.0)


def test_statistics_reject_backwards_and_bad_samples_and_report_short_windows() -> None:
    st = WindStats(600.0)
    assert math.isnan(st.snapshot(0.0).mean_speed_mps)
    st.add_sample(10.0, 5.0)
    for t, u in ((9.0, 100.0), (11.0, math.nan), (12.0, -1.0), (math.inf, 3.0)):
        st.add_sample(t, u)
    st.add_sample(20.0, 7.0)
    s = st.snapshot(20.0)
    assert st.rejected == 4
    assert (s.samples, s.mean_speed_mps, s.window_s) == (2, 6.0, 10.0)


def test_site_statistics_use_the_reference_sensor_after_the_height_factor() -> None:
    site = load_site("field-test")
    ss = site_wind_stats(site)
    ss.add_reading("a1", 1.0, 50.0)
    ss.add_reading("a2", 1.0, 10.0)
    ss.add_reading("a2", 1.5, 20.0, status=2)  # FAILED: not used
    s = ss.add_gust(1.5, 8.0)
    assert s.mean_speed_mps == pytest.approx(8.0) and s.samples == 1 and s.max_gust_3s_mps == 8.0


def test_peak_quantile_grows_with_the_horizon_and_with_confidence() -> None:
    assert peak_quantile(0.0, 0.5) == pytest.approx(0.0, abs=1e-6)  # no time: the level now, Gaussian median
    xs = [peak_quantile(nh, 0.01) for nh in (0.1, 1, 10, 100)]
    assert xs == sorted(xs)
    assert peak_quantile(10, 0.01) > peak_quantile(10, 0.1) > peak_quantile(10, 0.5)
    # large nu H: the Gumbel limit sqrt(2 ln(nu H / -ln(1-p)))
    assert peak_quantile(1e4, 0.1) == pytest.approx(math.sqrt(2 * math.log(1e4 / -math.log(0.9))), rel=0.01)
    assert davenport_mean_peak_factor(2.0) != davenport_mean_peak_factor(2.0)  # NaN below e
    assert davenport_mean_peak_factor(600 * 0.1) == pytest.approx(
        math.sqrt(2 * math.log(60)) + 0.5772 / math.sqrt(2 * math.log(60)), rel=1e-5
    )


def test_moving_average_reduces_the_variance_more_at_higher_wind() -> None:
    p = ForecastParams()
    k5, nu5 = gust_process(5.0, p)
    k30, nu30 = gust_process(30.0, p)
    assert 0 < k30 < k5 < 1  # a 3-s average of a faster (shorter time-scale) flow is smoother
    assert 0 < nu5 < nu30 < 1 / 3.0 + 0.05


def test_forecast_is_never_below_the_current_gust_and_absent_without_statistics() -> None:
    p = ForecastParams()
    kw = {
        "stats_window_s": 600.0,
        "mean_speed_mps": 15.0,
        "std_speed_mps": 3.0,
        "max_gust_window_mps": 22.0,
        "horizon": 40.0,
    }
    fc = forecast_max_gust(p, gust_now_mps=16.0, **kw)
    assert fc.forecast_gust_mps > 16.0 and fc.gust_mps == fc.forecast_gust_mps and fc.exceedance_probability == 0.01
    hi = forecast_max_gust(p, gust_now_mps=40.0, **kw)
    assert hi.gust_mps == 40.0  # the current gust is a floor
    for bad in ({"stats_window_s": 30.0}, {"mean_speed_mps": math.nan}, {"std_speed_mps": math.nan}):
        none = forecast_max_gust(p, gust_now_mps=16.0, **{**kw, **bad})
        assert math.isnan(none.forecast_gust_mps) and none.gust_mps == 16.0
    for forged in (
        {"mean_speed_mps": 1e9},
        {"std_speed_mps": math.inf},
        {"mean_speed_mps": -3.0},
        {"horizon": math.nan},
        {"max_gust_window_mps": 1e12},
    ):
        f = forecast_max_gust(p, gust_now_mps=16.0, **{**kw, **forged})  # never a crash, never below the gust
        assert f.gust_mps >= 16.0
    longer = forecast_max_gust(p, gust_now_mps=16.0, **{**kw, "horizon": 130.0})
    assert longer.forecast_gust_mps > fc.forecast_gust_mps
    # an observed window maximum above what the model expects widens the forecast (safe side)
    wild = forecast_max_gust(p, gust_now_mps=16.0, **{**kw, "max_gust_window_mps": 40.0})
    assert wild.forecast_gust_mps > fc.forecast_gust_mps


def test_horizon_runs_until_the_tail_has_left_plus_the_margin() -> None:
    p = ForecastParams(alert_margin_s=30.0, section_length_m=40.0, train_length_m=200.0)
    assert horizon_s(p, 90.0, 24.0) == pytest.approx(90 + 240 / 24 + 30)
    assert horizon_s(p, -5.0, 24.0, 100.0) == pytest.approx(140 / 24 + 30)  # already arriving: from now
    assert horizon_s(p, 10.0, 0.0) == p.max_horizon_s  # a standing train: capped


def test_site_files_carry_sourced_forecast_parameters() -> None:
    fp = load_forecast_params(load_site("field-test"))
    assert fp is not None and fp.exceedance_probability == 0.01 and fp.section_length_m == 40.0
    assert load_forecast_params(load_site("model-test")) is None
    with pytest.raises(ParameterError):
        ForecastParams(exceedance_probability=1.5)


def test_calibration_on_the_real_iowa_records() -> None:
    """The fraction of 40-s horizons whose observed largest 3-s gust exceeds the forecast lies in the
    99 % Clopper-Pearson interval of the nominal exceedance probability, at every probability."""
    from railwind_ros.analysis.forecast_calibration import REALDATA, calibrate, load_iowa

    if not REALDATA.is_dir():
        pytest.skip(f"real records not found at {REALDATA}")
    rows = calibrate(load_iowa(), horizon=40.0)
    assert all(r.n >= 70 for r in rows)
    for r in rows:
        assert r.ok, f"p = {r.p}: {r.exceeded}/{r.n} exceeded, 99 % interval [{r.ci_low:.3f}, {r.ci_high:.3f}]"


def test_every_record_channel_is_loaded_and_reported_beside_the_test_set() -> None:
    """All 17 record channels (5 sonics, 12 cups) load with their heights and rates; the bench's
    rows on them are reported with the interval verdict, never as a goal met or missed."""
    from railwind_ros.analysis.forecast_calibration import REALDATA, load_iowa
    from railwind_ros.bench.policies import EVERY_RECORD_HORIZONS_S, _every_record_rows

    if not REALDATA.is_dir():
        pytest.skip(f"real records not found at {REALDATA}")
    test_set = load_iowa()
    every = load_iowa(every_cup=True)
    assert [c.name for c in every[: len(test_set)]] == [c.name for c in test_set]
    assert len(every) == 17 and len({c.name for c in every}) == 17
    assert sorted({c.height_m for c in every}) == [5.0, 10.0, 20.0, 40.0, 80.0, 120.0]
    cups = [c for c in every if c.name.startswith("cup")]
    assert len(cups) == 12 and all(c.rate_hz == 1.0 and c.t_s.size == 600 for c in cups)
    assert all(np.nanmax(c.speed_mps) < 20.0 and np.nanmin(c.speed_mps) >= 0.0 for c in cups)
    rows = _every_record_rows()
    assert len(rows) == 3 * len(EVERY_RECORD_HORIZONS_S)
    for r in rows:
        assert r["met"] is None and isinstance(r["inside_interval"], bool)
        assert 0.0 <= r["ours"] <= 1.0 and r["repeats"] > 0
