"""Wheel-unloading prediction for one train at one site: what the predictor node computes (no ROS).

For a train of vehicle type ``vehicle`` running at ``V`` in direction UP or DOWN past a site whose
current 3-s gust is ``U`` from angle ``beta_w`` (relative to the track's UP direction):

1. the wind angle relative to the train: ``beta = beta_w`` (UP) or ``beta_w + pi`` (DOWN), and the
   yaw angle of the quasi-static analysis ``|beta|`` in [0, pi]; the site's coefficient factor is
   chosen by the physical side the wind comes from (Section 3.2: 0.7 for the northerly wind);
2. ``d_static``: the quasi-static ratio, Eqs. (5)-(14) (:mod:`railwind_ros.physics.qsa`), with the
   site's curve radius, cant and ground type;
3. at tunnel-exit sites, the DAF of Eq. (35) with Eqs. (39)-(40), passing time
   ``dt = (L + L0) / V`` from the site's gust duration L, and the vehicle's roll natural frequency
   and equivalent damping ratio (open line: DAF = 1);
4. the steady factor at the train's speed: the vehicle's steady multibody ratio over its
   quasi-static one where that is above 1 (:mod:`railwind_ros.physics.mbs.steady`: about 1.05 at
   walking pace, 1.02 at 30 km/h, 1 from about 45 km/h for the E233; 1 for a vehicle file without
   the table), so that a decision is safe under either model;
   ``d_dynamic = d_static * DAF * steady factor``;
5. the recommended speed: the highest train speed at which ``d_dynamic`` (with the DAF and the
   steady factor for that speed) stays below the limit, from one vectorised evaluation on a grid of speeds up to the
   vehicle's maximum, interpolated at the crossing. It is computed only when the train's own ratio
   is at least ``safe_speed_from`` (0.5) of the limit; below that it is NaN ("not needed": the
   train runs far inside the limit at its speed), which keeps the common calm case fast.

Speed: a train's ratio at its own speed is read from a table of ``d_static`` over wind speed
(0-60 m/s, 0.2 m/s steps) and yaw (1.5 deg steps), computed once per train, speed, direction and wind
side with one vectorised quasi-static call (about 15 ms) and then interpolated bilinearly (tens of
microseconds); the interpolation error is below 2e-3 in D, 4e-4 at the 99th percentile
(``tests/test_prediction.py``). The safe-speed search reads the ratio over its speed grid the same
way, from rows of a speed table per vehicle and wind side (every yaw of the table by every grid
speed at one table wind, one vectorised call of about 10 ms each, made when a wind first needs it):
the search was the predictor's main cost in a storm (0.65 ms a train and estimate; a replay at 200x
fell an hour of data behind). Winds beyond the table, and trains faster than the vehicle's maximum
speed, use the quasi-static analysis directly. ``tables=False`` computes everything directly.

The wind passed in is what the caller decides on: the predictor node and the offline comparison
pass the forecast largest 3-s gust over the train's exposure (:mod:`railwind_ros.monitoring.forecast`), never
below the current 3-s gust at the vehicle (height factor applied by the gust estimator) nor, with
the site's ``exposure_s > 0``, below the largest gust of the last ``exposure_s`` seconds.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from railwind_ros.errors import RailwindError
from railwind_ros.physics.anemometer import wrap_angle

if TYPE_CHECKING:
    from railwind_ros.monitoring.site import Site
    from railwind_ros.physics.mbs.steady import SteadyFactor
    from railwind_ros.physics.vehicle import Vehicle

#: Grid of the per-train ratio tables: wind 0-60 m/s every 0.2 m/s, yaw 0-180 deg every 1.5 deg.
TABLE_WIND_MAX_MPS = 60.0
TABLE_WIND_MPS = np.linspace(0.0, TABLE_WIND_MAX_MPS, 301)
TABLE_YAW_RAD = np.linspace(0.0, math.pi, 121)

METHOD_QUASI_STATIC = 0
METHOD_QUASI_STATIC_DAF = 1
METHOD_MULTIBODY = 2


class PredictionError(RailwindError):
    """A prediction cannot be made (unknown vehicle type, no aerodynamic table, bad speed)."""


@dataclass(frozen=True)
class Prediction:
    """The result for one train at one site."""

    d_static: float
    daf: float
    d_dynamic: float  # d_static * daf * steady_factor
    method: int
    safe_speed_mps: float
    wind_speed_mps: float
    beta_rad: float  # wind angle relative to the train's direction of travel
    steady_factor: float = 1.0  # the vehicle's steady multibody / quasi-static ratio at this speed, >= 1


@cache
def steady_factor(name: str) -> SteadyFactor | None:
    """The vehicle file's steady multibody / quasi-static table (None: it has none; cached)."""
    from railwind_ros.physics.mbs.steady import load_steady_factor

    try:
        return load_steady_factor(name)
    except RailwindError as exc:
        raise PredictionError(f"vehicle type {name!r}: {exc}") from None


@cache
def _vehicle(name: str) -> Vehicle:
    from railwind_ros.physics.vehicle import load_vehicle

    return load_vehicle(name)


@cache
def vehicle_dynamics(name: str) -> tuple[float, float]:
    """The vehicle's roll natural frequency f_n [Hz] and total equivalent damping ratio zeta
    (Eqs. 36-38), from the eigenvalue analysis of its multibody model (cached)."""
    from railwind_ros.physics.mbs.eigen import natural_frequency_hz
    from railwind_ros.physics.mbs.params import equivalent_damping_ratios, load_mbs_params

    params = load_mbs_params(name)
    return float(natural_frequency_hz(params)), float(equivalent_damping_ratios(params)[2])


class Predictor:
    """Predictions at one site (see the module docstring). Caches vehicles and their dynamics."""

    def __init__(self, site: Site, *, limit: float = 0.9, speed_grid_points: int = 161, safe_speed_from: float = 0.5,
                 tables: bool = True, max_tables: int = 256, max_speed_rows: int = 256) -> None:
        if not (0 < limit <= 1):
            raise PredictionError(f"limit must be in (0, 1], got {limit}")
        if not (0 <= safe_speed_from <= 1):
            raise PredictionError(f"safe_speed_from must be in [0, 1], got {safe_speed_from}")
        self.site = site
        self.limit = limit
        self.safe_speed_from = safe_speed_from
        self.tables = tables
        self.max_tables = max_tables
        self._tables: OrderedDict[tuple[str, float, int, int], tuple[np.ndarray, float]] = OrderedDict()
        self.speed_grid_points = speed_grid_points
        self.max_speed_rows = max_speed_rows
        self._speed_rows: OrderedDict[tuple[str, int, int], np.ndarray] = OrderedDict()
        self._grid_dafs: dict[str, np.ndarray] = {}
        self._grid_steadies: dict[str, np.ndarray] = {}

    def _ratio(
        self, vehicle_type: str, wind_mps: float, beta_w_up_rad: float, direction: int, speeds_mps: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        from railwind_ros.physics.qsa import wheel_unloading_in_wind

        try:
            vehicle = _vehicle(vehicle_type)
        except RailwindError as exc:
            raise PredictionError(f"vehicle type {vehicle_type!r}: {exc}") from None
        beta = float(wrap_angle(beta_w_up_rad + (math.pi if direction < 0 else 0.0)))
        factor = float(self.site.correction.coefficient_factor(beta_w_up_rad))
        d = wheel_unloading_in_wind(
            vehicle, np.full_like(speeds_mps, wind_mps), speeds_mps, yaw_rad=abs(beta),
            ground=self.site.ground, curve_radius_m=self.site.curve_radius_m, cant_m=self.site.cant_m,
            coefficient_factor=factor,
        ).d_static
        daf = self._daf(vehicle_type, vehicle, speeds_mps)
        return np.asarray(d, dtype=float), daf

    def _daf(self, vehicle_type: str, vehicle: Vehicle, speeds_mps: np.ndarray) -> np.ndarray:
        if self.site.kind != "tunnel_exit":
            return np.ones_like(speeds_mps)
        from railwind_ros.physics.daf import predicted_daf

        f_n, zeta = vehicle_dynamics(vehicle_type)
        v = np.asarray(speeds_mps, dtype=float)
        moving = v > 0
        out = np.ones_like(v)  # at standstill the passing time is infinite: DAF = 1
        if moving.any():
            out[moving] = predicted_daf(f_n_hz=f_n, zeta=zeta, gust_length_m=self.site.gust_duration_m,
                                        body_length_m=vehicle.body_length_m, speed_mps=v[moving])
        return cast("np.ndarray", np.maximum(out, 1.0))

    def _table_ratio(self, vehicle_type: str, vehicle: Vehicle, train_speed_mps: float, direction: int,
                     wind_mps: float, beta_w_up_rad: float) -> tuple[float, float] | None:
        """``(d_static, daf)`` from the train's precomputed table, or None outside its range."""
        from railwind_ros.physics.qsa import wheel_unloading_in_wind

        if wind_mps > TABLE_WIND_MAX_MPS:
            return None
        side = 1 if math.sin(beta_w_up_rad) >= 0 else -1
        key = (vehicle_type, train_speed_mps, direction, side)
        entry = self._tables.get(key)
        if entry is None:
            factor = float(self.site.correction.coefficient_factor(side * math.pi / 2))
            w, y = np.meshgrid(TABLE_WIND_MPS, TABLE_YAW_RAD, indexing="ij")
            d = wheel_unloading_in_wind(
                vehicle, w.ravel(), np.full(w.size, train_speed_mps), yaw_rad=y.ravel(), ground=self.site.ground,
                curve_radius_m=self.site.curve_radius_m, cant_m=self.site.cant_m, coefficient_factor=factor,
            ).d_static
            table = np.asarray(d, dtype=float).reshape(w.shape)
            daf = float(self._daf(vehicle_type, vehicle, np.array([train_speed_mps]))[0])
            entry = (table, daf)
            self._tables[key] = entry
            if len(self._tables) > self.max_tables:
                self._tables.pop(next(iter(self._tables)))
        else:
            self._tables.move_to_end(key)
        beta = float(wrap_angle(beta_w_up_rad + (math.pi if direction < 0 else 0.0)))
        return _bilinear(entry[0], wind_mps, abs(beta)), entry[1]

    def _speed_table_ratio(self, vehicle_type: str, vehicle: Vehicle, direction: int, wind_mps: float,
                           beta_w_up_rad: float) -> tuple[np.ndarray, np.ndarray] | None:
        """``(d_static, daf)`` over the safe-speed grid (0 to the vehicle's maximum speed) at this wind,
        interpolated bilinearly in wind and yaw between rows of the vehicle's speed table, or None beyond
        the table's winds. A row (every yaw of the table by every grid speed, at one table wind) is one
        vectorised quasi-static call, made when first needed and kept (least recently used first out,
        at most ``max_speed_rows``)."""
        if wind_mps > TABLE_WIND_MAX_MPS:
            return None
        side = 1 if math.sin(beta_w_up_rad) >= 0 else -1
        beta = float(wrap_angle(beta_w_up_rad + (math.pi if direction < 0 else 0.0)))
        i, j, fx, fy = _cell(wind_mps, abs(beta))
        lo = self._speed_row(vehicle_type, vehicle, side, i)
        hi = self._speed_row(vehicle_type, vehicle, side, i + 1)
        d = np.asarray(_blend(lo[j], hi[j], lo[j + 1], hi[j + 1], fx, fy), dtype=float)
        return d, self._grid_daf(vehicle_type, vehicle)

    def _speed_row(self, vehicle_type: str, vehicle: Vehicle, side: int, i: int) -> np.ndarray:
        from railwind_ros.physics.qsa import wheel_unloading_in_wind

        key = (vehicle_type, side, i)
        row = self._speed_rows.get(key)
        if row is not None:
            self._speed_rows.move_to_end(key)
            return row
        factor = float(self.site.correction.coefficient_factor(side * math.pi / 2))
        grid = np.linspace(0.0, float(vehicle.max_speed_mps), self.speed_grid_points)
        y, v = np.meshgrid(TABLE_YAW_RAD, grid, indexing="ij")
        d = wheel_unloading_in_wind(
            vehicle, np.full(y.size, float(TABLE_WIND_MPS[i])), v.ravel(), yaw_rad=y.ravel(), ground=self.site.ground,
            curve_radius_m=self.site.curve_radius_m, cant_m=self.site.cant_m, coefficient_factor=factor,
        ).d_static
        row = np.asarray(d, dtype=np.float32).reshape(y.shape)  # 76 kB a row; D to 1e-7
        self._speed_rows[key] = row
        if len(self._speed_rows) > self.max_speed_rows:
            self._speed_rows.pop(next(iter(self._speed_rows)))
        return row

    def _grid_daf(self, vehicle_type: str, vehicle: Vehicle) -> np.ndarray:
        daf = self._grid_dafs.get(vehicle_type)
        if daf is None:
            grid = np.linspace(0.0, float(vehicle.max_speed_mps), self.speed_grid_points)
            daf = self._grid_dafs[vehicle_type] = self._daf(vehicle_type, vehicle, grid)
        return daf

    def predict(
        self, vehicle_type: str, train_speed_mps: float, direction: int, wind_mps: float, beta_w_up_rad: float
    ) -> Prediction:
        """Predict the ratio of one train (see the module docstring).

        Raises:
            PredictionError: unknown vehicle, bad speed or wind.
        """
        if not (math.isfinite(train_speed_mps) and train_speed_mps >= 0):
            raise PredictionError(f"train speed must be a non-negative number, got {train_speed_mps}")
        if not (math.isfinite(wind_mps) and wind_mps >= 0 and math.isfinite(beta_w_up_rad)):
            raise PredictionError(
                f"wind must be a non-negative number with a finite angle, got {wind_mps}, {beta_w_up_rad}"
            )
        if not vehicle_type:
            raise PredictionError("no vehicle type given")
        try:
            vehicle = _vehicle(vehicle_type)
        except RailwindError as exc:
            raise PredictionError(f"vehicle type {vehicle_type!r}: {exc}") from None
        tab = (
            self._table_ratio(vehicle_type, vehicle, train_speed_mps, direction, wind_mps, beta_w_up_rad)
            if self.tables
            else None
        )
        if tab is not None:
            d_static, daf = np.array([tab[0]]), np.array([tab[1]])
        else:
            d_static, daf = self._ratio(vehicle_type, wind_mps, beta_w_up_rad, direction, np.array([train_speed_mps]))
        steady = steady_factor(vehicle_type)
        kappa = steady.at_speed(train_speed_mps) if steady is not None else 1.0
        d_dyn = d_static * daf * kappa
        safe = math.nan
        if d_dyn[0] >= self.safe_speed_from * self.limit:
            v_max = max(float(vehicle.max_speed_mps), train_speed_mps)
            grid = np.linspace(0.0, v_max, self.speed_grid_points)
            rows = (
                self._speed_table_ratio(vehicle_type, vehicle, direction, wind_mps, beta_w_up_rad)
                if self.tables and v_max == float(vehicle.max_speed_mps)
                else None
            )
            if rows is not None:
                ds, dafs = rows
            else:
                ds, dafs = self._ratio(vehicle_type, wind_mps, beta_w_up_rad, direction, grid)
            if steady is not None:  # the common grid (up to the vehicle's maximum) is kept per vehicle
                dafs = dafs * (self._grid_steady(vehicle_type, grid, steady) if v_max == float(vehicle.max_speed_mps)
                               else steady.at(grid))
            safe = self._safe_speed(grid, ds * dafs)
        beta = float(wrap_angle(beta_w_up_rad + (math.pi if direction < 0 else 0.0)))
        method = METHOD_QUASI_STATIC_DAF if self.site.kind == "tunnel_exit" else METHOD_QUASI_STATIC
        return Prediction(float(d_static[0]), float(daf[0]), float(d_dyn[0]), method, safe, wind_mps, beta, kappa)

    def _grid_steady(self, vehicle_type: str, grid: np.ndarray, steady: SteadyFactor) -> np.ndarray:
        got = self._grid_steadies.get(vehicle_type)
        if got is None:
            got = self._grid_steadies[vehicle_type] = np.asarray(steady.at(grid), dtype=float)
        return got

    def _safe_speed(self, grid: np.ndarray, d: np.ndarray) -> float:
        """Highest grid speed with ``d <= limit`` below the first crossing, interpolated linearly
        between the two grid speeds around it (D is smooth in V; the grid step is ~0.2 m/s)."""
        over = np.flatnonzero(d > self.limit)
        if over.size == 0:
            return float(grid[-1])
        i = int(over[0])
        if i == 0:
            return 0.0
        v0, v1, d0, d1 = float(grid[i - 1]), float(grid[i]), float(d[i - 1]), float(d[i])
        return v0 + (self.limit - d0) * (v1 - v0) / (d1 - d0)


_DW = float(TABLE_WIND_MPS[1] - TABLE_WIND_MPS[0])
_DY = float(TABLE_YAW_RAD[1] - TABLE_YAW_RAD[0])


def _cell(wind_mps: float, yaw_rad: float) -> tuple[int, int, float, float]:
    """The (wind, yaw) grid cell of the tables above holding a point, and the point's fractions in it
    (clamped to the grids)."""
    x = min(max(wind_mps / _DW, 0.0), TABLE_WIND_MPS.size - 1.0)
    y = min(max(yaw_rad / _DY, 0.0), TABLE_YAW_RAD.size - 1.0)
    i = min(int(x), TABLE_WIND_MPS.size - 2)
    j = min(int(y), TABLE_YAW_RAD.size - 2)
    return i, j, x - i, y - j


def _blend(v00: Any, v10: Any, v01: Any, v11: Any, fx: float, fy: float) -> Any:
    """Bilinear blend of the four corners of a cell (numbers, or rows of them)."""
    return (v00 * (1 - fx) + v10 * fx) * (1 - fy) + (v01 * (1 - fx) + v11 * fx) * fy


def _bilinear(table: np.ndarray, wind_mps: float, yaw_rad: float) -> float:
    """Bilinear interpolation in a (wind, yaw) table on the uniform grids above (what scipy's
    ``RegularGridInterpolator`` with ``method="linear"`` computes, without its per-call overhead)."""
    i, j, fx, fy = _cell(wind_mps, yaw_rad)
    return float(_blend(table[i, j], table[i + 1, j], table[i, j + 1], table[i + 1, j + 1], fx, fy))


def multibody_tunnel_exit_ratio(vehicle_type: str, ground: str, gust_length_m: float, amplitude_mps: float,
                                speed_mps: float) -> float:
    """Maximum windward unloading ratio of the reduced multibody model for one train running out of
    a tunnel into a one-minus-cosine gust (Eq. 34 form) of length ``gust_length_m`` and amplitude
    ``amplitude_mps`` (taken normal to the track, the worst case), at ``speed_mps``.

    A module-level function so that the predictor node can run it in a worker process.
    """
    from railwind_ros.physics.aero import AeroTable
    from railwind_ros.physics.mbs.params import load_mbs_params
    from railwind_ros.physics.mbs.study import TunnelExitCase, run_tunnel_exit
    from railwind_ros.physics.vehicle import load_vehicle

    res = run_tunnel_exit(
        load_mbs_params(vehicle_type),
        load_vehicle(vehicle_type),
        AeroTable.load(vehicle_type, ground),
        [TunnelExitCase(gust_length_m, max(amplitude_mps, 1e-3), max(speed_mps, 0.1))],
    )
    return float(res.d_dynamic_max[0])
