"""Tests of the aerodynamic tables and the quasi-steady forces, Eqs. (7)-(9)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from railwind_ros.physics.aero import AeroError, AeroTable, available_tables, quasi_steady_forces
from railwind_ros.physics.params import ParameterError


def test_bundled_tables_load_with_sources() -> None:
    names = available_tables()
    assert {"model-103-flat", "e233-flat", "e233-embankment"} <= set(names)
    for name in names:
        vehicle, ground = name.rsplit("-", 1)
        table = AeroTable.load(vehicle, ground)
        assert table.vehicle == vehicle
        assert table.ground == ground
        assert all(table.sources[k] for k in ("c_s", "c_l", "c_m"))


def test_interpolation_passes_through_table_points_and_does_not_overshoot() -> None:
    t = AeroTable.load("e233", "flat")
    c_s, c_l, c_m = t.coefficients(np.array(t.beta_rad))
    np.testing.assert_allclose(c_s, t.c_s, atol=1e-12)
    np.testing.assert_allclose(c_l, t.c_l, atol=1e-12)
    np.testing.assert_allclose(c_m, t.c_m, atol=1e-12)
    fine = np.linspace(0, math.pi / 2, 2001)
    s, _, _ = t.coefficients(fine)
    assert s.max() <= max(t.c_s) + 1e-12
    assert s.min() >= min(t.c_s) - 1e-12
    assert (np.diff(s) >= -1e-12).all()  # monotone table -> monotone curve (PCHIP)


def test_wind_from_the_left_mirrors_side_force_and_moment_not_lift() -> None:
    t = AeroTable.load("model-103", "flat")
    right = t.coefficients(math.radians(70))
    left = t.coefficients(math.radians(-70))
    assert left[0] == pytest.approx(-right[0])
    assert left[1] == pytest.approx(right[1])
    assert left[2] == pytest.approx(-right[2])
    behind = t.coefficients(math.radians(110))  # fore-aft symmetry
    assert behind[0] == pytest.approx(right[0])


def test_eq7_to_eq9_forces_by_hand_for_paper_model_vehicle() -> None:
    t = AeroTable.load("model-103", "flat")
    v_a, beta = math.hypot(8.8, 9.8 / 3.6), math.atan2(8.8, 9.8 / 3.6)
    c_s, c_l, c_m = (float(c) for c in t.coefficients(beta))
    f_s, f_l, m_r = quasi_steady_forces(t, v_a, beta, side_area_m2=0.513, height_m=0.263)
    q = 0.5 * 1.225 * 0.513 * v_a**2
    assert f_s == pytest.approx(q * c_s, rel=1e-14)
    assert f_l == pytest.approx(q * c_l, rel=1e-14)
    assert m_r == pytest.approx(q * c_m * 0.263, rel=1e-14)
    f_s2, _, _ = quasi_steady_forces(
        t, v_a, beta, side_area_m2=0.513, height_m=0.263, air_density_kg_m3=1.2
    )
    assert f_s2 == pytest.approx(f_s * 1.2 / 1.225)


def test_forces_are_vectorised_and_grow_with_wind() -> None:
    t = AeroTable.load("e233", "embankment")
    v = np.linspace(0, 40, 9)
    f_s, _f_l, m_r = quasi_steady_forces(
        t, v, np.full(9, math.pi / 2), side_area_m2=51.1, height_m=2.62
    )
    assert f_s.shape == (9,)
    assert (np.diff(f_s) > 0).all()
    assert (np.diff(m_r) > 0).all()


def test_missing_table_and_bad_input_raise_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(AeroError, match="available"):
        AeroTable.load("e233", "viaduct")
    t = AeroTable.load("e233", "flat")
    with pytest.raises(AeroError):
        t.coefficients(math.nan)
    with pytest.raises(AeroError):
        quasi_steady_forces(t, -1.0, 0.5, side_area_m2=51.1, height_m=2.62)
    with pytest.raises(AeroError):
        quasi_steady_forces(t, 1.0, 0.5, side_area_m2=0.0, height_m=2.62)
    bad = tmp_path / "x-flat.yaml"
    bad.write_text(
        "vehicle: x\nground: flat\nbeta: {unit: deg, values: [0, 90]}\n"
        "c_s: {values: [0, 1]}\nc_l: {values: [0, 1], source: s}\n"
        "c_m: {values: [0, 1], source: s}\n"
    )
    with pytest.raises(ParameterError, match="no source"):
        AeroTable.from_file(bad)
    bad.write_text(
        "vehicle: x\nground: flat\nbeta: {unit: kg, values: [0, 90]}\n"
        "c_s: {values: [0, 1], source: s}\nc_l: {values: [0, 1], source: s}\n"
        "c_m: {values: [0, 1], source: s}\n"
    )
    with pytest.raises(ParameterError, match="angle"):
        AeroTable.from_file(bad)


def test_pieces_from_the_disk_cache_are_scipys_pchip_and_a_bad_cache_is_recomputed(tmp_path: Path,
                                                                                     monkeypatch) -> None:
    """The coefficients come from scipy's PchipInterpolator the first time and from the cache after
    (no ``scipy.interpolate`` import at start-up); both equal scipy at any angle, and a damaged or
    unwritable cache only costs the computation."""
    from scipy.interpolate import PchipInterpolator

    from railwind_ros.physics import aero

    monkeypatch.setenv("RAILWIND_CACHE_DIR", str(tmp_path / "cache"))
    cold = AeroTable.load("e233", "flat")
    files = list((tmp_path / "cache").glob("pchip-v1-*.npy"))
    assert len(files) == 1
    warm = AeroTable.load("e233", "flat")
    b = np.asarray(cold.beta_rad)
    a = np.random.default_rng(7).uniform(b[0], b[-1], 5000)
    a[:b.size] = b  # the table points themselves
    for t in (cold, warm):
        got = t.coefficients(a)
        for k, g in zip(("c_s", "c_l", "c_m"), got, strict=True):
            np.testing.assert_allclose(g, PchipInterpolator(b, np.asarray(getattr(t, k)))(a), rtol=0, atol=1e-13)
    files[0].write_bytes(b"\x93NUMPY garbage")  # damaged
    np.testing.assert_array_equal(AeroTable.load("e233", "flat").coefficients(a)[0], cold.coefficients(a)[0])
    assert np.load(files[0]).shape == (3, 4, b.size - 1)  # rewritten whole
    (tmp_path / "ro").write_text("a file where the cache folder should be")
    monkeypatch.setenv("RAILWIND_CACHE_DIR", str(tmp_path / "ro"))
    np.testing.assert_array_equal(AeroTable.load("e233", "flat").coefficients(a)[2], cold.coefficients(a)[2])
    other = aero.pchip_pieces((0.0, 1.0, 2.0), ((0.0, 1.0, 0.0),))
    assert other.shape == (1, 4, 2)


def test_a_tampered_or_foreign_cache_is_not_read(tmp_path: Path, monkeypatch) -> None:
    """A hostile tester's cache: coefficients halved, a bump between two table points with the knot
    values kept, a file others can write. None is read: each load gives scipy's curve again."""
    from railwind_ros.physics import aero

    monkeypatch.setenv("RAILWIND_CACHE_DIR", str(tmp_path / "cache"))
    good = AeroTable.load("e233", "flat")
    (path,) = (tmp_path / "cache").glob("pchip-v1-*.npy")
    assert path.stat().st_mode & 0o777 == 0o600
    b = np.asarray(good.beta_rad)
    a = np.linspace(b[0], b[-1], 997)
    want = good.coefficients(a)
    pieces = np.load(path)
    x, ys = b, np.stack([np.asarray(good.c_s), np.asarray(good.c_l), np.asarray(good.c_m)])
    assert aero.pieces_consistent(x, ys, pieces)
    h = np.diff(x)
    bump = pieces.copy()
    bump[0, 1, 3] -= 40.0  # a dip in C_S on the 4th interval ...
    bump[0, 0, 3] += 40.0 / h[3]  # ... that keeps both knot values
    assert abs(np.polyval(bump[0, :, 3], h[3]) - ys[0, 4]) < 1e-9
    for forged in (pieces * 0.5, bump):
        assert not aero.pieces_consistent(x, ys, forged)
        np.save(path, forged)
        path.chmod(0o600)
        got = AeroTable.load("e233", "flat").coefficients(a)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_allclose(g, w, rtol=0, atol=1e-13)
        assert aero.pieces_consistent(x, ys, np.load(path))  # rewritten with scipy's pieces
    np.save(path, pieces * 0.5)
    path.chmod(0o666)  # a file anyone could have written: not read, whatever it holds
    np.testing.assert_allclose(AeroTable.load("e233", "flat").coefficients(a)[0], want[0], rtol=0, atol=1e-13)


def test_scipys_pchip_of_every_bundled_table_passes_the_cache_check() -> None:
    """Otherwise every load would recompute (the cache would never be used)."""
    from scipy.interpolate import PchipInterpolator

    from railwind_ros.physics import aero

    for name in aero.available_tables():
        t = AeroTable.load(*name.split("-", 1))
        x = np.asarray(t.beta_rad)
        ys = np.stack([np.asarray(t.c_s), np.asarray(t.c_l), np.asarray(t.c_m)])
        pieces = np.stack([PchipInterpolator(x, y).c for y in ys])
        assert aero.pieces_consistent(x, ys, pieces), name
