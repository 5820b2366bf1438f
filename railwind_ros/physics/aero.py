"""Aerodynamic coefficient tables and quasi-steady wind forces, Eqs. (7)-(9).

``F_S = 1/2 rho A C_S(beta) v_a^2`` (Eq. 7), ``F_L = 1/2 rho A C_L(beta) v_a^2`` (Eq. 8),
``M_R = 1/2 rho A C_M(beta) v_a^2 H0`` (Eq. 9), with A the side area of the car body and H0 its
height. The coefficient curves come from ``railwind_ros/data/aero/<vehicle>-<ground>.yaml``::

    vehicle: e233
    ground: flat
    fore_aft_symmetric: true      # C(180 deg - beta) = C(beta): allows beta beyond the table
    beta: {unit: deg, values: [0, 10, ..., 90]}
    c_s: {values: [...], source: "..."}
    c_l: {values: [...], source: "..."}
    c_m: {values: [...], source: "..."}

and are interpolated with a shape-preserving cubic (``scipy.interpolate.PchipInterpolator``),
which is smooth, passes through every table point and never overshoots between them. Its pieces
(the cubic's coefficients on every table interval) are kept on disk by the table's content
(``$RAILWIND_CACHE_DIR``, else ``$XDG_CACHE_HOME/railwind`` or ``~/.cache/railwind``), so a process that
meets a table it has met before evaluates them with numpy and never imports ``scipy.interpolate``
(about 0.5 s of a command's start-up, issue 16); an unwritable or damaged cache only costs that time,
and a cache file another user could write, or whose pieces do not pass through the table as a
shape-preserving cubic (:func:`pieces_consistent`), is not read.
Wind from the left (``beta < 0``) mirrors the car: ``C_S`` and ``C_M`` change sign, ``C_L`` does
not.
"""

from __future__ import annotations

import hashlib
import math
import os
import stat
from contextlib import suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from railwind_ros.data import data_path
from railwind_ros.errors import RailwindError
from railwind_ros.physics.params import ParameterError, load_yaml, to_si

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

#: Air density at 15 degC, 101.325 kPa [kg/m^3] (ISO 2533 standard atmosphere, sea level).
AIR_DENSITY_KG_M3 = 1.225


class AeroError(RailwindError, ValueError):
    """An aerodynamic table is malformed, missing, or asked outside its range."""


def _table(
    doc: dict[str, Any], key: str, where: str, *, n: int | None = None
) -> tuple[list[float], str]:
    node = doc.get(key)
    if not isinstance(node, dict) or "values" not in node:
        raise ParameterError(f"{where}: {key}: expected {{values: [...], source: ...}}")
    vals = node["values"]
    if not isinstance(vals, list) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in vals
    ):
        raise ParameterError(f"{where}: {key}: values must be a list of finite numbers")
    if n is not None and len(vals) != n:
        raise ParameterError(f"{where}: {key}: has {len(vals)} values, beta has {n}")
    src = node.get("source") or doc.get("source")
    if not src:
        raise ParameterError(f"{where}: {key}: no source given")
    return [float(v) for v in vals], str(src)


@dataclass(frozen=True)
class AeroTable:
    """Aerodynamic coefficients of one vehicle on one ground configuration.

    Attributes:
        vehicle: vehicle name (``"e233"``, ``"model-103"``).
        ground: ground configuration (``"flat"``, ``"embankment"``).
        beta_rad: table angles of attack [rad], increasing, within [0, pi].
        c_s: side force coefficients C_S(beta).
        c_l: lift force coefficients C_L(beta).
        c_m: rolling moment coefficients C_M(beta).
        fore_aft_symmetric: use ``C(pi - beta) = C(beta)`` for angles beyond the table.
        sources: source of each curve (``{"c_s": ..., "c_l": ..., "c_m": ...}``).
    """

    vehicle: str
    ground: str
    beta_rad: tuple[float, ...]
    c_s: tuple[float, ...]
    c_l: tuple[float, ...]
    c_m: tuple[float, ...]
    fore_aft_symmetric: bool = True
    sources: dict[str, str] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        b = np.asarray(self.beta_rad, dtype=float)
        if b.size < 2 or not (np.diff(b) > 0).all():
            raise AeroError(f"{self.vehicle}-{self.ground}: beta must have >= 2 increasing angles")
        if b[0] < -1e-12 or b[-1] > math.pi + 1e-12:
            raise AeroError(f"{self.vehicle}-{self.ground}: beta must lie within [0, 180] deg")
        for name in ("c_s", "c_l", "c_m"):
            if len(getattr(self, name)) != b.size:
                raise AeroError(f"{self.vehicle}-{self.ground}: {name} and beta differ in length")
        object.__setattr__(self, "_pieces", pchip_pieces(self.beta_rad, (self.c_s, self.c_l, self.c_m)))

    @classmethod
    def from_file(cls, path: str | Path) -> AeroTable:
        """Load a table from a YAML file (format in the module docstring).

        Raises:
            ParameterError: missing field, unsourced curve, wrong unit.
            AeroError: inconsistent table.
        """
        doc = load_yaml(path)
        where = str(path)
        beta_node = doc.get("beta")
        if not isinstance(beta_node, dict) or "unit" not in beta_node:
            raise ParameterError(f"{where}: beta: expected {{unit: deg, values: [...]}}")
        beta_vals, _ = _table({"beta": beta_node, "source": "table axis"}, "beta", where)
        unit = str(beta_node["unit"])
        beta = [to_si(v, unit, "rad") for v in beta_vals]
        n = len(beta)
        cs, s_s = _table(doc, "c_s", where, n=n)
        cl, s_l = _table(doc, "c_l", where, n=n)
        cm, s_m = _table(doc, "c_m", where, n=n)
        for key in ("vehicle", "ground"):
            if not isinstance(doc.get(key), str):
                raise ParameterError(f"{where}: {key}: missing name")
        return cls(
            vehicle=doc["vehicle"],
            ground=doc["ground"],
            beta_rad=tuple(beta),
            c_s=tuple(cs),
            c_l=tuple(cl),
            c_m=tuple(cm),
            fore_aft_symmetric=bool(doc.get("fore_aft_symmetric", True)),
            sources={"c_s": s_s, "c_l": s_l, "c_m": s_m},
        )

    @classmethod
    def load(cls, vehicle: str, ground: str) -> AeroTable:
        """Load the bundled table ``data/aero/<vehicle>-<ground>.yaml``.

        Raises:
            AeroError: no such table (the message lists the available ones).
        """
        path = data_path("aero", f"{vehicle}-{ground}.yaml")
        if not path.is_file():
            avail = ", ".join(available_tables()) or "none"
            raise AeroError(
                f"no aerodynamic table for vehicle {vehicle!r} on {ground!r} (available: {avail})"
            )
        return cls.from_file(path)

    def coefficients(
        self, beta_rad: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return ``(C_S, C_L, C_M)`` at angles of attack ``beta_rad`` (vectorised).

        Raises:
            AeroError: an angle is not finite or outside the table (after the symmetries).
        """
        b = np.asarray(beta_rad, dtype=float)
        if not np.isfinite(b).all():
            raise AeroError("beta_rad: angles of attack must be finite")
        sign = np.where(b < 0.0, -1.0, 1.0)
        a = np.abs(b)
        a = np.where(a > math.pi, 2.0 * math.pi - a, a)
        lo, hi = self.beta_rad[0], self.beta_rad[-1]
        if self.fore_aft_symmetric:
            a = np.where(a > hi + 1e-12, math.pi - a, a)
        if (a < lo - 1e-12).any() or (a > hi + 1e-12).any():
            raise AeroError(
                f"{self.vehicle}-{self.ground}: angle of attack outside the table "
                f"[{math.degrees(lo):.1f}, {math.degrees(hi):.1f}] deg"
            )
        a = np.clip(a, lo, hi)
        x = np.asarray(self.beta_rad)
        c = self._pieces  # type: ignore[attr-defined]
        i = np.clip(np.searchsorted(x, a, side="right") - 1, 0, x.size - 2)
        t = a - x[i]
        cs, cl, cm = (((c[k, 0, i] * t + c[k, 1, i]) * t + c[k, 2, i]) * t + c[k, 3, i] for k in range(3))
        return sign * cs, cl, sign * cm


def _cache_dir() -> Path:
    env = os.environ.get("RAILWIND_CACHE_DIR")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "railwind"


def _private(path: Path) -> bool:
    """``path`` and its folder belong to this user and nobody else can write them (a cache another
    user could write is a way to change the coefficients: it is not read)."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    for p in (path.parent, path):
        st = p.stat()
        if (uid is not None and st.st_uid != uid) or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            return False
    return True


def pieces_consistent(x: NDArray[np.float64], ys: NDArray[np.float64], pieces: NDArray[np.float64]) -> bool:
    """Whether ``pieces`` (:func:`pchip_pieces` layout) are a shape-preserving C1 cubic through the
    table: the value at both ends of every interval is the table's, the slope is continuous, zero
    where the data turns, of the secant's sign and at most 3 times it (the Fritsch-Carlson bounds
    scipy's PCHIP keeps). A cache that passes cannot put a curve outside the band between two
    neighbouring table values, whatever else was done to it."""
    if pieces.shape != (ys.shape[0], 4, x.size - 1) or not np.isfinite(pieces).all():
        return False
    h = np.diff(x)
    c0, c1, c2, c3 = pieces[:, 0], pieces[:, 1], pieces[:, 2], pieces[:, 3]
    scale = 1e-12 * (1.0 + np.abs(ys).max())
    right = ((c0 * h + c1) * h + c2) * h + c3
    slope_right = (3.0 * c0 * h + 2.0 * c1) * h + c2
    d = np.concatenate([c2, slope_right[:, -1:]], axis=1)  # slope at every knot
    delta = np.diff(ys, axis=1) / h
    slope_tol = 1e-9 * (1.0 + np.abs(delta).max())
    turns = np.zeros_like(d, dtype=bool)
    turns[:, 1:-1] = delta[:, 1:] * delta[:, :-1] <= 0
    for side in (d[:, :-1], d[:, 1:]):  # both end slopes of every interval against its secant
        if (side * np.sign(delta) < -slope_tol).any() or (np.abs(side) > 3.0 * np.abs(delta) + slope_tol).any():
            return False
    return bool(np.abs(c3 - ys[:, :-1]).max() <= scale and np.abs(right - ys[:, 1:]).max() <= scale * 1e3
                and np.abs(slope_right[:, :-1] - c2[:, 1:]).max() <= slope_tol
                and np.abs(d[turns]).max(initial=0.0) <= slope_tol)


def pchip_pieces(x: tuple[float, ...], curves: tuple[tuple[float, ...], ...]) -> NDArray[np.float64]:
    """The pieces of ``scipy.interpolate.PchipInterpolator(x, y)`` for every ``y`` of ``curves``:
    an array ``(len(curves), 4, len(x) - 1)``, ``[k, m, i]`` the coefficient of ``(beta - x[i])^(3 - m)``
    of curve ``k`` on interval ``i`` (scipy's ``PPoly.c`` layout), from the disk cache when a process
    computed them before (module docstring). A cached file is used only if it is this user's and
    nobody else can write it, and its pieces pass :func:`pieces_consistent`; otherwise they are
    computed again and the file rewritten (mode 0600)."""
    data = np.asarray((x, *curves), dtype=np.float64)
    path = _cache_dir() / f"pchip-v1-{hashlib.sha256(data.tobytes()).hexdigest()[:32]}.npy"
    with suppress(OSError, ValueError):
        if _private(path):
            got: NDArray[np.float64] = np.load(path, allow_pickle=False)
            if got.dtype == np.float64 and pieces_consistent(data[0], data[1:], got):
                return got
    from scipy.interpolate import PchipInterpolator

    pieces = np.stack([PchipInterpolator(data[0], data[1 + k]).c for k in range(len(curves))])
    with suppress(OSError):
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npy")
        with open(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), "wb") as f:
            np.save(f, pieces, allow_pickle=False)
        os.replace(tmp, path)
    return pieces


def available_tables() -> list[str]:
    """Names ``<vehicle>-<ground>`` of the bundled aerodynamic tables."""
    folder = data_path("aero")
    return sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []


def quasi_steady_forces(
    table: AeroTable,
    v_a_mps: ArrayLike,
    beta_rad: ArrayLike,
    *,
    side_area_m2: float,
    height_m: float,
    air_density_kg_m3: float = AIR_DENSITY_KG_M3,
    coefficient_factor: ArrayLike = 1.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Quasi-steady side force, lift force and rolling moment, Eqs. (7)-(9) (vectorised).

    Args:
        table: the coefficient curves.
        v_a_mps: resultant wind speed v_a [m/s] (Eq. 5).
        beta_rad: its angle of attack beta [rad] (Eq. 6).
        side_area_m2: side area A of the car body [m^2].
        height_m: car body height H0 [m] (lever of Eq. 9).
        air_density_kg_m3: rho [kg/m^3].
        coefficient_factor: multiplies all coefficients (site factor, e.g. 0.7 in Section 3.2).

    Returns:
        ``(F_S [N], F_L [N], M_R [N m])``.

    Raises:
        AeroError: non-positive geometry or density, negative or non-finite speed.
    """
    for name, val in (
        ("side_area_m2", side_area_m2),
        ("height_m", height_m),
        ("air_density_kg_m3", air_density_kg_m3),
    ):
        if not (math.isfinite(val) and val > 0):
            raise AeroError(f"{name} must be positive, got {val!r}")
    v = np.asarray(v_a_mps, dtype=float)
    if not np.isfinite(v).all() or (v < 0).any():
        raise AeroError("v_a_mps: resultant wind speeds must be finite and non-negative")
    c_s, c_l, c_m = table.coefficients(beta_rad)
    k = np.asarray(coefficient_factor, dtype=float)
    q_a = 0.5 * air_density_kg_m3 * side_area_m2 * v * v
    f_s = q_a * k * c_s  # Eq. (7)
    f_l = q_a * k * c_l  # Eq. (8)
    m_r = q_a * k * c_m * height_m  # Eq. (9)
    return f_s, f_l, m_r
