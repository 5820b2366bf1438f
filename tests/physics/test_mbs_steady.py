"""The steady multibody / quasi-static factor (railwind_ros/physics/mbs/steady.py) and its use."""

from __future__ import annotations

import math

import numpy as np
import pytest

from railwind_ros.physics.mbs import steady
from railwind_ros.physics.params import ParameterError


def test_the_factor_never_lowers_a_ratio_and_is_linear_between_table_speeds() -> None:
    f = steady.SteadyFactor(np.array([0.0, 10.0, 20.0]), np.array([1.06, 1.02, 0.95]))
    assert f.at(0.0) == pytest.approx(1.06)
    assert f.at(5.0) == pytest.approx(1.04)
    assert f.at(10.0) == pytest.approx(1.02)
    assert f.at(20.0) == pytest.approx(1.0) and f.at(50.0) == pytest.approx(1.0)  # 0.95: never below 1
    assert np.allclose(f.at(np.array([0.0, 12.0, 99.0])), [1.06, 1.006, 1.0])
    for v in (-1.0, 0.0, 3.3, 10.0, 12.0, 19.99, 20.0, 50.0):  # the plain-float form is the same function
        assert f.at_speed(v) == pytest.approx(float(f.at(max(v, 0.0))), rel=1e-12)


@pytest.mark.parametrize(("speeds", "factor"), [([0.0], [1.0]), ([1.0, 2.0], [1.0, 1.0]), ([0.0, 0.0], [1.0, 1.0]),
                                            ([0.0, 5.0], [1.0, math.nan]), ([0.0, 5.0], [1.0, -1.0]),
                                            ([0.0, 5.0], [1.0])])
def test_a_malformed_table_is_refused(speeds: list[float], factor: list[float]) -> None:
    with pytest.raises(ParameterError):
        steady.SteadyFactor(np.array(speeds), np.array(factor))


def test_a_vehicle_file_without_the_section_has_no_factor_and_a_bad_one_is_refused(tmp_path: object) -> None:
    from pathlib import Path

    from railwind_ros.data import data_path

    src = data_path("vehicles", "e233.yaml").read_text(encoding="utf-8")
    head = src[: src.index("# --- multibody_steady")]
    plain = Path(str(tmp_path)) / "plain.yaml"
    plain.write_text(head, encoding="utf-8")
    assert steady.load_steady_factor(str(plain)) is None
    bad = Path(str(tmp_path)) / "bad.yaml"
    bad.write_text(head + "multibody_steady:\n  source: x\n  train_speed: {unit: kg, values: [0, 1]}\n"
                   "  factor: {unit: '1', values: [1, 1]}\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="train_speed"):
        steady.load_steady_factor(str(bad))


def test_the_e233_table_holds_the_multibody_model_of_today() -> None:
    """The stored factors are what the model gives now: not below a recomputation at three speeds
    (a changed model without `railwind steady-factor --write` fails here), and not padded above it
    by more than the spread over tracks, yaws and levels the table's maximum covers (about 0.01)."""
    table = steady.load_steady_factor("e233")
    assert table is not None and "railwind steady-factor" in table.source
    speeds_kmh = (5.0, 27.5, 60.0)  # a table speed, a midpoint (linear reading), one where the factor is below 1
    got = steady.steady_factor_table("e233", [v / 3.6 for v in speeds_kmh],
                                     conditions=[steady.CONDITIONS[1]], levels=(0.9,), yaws_rad=(math.pi / 2,))
    stored = np.interp(np.array(speeds_kmh) / 3.6, table.speeds_mps, table.factor)
    print("stored", stored, "recomputed", got.factor)
    assert np.all(stored >= got.factor - 1e-4), (stored, got.factor)
    assert np.all(stored <= got.factor + 0.015), (stored, got.factor)
    # the direction the predictor relies on: above 1 at walking pace, below at line speed
    assert table.factor[0] > 1.03 and table.factor[-1] < 0.95


def test_the_steady_multibody_ratio_is_the_quasi_static_one_where_the_models_agree_in_kind() -> None:
    """At the field-test curve, 30 km/h, the wind that makes the quasi-static D 0.9 gives the
    multibody's steady D within a few per cent of it (Fig. 18's "approach constant values")."""
    u, d_qsa, d_mbs = steady.steady_ratios("e233", 30 / 3.6, 0.9, math.pi / 2, steady.CONDITIONS[1])
    assert d_qsa == pytest.approx(0.9, abs=1e-4)
    assert 20.0 < u < 60.0
    assert 0.95 < d_mbs / d_qsa < 1.06
