"""The predictor's core: quasi-static ratio per train at a site, direction of travel, safe speed."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railwind_ros.monitoring.prediction import METHOD_QUASI_STATIC, PredictionError, Predictor
from railwind_ros.monitoring.site import load_site
from railwind_ros.physics.qsa import wheel_unloading_in_wind
from railwind_ros.physics.vehicle import load_vehicle


@pytest.fixture
def site():
    return load_site("field-test")


def test_prediction_is_the_quasi_static_ratio_with_the_sites_curve_ground_and_side_factor(site) -> None:
    p = Predictor(site).predict("e233", 25.0, +1, 22.0, -math.pi / 2)  # northerly: from the left of UP
    d = wheel_unloading_in_wind(load_vehicle("e233"), 22.0, 25.0, yaw_rad=math.pi / 2, ground="embankment",
                                curve_radius_m=600.0, cant_m=0.085, coefficient_factor=0.7).d_static
    assert p.d_static == pytest.approx(float(d), abs=1e-3)  # read from the train's table
    exact = Predictor(site, tables=False).predict("e233", 25.0, +1, 22.0, -math.pi / 2)
    assert exact.d_static == pytest.approx(float(d), rel=1e-12)
    assert p.daf == 1.0 and p.d_dynamic == p.d_static and p.method == METHOD_QUASI_STATIC


def test_a_down_train_sees_a_head_wind_as_a_tail_wind(site) -> None:
    pred = Predictor(site)
    up = pred.predict("e233", 25.0, +1, 20.0, math.radians(30))
    down = pred.predict("e233", 25.0, -1, 20.0, math.radians(30))
    assert up.beta_rad == pytest.approx(math.radians(30))
    assert abs(down.beta_rad) == pytest.approx(math.radians(150))
    assert up.d_static > down.d_static  # a head-wind component adds to the relative wind


def test_safe_speed_is_where_the_ratio_reaches_the_limit(site) -> None:
    pred = Predictor(site, limit=0.9)
    p = pred.predict("e233", 30.0, +1, 26.0, math.pi / 2)
    assert 0 < p.safe_speed_mps < 30.0
    at = pred.predict("e233", p.safe_speed_mps, +1, 26.0, math.pi / 2)
    assert at.d_dynamic == pytest.approx(0.9, abs=2e-3)
    calm = pred.predict("e233", 10.0, +1, 3.0, math.pi / 2)
    assert math.isnan(calm.safe_speed_mps)  # far inside the limit: not computed
    assert Predictor(site, safe_speed_from=0.0).predict(
        "e233", 30.0, +1, 3.0, math.pi / 2
    ).safe_speed_mps == pytest.approx(load_vehicle("e233").max_speed_mps)
    storm = pred.predict("e233", 10.0, +1, 60.0, math.pi / 2)
    assert storm.safe_speed_mps == 0.0


def test_bad_input_is_refused(site) -> None:
    pred = Predictor(site)
    with pytest.raises(PredictionError, match="vehicle type 'tgv'"):
        pred.predict("tgv", 10.0, 1, 10.0, 0.0)
    with pytest.raises(PredictionError):
        pred.predict("e233", -1.0, 1, 10.0, 0.0)
    with pytest.raises(PredictionError):
        pred.predict("e233", 10.0, 1, math.nan, 0.0)
    with pytest.raises(PredictionError):
        Predictor(site, limit=1.5)


def test_higher_wind_never_lowers_the_predicted_ratio(site) -> None:
    pred = Predictor(dataclasses.replace(site, curve_radius_m=math.inf, cant_m=0.0))
    d = [pred.predict("e233", 20.0, 1, u, math.pi / 2).d_dynamic for u in np.linspace(0, 35, 15)]
    assert all(np.diff(d) >= -1e-12)


def test_tunnel_exit_applies_eq_35_with_eqs_39_40_and_the_vehicles_eigen_dynamics() -> None:
    from railwind_ros.monitoring.prediction import METHOD_QUASI_STATIC_DAF, vehicle_dynamics
    from railwind_ros.physics.daf import paper_coefficients

    site = load_site("tunnel-exit")
    f_n, zeta = vehicle_dynamics("e233")
    assert f_n == pytest.approx(0.451, rel=0.02) and zeta == pytest.approx(0.2354, rel=1e-3)
    a, b = paper_coefficients(f_n, zeta)
    pred = Predictor(site)
    v = 120 / 3.6
    p = pred.predict("e233", v, 1, 16.0, math.pi / 2)
    dt = (site.gust_duration_m + load_vehicle("e233").body_length_m) / v
    assert p.method == METHOD_QUASI_STATIC_DAF
    assert p.daf == pytest.approx(math.exp(-a * dt**b) + 1, rel=1e-12)
    assert p.d_dynamic == pytest.approx(p.d_static * p.daf, rel=1e-12)
    assert Predictor(site, tables=False).predict("e233", v, 1, 16.0, math.pi / 2).daf == pytest.approx(p.daf, rel=1e-12)
    assert pred.predict("e233", 0.0, 1, 16.0, math.pi / 2).daf == 1.0  # standstill: no amplification


@settings(max_examples=150, deadline=None)
@given(wind=st.floats(0.0, 59.0), beta=st.floats(-math.pi, math.pi), speed=st.sampled_from([5.0, 22.0, 33.0]),
       direction=st.sampled_from([-1, 1]), name=st.sampled_from(["field-test", "tunnel-exit"]))
def test_table_lookup_agrees_with_the_direct_quasi_static_analysis(wind, beta, speed, direction, name) -> None:
    site = _SITES[name]
    fast = _PRED[name][0].predict("e233", speed, direction, wind, beta)
    exact = _PRED[name][1].predict("e233", speed, direction, wind, beta)
    assert fast.d_dynamic == pytest.approx(exact.d_dynamic, abs=2e-3)
    assert site.site_id


_SITES = {n: load_site(n) for n in ("field-test", "tunnel-exit")}
_PRED = {n: (Predictor(s), Predictor(s, tables=False)) for n, s in _SITES.items()}


_PRED_ALL = {n: (Predictor(s, safe_speed_from=0.0), Predictor(s, tables=False, safe_speed_from=0.0))
             for n, s in _SITES.items()}


@settings(max_examples=150, deadline=None)
@given(wind=st.floats(0.0, 59.0), beta=st.floats(-math.pi, math.pi), speed=st.sampled_from([5.0, 22.0, 33.0]),
       direction=st.sampled_from([-1, 1]), name=st.sampled_from(["field-test", "tunnel-exit"]))
def test_safe_speed_from_the_speed_table_agrees_with_the_direct_search(wind, beta, speed, direction, name) -> None:
    # the table's rows are interpolated in wind (0.2 m/s) and yaw (1.5 deg); measured on 600 random
    # cases the safe speeds differ by at most 0.013 m/s (0.05 km/h), below any speed board's step
    fast = _PRED_ALL[name][0].predict("e233", speed, direction, wind, beta).safe_speed_mps
    exact = _PRED_ALL[name][1].predict("e233", speed, direction, wind, beta).safe_speed_mps
    assert fast == pytest.approx(exact, abs=0.05, nan_ok=True)  # NaN: D < 0 (the curve loads the windward side)


def test_a_train_faster_than_its_vehicle_or_a_wind_beyond_the_table_is_searched_directly(site) -> None:
    v_max = load_vehicle("e233").max_speed_mps
    for speed, wind in ((v_max + 5.0, 25.0), (20.0, 65.0)):
        fast = Predictor(site, safe_speed_from=0.0).predict("e233", speed, +1, wind, math.pi / 2)
        exact = Predictor(site, tables=False, safe_speed_from=0.0).predict("e233", speed, +1, wind, math.pi / 2)
        assert fast.safe_speed_mps == exact.safe_speed_mps


def test_at_low_speed_the_ratio_carries_the_multibody_steady_factor_and_its_safe_speed_holds_under_both_models(
        site, monkeypatch) -> None:
    """A storm the field-test site's trains must crawl through: the recommended speed keeps the
    multibody's steady ratio within the limit too, where the quasi-static analysis alone did not
    (its multibody ratio was above the limit: the knife edge of the hand-made storm bag)."""
    import railwind_ros.monitoring.prediction as prediction
    from railwind_ros.physics.mbs import steady

    table = steady.load_steady_factor("e233")
    beta_w = -math.pi / 2  # northerly: the site's 0.7 coefficient side, a crosswind
    pred = Predictor(site, limit=0.9)
    p = pred.predict("e233", 80 / 3.6, +1, 40.0, beta_w)
    assert 0 < p.safe_speed_mps < 45 / 3.6, p.safe_speed_mps * 3.6
    at = pred.predict("e233", p.safe_speed_mps, +1, 40.0, beta_w)
    assert at.steady_factor == pytest.approx(float(table.at(p.safe_speed_mps))) and at.steady_factor > 1.01
    assert at.d_dynamic == pytest.approx(at.d_static * at.steady_factor, rel=1e-12)
    assert at.d_dynamic == pytest.approx(0.9, abs=2e-3)
    track = steady.Condition(site.ground, site.curve_radius_m, site.cant_m)
    factor = float(site.correction.coefficient_factor(beta_w))
    d_mbs = steady.multibody_steady_ratio("e233", 40.0, p.safe_speed_mps, math.pi / 2, track, factor)
    # without the factor (the quasi-static analysis alone) the recommendation is faster, and the
    # multibody puts it over the limit
    monkeypatch.setattr(prediction, "steady_factor", lambda name: None)
    qsa_only = Predictor(site, limit=0.9).predict("e233", 80 / 3.6, +1, 40.0, beta_w)
    d_mbs_qsa_only = steady.multibody_steady_ratio("e233", 40.0, qsa_only.safe_speed_mps, math.pi / 2, track, factor)
    print(f"safe speed {p.safe_speed_mps * 3.6:.1f} km/h (multibody D {d_mbs:.4f}); quasi-static alone "
          f"{qsa_only.safe_speed_mps * 3.6:.1f} km/h (multibody D {d_mbs_qsa_only:.4f})")
    assert d_mbs <= 0.9 + 1e-3
    assert qsa_only.safe_speed_mps > p.safe_speed_mps and d_mbs_qsa_only > 0.9


def test_at_line_speed_the_steady_factor_is_one(site) -> None:
    p = Predictor(site).predict("e233", 100 / 3.6, +1, 20.0, -math.pi / 2)
    assert p.steady_factor == 1.0 and p.d_dynamic == p.d_static
