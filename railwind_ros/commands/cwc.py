"""`railwind cwc` and `railwind safe-speed`: characteristic wind curve and the safe train speed."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from railwind_ros.commands._args import EXIT_NO_SAFE_SPEED, WIND_MPS, add_vehicle_options, command, quantity
from railwind_ros.commands._output import add_output_options, dumps, emit, pyplot, save_figure, table
from railwind_ros.physics.qsa import QsaError


def parse_speeds_kmh(spec: str) -> np.ndarray:
    """Parse ``START:STOP:STEP`` (STOP included) or a comma list ``10,20,40`` of km/h values.

    Raises:
        QsaError: malformed specification, negative speed or non-positive step.
    """
    text = spec.strip()
    bad = QsaError(f"speeds {spec!r}: expected START:STOP:STEP or a comma list of km/h values")
    if ":" in text:
        try:
            parts = [float(p) for p in text.split(":")]
        except ValueError:
            raise bad from None
        if len(parts) != 3:
            raise bad
        start, stop, step = parts
        if not (step > 0 and stop >= start):
            raise QsaError(f"speeds {spec!r}: need START <= STOP and STEP > 0")
        n = math.floor((stop - start) / step + 1e-9) + 1
        if n > 100000:
            raise QsaError(f"speeds {spec!r}: too many points ({n})")
        values = start + step * np.arange(n)
    else:
        try:
            values = np.array([float(p) for p in text.split(",") if p.strip()])
        except ValueError:
            raise bad from None
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values < 0) or np.any(values > 400):
        raise QsaError(f"speeds {spec!r}: speeds must be in [0, 400] km/h")
    return values


def _common(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "yaw_rad": math.radians(args.yaw_deg),
        "ground": args.ground,
        "curve_radius_m": args.curve_radius_m,
        "cant_m": args.cant_m,
        "air_density_kg_m3": args.air_density_kg_m3,
        "lateral_vibration_coefficient": args.vibration_coefficient,
    }


def _run_cwc(args: argparse.Namespace) -> int:
    from railwind_ros.physics.cwc import characteristic_wind_curve
    from railwind_ros.physics.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    speeds_kmh = parse_speeds_kmh(args.speeds_kmh)
    curve = characteristic_wind_curve(vehicle, speeds_kmh / 3.6, limit=args.limit, **_common(args))
    out = curve.to_dict()
    out["train_speed_kmh"] = speeds_kmh.tolist()
    out["yaw_deg"] = args.yaw_deg
    if args.plot:
        _plot(
            args.plot,
            speeds_kmh,
            curve.critical_wind_mps,
            f"{vehicle.name}, {args.ground}, D_lim = {args.limit:g}, yaw {args.yaw_deg:g} deg",
        )
        out["plot"] = args.plot
    lines = [f"characteristic wind curve: {vehicle.name}, {args.ground} ground, "
             f"D_lim = {args.limit:g}, yaw {args.yaw_deg:g} deg"]
    lines += table([(f"{v:.1f}", f"{u:.3f}" if math.isfinite(u) else "> search range")
                    for v, u in zip(speeds_kmh, curve.critical_wind_mps, strict=True)],
                   head=("train speed [km/h]", "critical wind [m/s]"), left=(), indent="  ")
    if args.plot:
        lines.append(f"plot written to {args.plot}")
    return emit(args, out, lines)


def _plot(path: str, speeds_kmh: np.ndarray, crit_mps: np.ndarray, title: str) -> None:
    fig, ax = pyplot().subplots(figsize=(6, 4))
    ax.plot(speeds_kmh, np.where(np.isfinite(crit_mps), crit_mps, np.nan), "o-")
    ax.set_xlabel("train speed [km/h]")
    ax.set_ylabel("critical wind speed [m/s]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    save_figure(fig, path)


def _run_safe(args: argparse.Namespace) -> int:
    from railwind_ros.physics.cwc import safe_train_speed
    from railwind_ros.physics.qsa import wheel_unloading_in_wind
    from railwind_ros.physics.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    v_max = None if args.max_speed_kmh is None else args.max_speed_kmh / 3.6
    common = _common(args)
    qsa_safe = float(
        safe_train_speed(
            vehicle, args.wind_speed_mps, limit=args.limit, max_speed_mps=v_max, **common
        )
    )
    safe, kappa = _with_steady_factor(args, vehicle, qsa_safe, common)
    d_at = float(wheel_unloading_in_wind(vehicle, args.wind_speed_mps, safe, **common).d_static)
    out = {
        "vehicle": vehicle.name,
        "ground": args.ground,
        "limit": args.limit,
        "wind_speed_mps": args.wind_speed_mps,
        "yaw_deg": args.yaw_deg,
        "safe_speed_mps": safe,
        "safe_speed_kmh": safe * 3.6,
        "max_speed_kmh": (vehicle.max_speed_mps if v_max is None else v_max) * 3.6,
        "d_static_at_safe_speed": d_at,
        "steady_factor_at_safe_speed": kappa,
        "safe_speed_quasi_static_mps": qsa_safe,
    }
    status = EXIT_NO_SAFE_SPEED if safe <= 0.0 else 0
    out["safe_speed_found"] = status == 0
    if args.json:
        print(dumps(out))
        return status
    if status:
        print(f"{vehicle.name}: wind {args.wind_speed_mps:g} m/s at {args.yaw_deg:g} deg, {args.ground} ground: "
              f"no safe speed: D = {d_at:.4f} > D_lim = {args.limit:g} even standing (exit {EXIT_NO_SAFE_SPEED})")
        return status
    print(
        f"{vehicle.name}: wind {args.wind_speed_mps:g} m/s at {args.yaw_deg:g} deg, "
        f"{args.ground} ground, "
        f"D_lim = {args.limit:g}: safe speed {safe * 3.6:.1f} km/h (D there = {d_at:.4f}"
        + (f" x steady factor {kappa:.4f}; the quasi-static analysis alone: {qsa_safe * 3.6:.1f} km/h"
           if kappa > 1.0 else "")
        + f"; search up to {out['max_speed_kmh']:.1f} km/h)"
    )
    return 0


def _with_steady_factor(args: argparse.Namespace, vehicle: Any, qsa_safe: float,
                        common: dict[str, Any]) -> tuple[float, float]:
    """The warning's advice: the highest speed up to the quasi-static one at which D times the
    vehicle's steady multibody factor (railwind_ros/physics/mbs/steady.py) stays within the limit,
    on a 0.05 km/h grid; and the factor there. The quasi-static speed where the factor is 1."""
    from railwind_ros.physics.mbs.steady import load_steady_factor
    from railwind_ros.physics.qsa import wheel_unloading_in_wind

    table = load_steady_factor(args.vehicle)
    if table is None:
        return qsa_safe, 1.0
    if qsa_safe <= 0.0:
        return 0.0, float(table.at(0.0))
    grid = np.linspace(0.0, qsa_safe, max(2, int(qsa_safe * 3.6 / 0.05) + 1))
    d = np.asarray(wheel_unloading_in_wind(vehicle, np.full(grid.size, args.wind_speed_mps), grid,
                                           **common).d_static) * table.at(grid)
    over = np.flatnonzero(d > args.limit)
    if over.size == 0:
        return qsa_safe, float(table.at(qsa_safe))
    i = int(over[0])
    if i == 0:
        return 0.0, float(table.at(0.0))
    v = float(grid[i - 1] + (args.limit - d[i - 1]) * (grid[i] - grid[i - 1]) / (d[i] - d[i - 1]))
    return v, float(table.at(v))


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``cwc`` and ``safe-speed`` sub-commands."""
    p = command(sub, "cwc", _run_cwc, description="Characteristic wind curve by the quasi-static analysis: for "
                "each train speed, the wind speed at the vehicle centre at which the wheel unloading ratio reaches "
                "D_lim.")
    add_vehicle_options(p, limit=True)
    p.add_argument(
        "--speeds-kmh",
        default="0:160:10",
        help="train speeds in [0, 400] km/h, START:STOP:STEP (STOP included) or a comma list (default 0:160:10)",
    )
    add_output_options(p, plot="also draw the curve to this PNG file")

    q = command(
        sub, "safe-speed", _run_safe,
        description="Inverse of the characteristic wind curve: the highest train speed at which D stays at or "
        "below D_lim.",
        epilog=f"exit status: 0 a safe speed was found, {EXIT_NO_SAFE_SPEED} no speed is safe (not even "
               "standing: the train must not enter), 2 bad input",
    )
    add_vehicle_options(q, limit=True)
    q.add_argument("--wind-speed-mps", type=WIND_MPS, required=True,
                   help="wind speed at the vehicle centre [m/s], 0-80")
    q.add_argument(
        "--max-speed-kmh",
        type=quantity(0.0, 400.0, "km/h", low_open=True),
        default=None,
        help="top of the search, the line speed [km/h], (0, 400] (default: the vehicle's max speed)",
    )
    add_output_options(q)
