"""The multibody model's steady state against the quasi-static analysis: the factor a decision needs.

Fig. 18 of the paper: in a steady wind the multibody ratio "approaches constant values", the
quasi-static ones. Ours does not, exactly. Where the quasi-static ratio (Eqs. 5-14) is at the limit,
the steady multibody ratio under the same loads (:func:`~railwind_ros.physics.mbs.integrate.static_equilibrium`,
the wind's side force, lift and rolling moment of Eqs. 7-9 on the car body) is

* about 5 % **above** it for a train at walking pace, 2 % at 30 km/h: the multibody has bump stops,
  flange contact and Hertzian wheels, the 2-D model of Fig. 4 linear springs;
* 8-12 % **below** it at 120 km/h: the quasi-static analysis adds the lateral vibration force
  ``F_V`` (Eq. 10, proportional to the speed), which our multibody runs on smooth track do not have.

(E233, measured by :func:`steady_factor_table`; at one speed the yaw, the ground, the curve and the
ratio level move it by up to 0.025 where it is above 1, 0.04 at 120 km/h; over the speeds it falls
from 1.055 to 0.92.)

A restriction is recommended at low speed, exactly where the multibody is above the quasi-static
analysis: a speed computed with the quasi-static ratio right up to the limit had a multibody ratio of
0.907 in a steady 40 m/s storm (``tests/test_policy_passages.py``). The predictor therefore
multiplies its ratio by this factor where it is above 1 (:class:`SteadyFactor`), never lowering it:
the quasi-static analysis stays the floor, as in the paper, and the multibody can only raise a
warning. The factor is the model's own output, computed over the conditions below, not fitted to
any outcome; ``railwind steady-factor --vehicle V --write`` recomputes it into the vehicle file,
and ``tests/physics/test_mbs_steady.py`` fails if the stored values fall below a recomputation.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from railwind_ros.physics.params import ParameterError, load_yaml, to_si

Array = NDArray[np.float64]

#: Train speeds of the stored table [km/h]: every 5 km/h from 0 to 120 km/h (the E233's maximum; a
#: vehicle's table stops at its own maximum speed).
TABLE_SPEEDS_KMH = tuple(float(v) for v in range(0, 125, 5))
#: The multibody's creep model needs some speed: a train "at rest" is computed at this speed [m/s].
LOWEST_SPEED_MPS = 0.5
#: Quasi-static ratios at which the two models are compared: the limit and above it (a restriction
#: is computed at the limit, 0.9; a level above it is already a restriction).
LEVELS = (0.9, 0.95)
#: Wind angles to the track [rad].
YAWS_RAD = (math.radians(60.0), math.radians(90.0), math.radians(120.0))


class Condition(NamedTuple):
    """A track the factor is computed on."""

    ground: str
    curve_radius_m: float
    cant_m: float


#: Straight flat track, and the field-test site's curve (R = 600 m, cant 85 mm, Section 3.2) with
#: the wind towards its outside and towards its inside.
CONDITIONS = (
    Condition("flat", math.inf, 0.0),
    Condition("embankment", 600.0, 0.085),
    Condition("embankment", -600.0, 0.085),
)


@dataclass(frozen=True)
class SteadyFactor:
    """Steady multibody ratio over the quasi-static one, by train speed (the largest over the
    conditions); :meth:`at` reads it, never below 1."""

    speeds_mps: Array
    factor: Array
    source: str = ""

    def __post_init__(self) -> None:
        v, f = np.asarray(self.speeds_mps, dtype=float), np.asarray(self.factor, dtype=float)
        if v.ndim != 1 or v.shape != f.shape or v.size < 2 or np.any(np.diff(v) <= 0) or v[0] != 0.0:
            raise ParameterError("steady factor: speeds must rise strictly from 0, one factor each")
        if not (np.all(np.isfinite(f)) and np.all(f > 0)):
            raise ParameterError("steady factor: factors must be positive numbers")
        object.__setattr__(self, "speeds_mps", v)
        object.__setattr__(self, "factor", f)
        object.__setattr__(self, "_v", tuple(float(x) for x in v))
        object.__setattr__(self, "_f", tuple(float(x) for x in f))

    def at_speed(self, speed_mps: float) -> float:
        """:meth:`at` for one speed in plain floats (the predictor's per-prediction call: about
        1 us against 10 us for numpy on a scalar)."""
        v: tuple[float, ...] = self._v  # type: ignore[attr-defined]
        f: tuple[float, ...] = self._f  # type: ignore[attr-defined]
        if speed_mps >= v[-1]:
            x = f[-1]
        elif speed_mps <= v[0]:
            x = f[0]
        else:
            i = bisect.bisect_right(v, speed_mps) - 1
            x = f[i] + (f[i + 1] - f[i]) * (speed_mps - v[i]) / (v[i + 1] - v[i])
        return x if x > 1.0 else 1.0

    def at(self, speed_mps: Any) -> Array:
        """The factor at these train speeds, at least 1: linear between table speeds (the factor is
        smooth in the speed, its second difference about 6e-4 on the 5-km/h E233 table; the test
        checks midpoints), beyond the table its last speed's."""
        f = np.interp(np.asarray(speed_mps, dtype=float), self.speeds_mps, self.factor)
        return np.asarray(np.maximum(f, 1.0), dtype=float)


def multibody_steady_ratio(vehicle_name: str, wind_mps: float, speed_mps: float, yaw_rad: float,
                           condition: Condition, coefficient_factor: float = 1.0) -> float:
    """The multibody's ratio at rest under a steady wind's loads (Eqs. 7-9 on the car body; Eq. 14,
    the largest windward axle), on ``condition``'s track.

    Raises:
        MbsError: no equilibrium (the windward wheel lifts).
    """
    from railwind_ros.physics.mbs.integrate import static_equilibrium
    from railwind_ros.physics.mbs.model import Loads
    from railwind_ros.physics.qsa import aerodynamic_forces, excess_centrifugal_acceleration_mps2
    from railwind_ros.physics.vehicle import load_vehicle

    vehicle = load_vehicle(vehicle_name)
    model = _model(vehicle_name)
    v = np.array([max(speed_mps, LOWEST_SPEED_MPS)])
    g, r, c = condition
    fs, fl, mr = aerodynamic_forces(vehicle, np.array([wind_mps]), v, yaw_rad=np.array([yaw_rad]), ground=g,
                                    coefficient_factor=coefficient_factor)
    acc = excess_centrifugal_acceleration_mps2(vehicle, v, r, c)  # the QSA's sign convention (R < 0: inside)
    x = static_equilibrium(model, Loads(fs, fl, mr, np.zeros(1)), speed_mps=v,
                           lateral_accel_mps2=np.asarray(acc, dtype=float))
    p0 = model.params.static_wheel_load_n
    return float(((p0 - model.wheel_loads_n(x)[..., 1]) / p0).max())


def steady_ratios(vehicle_name: str, speed_mps: float, level: float, yaw_rad: float,
                  condition: Condition) -> tuple[float, float, float]:
    """``(wind, quasi-static D, steady multibody D)``: the wind at the vehicle centre that makes the
    quasi-static ratio ``level`` at this speed, yaw and track, and :func:`multibody_steady_ratio`
    under it.

    Raises:
        MbsError: the multibody finds no equilibrium (its windward wheel lifts).
    """
    from scipy.optimize import brentq

    from railwind_ros.physics.mbs.params import MbsError
    from railwind_ros.physics.qsa import wheel_unloading_in_wind
    from railwind_ros.physics.vehicle import load_vehicle

    vehicle = load_vehicle(vehicle_name)
    v = np.array([max(speed_mps, LOWEST_SPEED_MPS)])
    g, r, c = condition

    def qsa(u: float) -> float:
        return float(wheel_unloading_in_wind(vehicle, np.array([u]), v, yaw_rad=np.array([yaw_rad]), ground=g,
                                             curve_radius_m=r, cant_m=c).d_static[0])

    if qsa(0.0) >= level:  # the curve alone unloads the wheel this much: no wind to compare at
        return 0.0, qsa(0.0), math.nan
    lo, hi = 0.0, 1.0
    while qsa(hi) < level:  # the first doubling of the wind that reaches the level brackets it
        lo, hi = hi, 2.0 * hi
        if hi > 256.0:
            raise MbsError(f"{vehicle_name}: no wind up to 256 m/s makes the quasi-static D {level:g}")
    u = float(brentq(lambda x: qsa(x) - level, lo, hi, xtol=1e-5))
    return u, qsa(u), multibody_steady_ratio(vehicle_name, u, float(v[0]), yaw_rad, condition)


_models: dict[str, Any] = {}


def _model(name: str) -> Any:
    from railwind_ros.physics.mbs.model import VehicleModel
    from railwind_ros.physics.mbs.params import load_mbs_params

    if name not in _models:
        _models[name] = VehicleModel(load_mbs_params(name))
    return _models[name]


def _job(args: tuple[str, float, float, float, Condition]) -> tuple[float, float, float]:
    return steady_ratios(*args)


@dataclass(frozen=True)
class FactorTable:
    """What :func:`steady_factor_table` measured."""

    speeds_mps: Array
    factor: Array  # (speeds,): the largest ratio over conditions, levels and yaws
    ratio: Array  # (speeds, conditions, levels, yaws): steady multibody D / quasi-static D (NaN: no wind)
    wind_mps: Array  # same shape: the wind that made the quasi-static D the level


def steady_factor_table(vehicle_name: str, speeds_mps: Sequence[float], *,
                        conditions: Sequence[Condition] = CONDITIONS, levels: Sequence[float] = LEVELS,
                        yaws_rad: Sequence[float] = YAWS_RAD, workers: int = 1,
                        progress: Callable[[int, int], None] | None = None) -> FactorTable:
    """Compare the two models at every speed, track, level and yaw (:func:`steady_ratios`).

    Raises:
        MbsError: the multibody found no equilibrium at one of the points.
    """
    shape = (len(speeds_mps), len(conditions), len(levels), len(yaws_rad))
    jobs = [(vehicle_name, float(v), float(lv), float(y), cond)
            for v in speeds_mps for cond in conditions for lv in levels for y in yaws_rad]
    if workers > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            results = []
            for k, res in enumerate(pool.map(_job, jobs, chunksize=4)):
                results.append(res)
                if progress:
                    progress(k + 1, len(jobs))
    else:
        results = []
        for k, job in enumerate(jobs):
            results.append(_job(job))
            if progress:
                progress(k + 1, len(jobs))
    arr = np.array(results, dtype=float).reshape(*shape, 3)
    ratio = arr[..., 2] / arr[..., 1]
    factor = np.nanmax(ratio.reshape(shape[0], -1), axis=1)
    return FactorTable(np.asarray(speeds_mps, dtype=float), factor, ratio, arr[..., 0])


SECTION = "multibody_steady"


def load_steady_factor(vehicle_name: str) -> SteadyFactor | None:
    """The vehicle file's ``multibody_steady:`` table, or None if it has none.

    Raises:
        ParameterError: the section is malformed.
    """
    from railwind_ros.physics.vehicle import vehicle_file

    path = vehicle_file(vehicle_name)
    section = load_yaml(path).get(SECTION)
    if section is None:
        return None
    where = f"{path.name}: {SECTION}"
    if not isinstance(section, dict) or not section.get("source"):
        raise ParameterError(f"{where}: expected a mapping with a source")
    out: dict[str, Array] = {}
    for key, unit in (("train_speed", "m/s"), ("factor", "1")):
        node = section.get(key)
        if not isinstance(node, dict) or not isinstance(node.get("values"), list) or "unit" not in node:
            raise ParameterError(f"{where}: {key}: expected {{unit: ..., values: [...]}}")
        try:
            out[key] = np.array([to_si(float(x), str(node["unit"]), unit) for x in node["values"]])
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{where}: {key}: {exc}") from None
    try:
        return SteadyFactor(out["train_speed"], out["factor"], str(section["source"]))
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None
