"""Multibody commands: `eigen`, `mbs`, `daf-study`, `identify`, `model-test`, `steady-factor`.

The reduced 31-DOF vehicle of :mod:`railwind_ros.physics.mbs` (the paper's SIMPACK model has 42 DOF
and FASTSIM; ours linear Kalker creep with saturation): eigenvalues and equivalent damping
(Eqs. 36-38), one tunnel-exit run with its DAF (Eq. 33), the DAF study of Section 3.3 (Eqs. 35,
39, 40), the identifications (Table 8, Appendix A), the running-vehicle test (Table 6, Fig. 12) and the
steady multibody / quasi-static factor the predictor raises its ratio by (:mod:`railwind_ros.physics.mbs.steady`).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from typing import TYPE_CHECKING, Any

from railwind_ros.commands._args import (
    CANT_M,
    CURVE_RADIUS_M,
    MOVING_SPEED_KMH,
    STEP_S,
    add_ground,
    add_tunnel_exit,
    add_vehicle,
    choice,
    command,
    integer,
    quantity,
    renamed,
)
from railwind_ros.commands._output import add_output_options, emit, pyplot, save_plot

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator

    from railwind_ros.physics.mbs.params import MbsParams


#: Integrators of ``mbs --method``: the fixed-step Rosenbrock-W method ROS2 of
#: :mod:`railwind_ros.physics.mbs.integrate` (named ``"ros2"`` there; ``rosenbrock`` here, where
#: "ros2" would read as ROS 2), or a scipy ``solve_ivp`` method.
METHODS = ("rosenbrock", "Radau", "BDF", "LSODA", "RK45", "DOP853", "RK23")
_PHYSICS_METHOD = {"rosenbrock": "ros2"}


# ---------------------------------------------------------------------------------------- eigen
def _eigen(args: argparse.Namespace) -> int:
    from railwind_ros.physics.mbs.eigen import modes, roll_mode
    from railwind_ros.physics.mbs.model import VehicleModel
    from railwind_ros.physics.mbs.params import equivalent_damping_ratios, load_mbs_params

    params = load_mbs_params(args.vehicle)
    speed = params.eigen_speed_mps if args.train_speed_kmh is None else args.train_speed_kmh / 3.6
    model = VehicleModel(params)
    rm = roll_mode(model, speed_mps=speed)
    found = modes(model, speed_mps=speed, max_frequency_hz=args.max_frequency_hz)[: args.modes]
    zl, zv, z = equivalent_damping_ratios(params)
    out = {
        "vehicle": params.name,
        "speed_mps": speed,
        "f_n_hz": rm.frequency_hz,
        "roll_mode_damping_ratio": rm.damping_ratio,
        "zeta_l": zl,
        "zeta_v": zv,
        "zeta": z,
        "modes": [m.to_dict() for m in found],
    }
    lines = [
        f"{params.name}: 31-DOF model linearised at its static equilibrium, creep at "
        f"{speed * 3.6:.0f} km/h",
        f"  f_n (car-body roll / lower sway mode)   {rm.frequency_hz:.4f} Hz (modal damping "
        f"{rm.damping_ratio:.3f})",
        f"  zeta_l, zeta_v, zeta (Eqs. 36-38)        {zl:.4f}  {zv:.4f}  {z:.4f}",
        "  lowest modes:",
    ]
    lines += [
        f"    {m.frequency_hz:8.3f} Hz  zeta {m.damping_ratio:6.3f}  {m.dominant_dof:<18} "
        f"car body {m.body_share:4.2f}  roll {m.body_roll_share:4.2f}"
        for m in found
    ]
    if args.plot:
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.scatter(
            [m.frequency_hz for m in found],
            [m.damping_ratio for m in found],
            c=[m.body_share for m in found],
            cmap="viridis",
        )
        ax.axvline(rm.frequency_hz, color="r", ls="--", label=f"f_n = {rm.frequency_hz:.3f} Hz")
        ax.set_xlabel("natural frequency [Hz]")
        ax.set_ylabel("modal damping ratio [-]")
        ax.set_title(f"{params.name}: modes (colour = car-body energy share)")
        ax.legend()
        save_plot(fig, args, out)
    return emit(args, out, lines)


# ------------------------------------------------------------------------------------------ mbs
def _mbs(args: argparse.Namespace) -> int:
    import time

    import numpy as np

    from railwind_ros.physics.aero import AeroTable
    from railwind_ros.physics.mbs.params import irregularity_force, load_mbs_params
    from railwind_ros.physics.mbs.study import TunnelExitCase, run_tunnel_exit
    from railwind_ros.physics.vehicle import load_vehicle

    speed = args.train_speed_kmh / 3.6
    params = load_mbs_params(args.vehicle)
    vehicle = load_vehicle(args.vehicle)
    table = AeroTable.load(args.vehicle, args.ground)
    irr = irregularity_force(args.vehicle) if args.irregularity else None
    t0 = time.perf_counter()
    res = run_tunnel_exit(
        params,
        vehicle,
        table,
        [TunnelExitCase(args.gust_duration_m, args.amplitude_mps, speed)],
        step_s=args.step_s,
        method=_PHYSICS_METHOD.get(args.method, args.method),
        settle_s=args.settle_s,
        track_length_m=args.track_length_m,
        irregularity=irr,
        curve_radius_m=args.curve_radius_m,
        cant_m=args.cant_m,
    )
    wall = time.perf_counter() - t0
    r = res.result
    lifted = bool(np.any(r.wheel_load_n[0] <= 0.0))
    out = {
        "vehicle": params.name,
        "gust_duration_m": args.gust_duration_m,
        "amplitude_mps": args.amplitude_mps,
        "train_speed_mps": speed,
        "train_speed_kmh": args.train_speed_kmh,
        "irregularity": bool(irr),
        "d_dynamic_max": float(res.d_dynamic_max[0]),
        "d_static": float(res.d_static[0]),
        "d_final": float(res.d_final[0]),
        "daf": float(res.daf[0]),
        "passing_time_s": float(res.passing_time_s[0]),
        "roll_max_deg": math.degrees(float(res.roll_max_rad[0])),
        "lateral_max_m": float(res.lateral_max_m[0]),
        "wheel_lift": lifted,
        "overturned": bool(r.overturned[0]),
        "overturn_time_s": float(r.overturn_time_s[0])
        if r.overturn_time_s is not None and r.overturned[0]
        else None,
        "simulated_s": float(r.time_s[-1]),
        "wall_s": wall,
        "integration_wall_s": r.wall_s,
        "method": args.method,
    }
    lines = [
        f"{params.name}: tunnel exit, L = {args.gust_duration_m:g} m, U0 = {args.amplitude_mps:g} "
        "m/s, "
        f"V = {args.train_speed_kmh:g} km/h{' + Eq. (A1) irregularity' if irr else ''}",
        f"  max D dynamic (31-DOF)       {out['d_dynamic_max']:.4f}",
        f"  D static (QSA, final wind)   {out['d_static']:.4f}",
        f"  D at the end (steady)        {out['d_final']:.4f}",
        f"  DAF (Eq. 33)                 {out['daf']:.4f}   passing time "
        f"{out['passing_time_s']:.2f} s",
        f"  max |roll|                   {out['roll_max_deg']:.3f} deg",
        f"  max |lateral|                {out['lateral_max_m'] * 1000:.1f} mm",
        f"  simulated {out['simulated_s']:.1f} s in {wall:.2f} s wall "
        f"({out['simulated_s'] / wall:.0f}x real time)",
    ]
    if out["overturned"]:
        lines.append(
            f"  OVERTURNED at t = {out['overturn_time_s']:.2f} s (every windward wheel lifted and "
            "the roll past the overturning angle): the run stopped there, D = 1"
        )
    elif lifted:
        lines.append("  warning: a wheel lifted (D reached 1); the vehicle may overturn")
    if args.plot:
        plt = pyplot()
        fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        axes[0].plot(r.time_s, r.unloading_ratio[0])
        axes[0].axhline(out["d_static"], color="k", ls="--", label="QSA D_static")
        axes[0].set_ylabel("D per axle [-]")
        axes[0].legend()
        axes[1].plot(r.time_s, np.degrees(r.roll_rad[0]))
        axes[1].set_ylabel("car-body roll [deg]")
        axes[2].plot(r.time_s, r.lateral_m[0] * 1000)
        axes[2].set_ylabel("car-body lateral [mm]")
        axes[2].set_xlabel("time [s]")
        fig.suptitle(
            f"{params.name}: L={args.gust_duration_m:g} m, U0={args.amplitude_mps:g} m/s, "
            f"V={args.train_speed_kmh:g} km/h, DAF={out['daf']:.3f}"
        )
        save_plot(fig, args, out)
    return emit(args, out, lines)


# ------------------------------------------------------------------------------------ daf-study
@contextlib.contextmanager
def _progress_bar(args: argparse.Namespace, desc: str, unit: str) -> Iterator[Callable[[int, int], None] | None]:
    """A ``progress(done, total)`` callback drawing a bar on stderr (None with ``--no-progress``)."""
    if args.no_progress:
        yield None
        return
    from tqdm import tqdm

    bar = tqdm(total=None, desc=desc, unit=unit, file=sys.stderr)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    try:
        yield progress
    finally:
        bar.close()


def _add_pool_options(p: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--no-progress`` of the commands that run many multibody cases."""
    p.add_argument("--workers", type=integer(1, 256, "processes"), default=2, help="processes (default 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _daf_study(args: argparse.Namespace) -> int:
    from railwind_ros.physics.mbs.study import daf_study

    with _progress_bar(args, "DAF study (parameter cases)", "case") as progress:
        out = daf_study(args.vehicle, ground=args.ground, quick=args.quick, workers=args.workers,
                        step_s=args.step_s, progress=progress)
    pa, pb = out["plane_a"], out["plane_b"]
    lines = [
        f"{out['vehicle']}: DAF study ({'quick' if out['quick'] else 'Tables 7 x 8 x 9'}), "
        f"{out['runs']} runs "
        f"in {out['wall_s']:.1f} s on {out['workers']} processes",
        "  case  f_n [Hz]  zeta    a       b       max DAF",
    ]
    for c in out["cases"]:
        lines.append(
            f"  {c['f_case']}/{c['z_case']}   {c['f_n_hz']:.3f}    {c['zeta']:.4f}  {c['a']:.3f}   "
            f"{c['b']:.3f}   {max(c['daf']):.3f}"
        )
    lines += [
        f"  a = {pa['intercept']:.3f} + {pa['per_hz']:.3f} f_n + {pa['per_zeta']:.3f} zeta   "
        "(paper Eq. 39: -0.203 + 1.714 f_n + 4.625 zeta)",
        f"  b = {pb['intercept']:.3f} + {pb['per_hz']:.3f} f_n + {pb['per_zeta']:.3f} zeta   "
        "(paper Eq. 40: 0.818 - 0.041 f_n - 1.647 zeta)",
        f"  R^2 of Eq. (35) with our planes vs our simulations: {out['r2_planes']:.3f} (paper: "
        "0.91)",
        f"  R^2 of the paper's formula vs our simulations:       {out['r2_paper_formula']:.3f}",
        f"  max DAF {out['daf_max']:.3f}; runs in which a wheel lifted (D capped at 1): "
        f"{out['wheel_lift_runs']}, of which overturned (run stopped): {out['overturned_runs']}",
    ]
    if args.plot:
        import numpy as np

        from railwind_ros.physics import daf as dafm

        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7, 5))
        for c in out["cases"]:
            dt = np.array(c["passing_time_s"])
            ax.scatter(dt, c["daf"], s=8, label=f"f_n {c['f_n_hz']:.3f} Hz, zeta {c['zeta']:.3f}")
            grid = np.linspace(dt.min(), dt.max(), 100)
            ax.plot(grid, dafm.daf_formula(grid, c["a"], c["b"]), lw=0.8)
        ax.set_xlabel("passing time (L + L0)/V [s]")
        ax.set_ylabel("DAF [-]")
        ax.legend(fontsize=6)
        save_plot(fig, args, out)
    return emit(args, out, lines)


# ------------------------------------------------------------------------------------- identify
def _identify(args: argparse.Namespace) -> int:
    from railwind_ros.physics.mbs.identify import (
        identify_model_vehicle,
        identify_roll_inertia,
        table_8,
        table_9,
    )
    from railwind_ros.physics.mbs.params import load_mbs_params

    params = load_mbs_params(args.vehicle)
    if args.vehicle == "model-103":
        from railwind_ros.physics.mbs.identify import free_roll_vibration
        from railwind_ros.physics.mbs.model_test import identify_irregularity

        start = params.with_changes(
            vertical_bump_stop_stiffness_n_per_m=15000.0,
            secondary_lateral_damping_n_s_per_m=158.0,
            secondary_vertical_damping_n_s_per_m=158.0,
        )
        f0, z0, _, _ = free_roll_vibration(start)
        f_pp, z_pp, _, _ = free_roll_vibration(
            params.with_changes(
                vertical_bump_stop_stiffness_n_per_m=750.0,
                secondary_lateral_damping_n_s_per_m=94.0,
                secondary_vertical_damping_n_s_per_m=94.0,
            )
        )
        a1: dict[str, Any] = identify_model_vehicle(start)
        ident: MbsParams = a1.pop("params")
        a2 = identify_irregularity(ident)
        out: dict[str, Any] = {
            "vehicle": "model-103",
            "table_a1": {
                "initial": {
                    "k_zs2_n_per_m": 15000.0,
                    "damping_n_s_per_m": 158.0,
                    "frequency_hz": f0,
                    "damping_ratio": z0,
                    "paper_frequency_hz": 2.182,
                    "paper_damping_ratio": 0.0643,
                },
                "identified": {k: v for k, v in a1.items() if k != "history"},
                "paper_identified": {
                    "k_zs2_n_per_m": 750.0,
                    "damping_n_s_per_m": 94.0,
                    "frequency_hz": 2.018,
                    "damping_ratio": 0.0401,
                },
                "paper_identified_in_our_model": {"frequency_hz": f_pp, "damping_ratio": z_pp},
                "history": a1["history"],
            },
            "table_a2": a2,
        }
        lines = [
            "model-103: Appendix A identification (bisection, Fig. A2/A3)",
            "  Table A1            K_zs2 [N/m]  D_ys=D_zs [N s/m]  f [Hz]   zeta",
            f"    initial (both)    15000        158                {f0:.3f}    {z0:.4f}   (paper "
            "2.182, 0.0643)",
            f"    identified, ours  {a1['k_zs2_n_per_m']:<12.1f} {a1['damping_n_s_per_m']:<18.1f} "
            f"{a1['frequency_hz']:.3f}    {a1['damping_ratio']:.4f}",
            "    identified, paper 750          94                 2.018    0.0401",
            f"    paper's, our model 750        94                 {f_pp:.3f}    {z_pp:.4f}",
            "    measured          -            -                  2.014    0.0400",
            "  Table A2            A_sl [N]  B_sl [Hz]  amplitude [deg]  period [s]",
            f"    identified, ours  {a2['a_sl_n']:.3f}     {a2['b_sl_hz']:.3f}      "
            f"{a2['amplitude_deg']:.4f}           "
            f"{a2['period_s']:.4f}",
            "    identified, paper 0.208     1.976      0.168            0.506",
            "    measured          -         -          0.168            0.503",
        ]
        sens = a1["sensitivity"]
        bounds = a1["bounds"]
        lines += [
            "  search bounds: K_zs2 {:g}-{:g} N/m, D {:g}-{:g} N s/m (per air spring, "
            "Eqs. 36-37 read per air spring)".format(
                *bounds["k_zs2_n_per_m"], *bounds["damping_n_s_per_m"]
            ),
            f"  frequency at the K_zs2 bounds: {sens['frequency_at_k_lo_hz']:.3f} / "
            f"{sens['frequency_at_k_hi_hz']:.3f} Hz; within 1 % for K_zs2 "
            f"{sens['k_zs2_tolerance_interval_n_per_m'][0]:.0f}-"
            f"{sens['k_zs2_tolerance_interval_n_per_m'][1]:.0f} N/m",
        ]
        lines += [f"  note: {n}" for n in a1["notes"]]
        return emit(args, out, lines)
    inertia, f = identify_roll_inertia(params, target_hz=args.target_hz)
    ident = params.with_changes(body_roll_inertia_kg_m2=inertia)
    t8 = table_8(ident)
    t8s = table_8(ident, scale_inertia=True)
    t9 = table_9(ident)
    out = {
        "vehicle": params.name,
        "body_roll_inertia_kg_m2": inertia,
        "f_n_hz": f,
        "target_hz": args.target_hz,
        "radius_of_gyration_m": math.sqrt(inertia / params.body_mass_kg),
        "stored_body_roll_inertia_kg_m2": params.body_roll_inertia_kg_m2,
        "table_8": [vars(r) | {"relative_error": r.relative_error} for r in t8],
        "table_8_inertia_scaled_with_mass": [
            vars(r) | {"relative_error": r.relative_error} for r in t8s
        ],
        "table_9": t9,
    }
    lines = [
        f"{params.name}: car-body roll inertia identified from f_n = {args.target_hz} Hz (brentq "
        "on the eigenvalue)",
        f"  I_Bx = {inertia:.1f} kg m^2 (radius of gyration {out['radius_of_gyration_m']:.3f} m); "
        f"stored in the vehicle file: {params.body_roll_inertia_kg_m2:.1f}",
        "  Table 8   m_B   K_ys,K_zs   f_n paper   f_n ours   error   (ours, inertia x m_B)",
    ]
    for r, rs in zip(t8, t8s, strict=True):
        lines.append(
            f"    {r.case}      {r.body_mass_factor:<5} {r.stiffness_factor:<11} "
            f"{r.f_n_paper_hz:<11.3f} "
            f"{r.f_n_ours_hz:<10.3f} {100 * r.relative_error:+5.1f} %  ({rs.f_n_ours_hz:.3f}, "
            f"{100 * rs.relative_error:+.1f} %)"
        )
    lines.append(
        "  Table 9   zeta_l paper/ours   zeta_v paper/ours   zeta paper/ours   (Eqs. 36-38)"
    )
    for row in t9:
        lines.append(
            f"    {row['case']}      {row['zeta_l_paper']:.4f}/{row['zeta_l']:.4f}     "
            f"{row['zeta_v_paper']:.4f}/{row['zeta_v']:.4f}     "
            f"{row['zeta_paper']:.4f}/{row['zeta']:.4f}"
        )
    return emit(args, out, lines)


# ----------------------------------------------------------------------------------- model-test
def _model_test(args: argparse.Namespace) -> int:
    from railwind_ros.physics.mbs.model_test import model_test

    out = model_test()
    series = out.pop("series")
    lines = [
        "model-103 running test (Section 3.1): V = 9.8 km/h, U0 = 8.8 m/s, L = 0.5 m, Eq. (34) "
        "wind",
        "  Table 6                                  paper [deg]   ours [deg]",
    ]
    for row in out["table6"]:
        ours = (
            "-"
            if row["ours_deg"] is None
            else f"{row['ours_deg']:.3f} ({100 * row['ours_error_vs_experiment']:+.1f} % vs exp.)"
        )
        lines.append(f"    {row['case']:<39} {row['paper_deg']:<13} {ours}")
    lines.append("  Fig. 12   V [km/h]   max D dynamic   D static (QSA)")
    for row in out["fig12"]:
        lines.append(
            f"            {row['speed_kmh']:<10g} {row['d_dynamic_max']:<15.4f} "
            f"{row['d_static']:.4f}"
        )
    if args.plot:
        plt = pyplot()
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 7))
        a1.plot(series["time_s"], series["roll_deg_without"], label="without irregularity")
        a1.plot(series["time_s"], series["roll_deg_with"], label="with Eq. (A1)")
        a1.set_xlabel("time [s]")
        a1.set_ylabel("car-body roll [deg]")
        a1.legend()
        v = [r["speed_kmh"] for r in out["fig12"]]
        a2.plot(v, [r["d_static"] for r in out["fig12"]], "o-", label="QSA")
        a2.plot(v, [r["d_dynamic_max"] for r in out["fig12"]], "s-", label="31-DOF max")
        a2.set_xlabel("train speed [km/h]")
        a2.set_ylabel("D [-]")
        a2.legend()
        save_plot(fig, args, out)
    return emit(args, out, lines)


# ------------------------------------------------------------------------------------- register
_PLOT = "also write a figure (matplotlib, Agg)"


# -------------------------------------------------------------------------------- steady-factor
def _steady_factor(args: argparse.Namespace) -> int:
    import numpy as np

    from railwind_ros.commands._output import table
    from railwind_ros.data import data_path
    from railwind_ros.physics.mbs import steady
    from railwind_ros.physics.vehicle import available_vehicles

    if args.vehicle not in available_vehicles():
        print(f"railwind steady-factor: unknown vehicle {args.vehicle!r} (bundled: {', '.join(available_vehicles())})",
              file=sys.stderr)
        return 2
    conditions = [c for c in steady.CONDITIONS if data_path("aero", f"{args.vehicle}-{c.ground}.yaml").is_file()]
    if not conditions:
        print(f"railwind steady-factor: {args.vehicle} has no aerodynamic table for any of the grounds "
              f"{sorted({c.ground for c in steady.CONDITIONS})}", file=sys.stderr)
        return 2
    from railwind_ros.physics.vehicle import load_vehicle

    v_max_kmh = load_vehicle(args.vehicle).max_speed_mps * 3.6
    speeds_kmh = tuple(v for v in steady.TABLE_SPEEDS_KMH if v <= v_max_kmh + 1e-6)
    speeds = [v / 3.6 for v in speeds_kmh]
    with _progress_bar(args, f"{args.vehicle}: steady multibody vs quasi-static", "point") as progress:
        res = steady.steady_factor_table(args.vehicle, speeds, conditions=conditions, workers=args.workers,
                                         progress=progress)
    lo = np.nanmin(res.ratio.reshape(len(speeds), -1), axis=1)
    out: dict[str, Any] = {
        "vehicle": args.vehicle,
        "train_speed_kmh": list(speeds_kmh),
        "factor": [round(float(f), 4) for f in res.factor],
        "smallest_ratio": [float(x) for x in lo],
        "conditions": [c._asdict() for c in conditions],
        "levels": list(steady.LEVELS),
        "yaws_deg": [math.degrees(y) for y in steady.YAWS_RAD],
    }
    rows = [(f"{v:.0f}", f"{f:.4f}", f"{x:.4f}", "raises D" if f > 1 else "-")
            for v, f, x in zip(speeds_kmh, res.factor, lo, strict=True)]
    lines = [
        f"{args.vehicle}: steady multibody D / quasi-static D where the quasi-static D is "
        + " or ".join(f"{lv:g}" for lv in steady.LEVELS)
        + f", over {len(conditions)} tracks and yaws " + ", ".join(f"{math.degrees(y):.0f}" for y in steady.YAWS_RAD)
        + " deg",
        *table(rows, head=("V [km/h]", "largest", "smallest", "predictor")),
        "the predictor multiplies its ratio by the largest where it is above 1 (never lowering it)",
    ]
    if args.write:
        path = _write_steady_section(args.vehicle, speeds_kmh, res.factor, conditions)
        lines.append(f"written to {path}")
        out["written"] = str(path)
    return emit(args, out, lines)


_STEADY_MARK = "# --- multibody_steady: written by `railwind steady-factor --write`; do not edit by hand ---"


def _write_steady_section(vehicle: str, speeds_kmh: tuple[float, ...], factor: Any, conditions: list[Any]) -> Any:
    """Replace (or append) the vehicle file's ``multibody_steady:`` section, the file's last block."""
    import datetime

    from railwind_ros.data import data_path
    from railwind_ros.errors import RailwindError
    from railwind_ros.physics.mbs import steady

    path = data_path("vehicles", f"{vehicle}.yaml")
    text = path.read_text(encoding="utf-8")
    if _STEADY_MARK in text:
        text = text[: text.index(_STEADY_MARK)].rstrip("\n") + "\n"
    elif f"\n{steady.SECTION}:" in text:
        raise RailwindError(f"{path} has a {steady.SECTION}: section without the marker line; remove it by "
                            "hand first")
    tracks = "; ".join(f"{c.ground} R {c.curve_radius_m:g} m cant {1000 * c.cant_m:g} mm" for c in conditions)
    source = (f"computed {datetime.date.today().isoformat()} by `railwind steady-factor --vehicle {vehicle} --write` "
              f"(railwind_ros/physics/mbs/steady.py): at each speed the largest steady multibody D over the "
              f"quasi-static D where the latter is {' or '.join(f'{lv:g}' for lv in steady.LEVELS)}, over yaws "
              f"{', '.join(f'{math.degrees(y):.0f}' for y in steady.YAWS_RAD)} deg and tracks: {tracks}")
    vals = ", ".join(f"{float(f):.4f}" for f in factor)
    text += (f"\n{_STEADY_MARK}\n"
             "# The predictor multiplies its ratio by this factor where it is above 1 (never lowering it):\n"
             "# our multibody's steady state lies above the quasi-static D at low speed (bump stops, flange\n"
             "# contact) and below it at high speed (the QSA's lateral vibration force F_V).\n"
             f"{steady.SECTION}:\n"
             f"  source: \"{source}\"\n"
             f"  train_speed: {{unit: km/h, values: [{', '.join(f'{v:g}' for v in speeds_kmh)}]}}\n"
             f"  factor: {{unit: \"1\", values: [{vals}]}}\n")
    path.write_text(text, encoding="utf-8")
    return path


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``eigen``, ``mbs``, ``daf-study``, ``identify``, ``steady-factor`` and ``model-test``."""
    p = command(
        sub, "eigen", _eigen,
        description="Linearise the reduced 31-DOF vehicle at its static equilibrium (creep forces at the "
        "vehicle's eigen speed) and print the car-body roll (lower sway) frequency f_n of "
        "Table 8, the equivalent damping ratios zeta_l, zeta_v, zeta of Eqs. (36)-(38) and the "
        "lowest modes.",
    )
    add_vehicle(p, bundled=True)
    renamed(p, p.add_argument("--train-speed-kmh", type=MOVING_SPEED_KMH, metavar="V",
                              help="train speed for the creep linearisation [km/h], (0, 400] "
                                   "(default: the vehicle's)"), "--speed-kmh")
    p.add_argument("--modes", type=integer(1, 1000, "modes"), default=12, help="number of modes to list (default 12)")
    p.add_argument("--max-frequency-hz", type=quantity(0.0, 1000.0, "Hz", low_open=True), default=30.0,
                   help="highest mode listed [Hz], (0, 1000] (default 30)")
    add_output_options(p, plot=_PLOT)

    p = command(
        sub, "mbs", _mbs,
        description="Run the car out of a tunnel into a one-minus-cosine gust (rise over L to U0, then "
        "steady), wind at the vehicle centre by Eq. (4), quasi-steady loads Eqs. (5)-(9), "
        "31-DOF dynamics from static equilibrium; D_static is the quasi-static D at the final "
        "wind and the same speed (without the QSA's lateral-vibration term).",
    )
    add_vehicle(p, bundled=True)
    add_tunnel_exit(p)
    p.add_argument("--irregularity", action="store_true",
                   help="add the sinusoidal lateral force of Eq. (A1) (identified for model-103 only)")
    add_ground(p)
    p.add_argument("--curve-radius-m", type=CURVE_RADIUS_M, default=math.inf, metavar="R",
                   help="curve radius [m], |R| >= 1; > 0: wind towards the outside of the curve (default straight)")
    p.add_argument("--cant-m", type=CANT_M, default=0.0, metavar="M", help="cant [m], 0-0.2 (default 0)")
    p.add_argument("--settle-s", type=quantity(0.0, 600.0, "s", low_open=True), default=6.0, metavar="S",
                   help="time simulated after the gust's rise [s], (0, 600] (default 6)")
    p.add_argument("--track-length-m", type=quantity(0.0, 1e5, "m", low_open=True), metavar="M",
                   help="track simulated after the tunnel exit [m]; a gust (plus car) longer than it is refused")
    p.add_argument("--step-s", type=STEP_S, default=0.01, metavar="S",
                   help="step of the rosenbrock method [s], (0, 0.05] (default 0.01)")
    p.add_argument("--method", type=choice(METHODS, prog="railwind mbs", option="--method",
                                           aliases={"ros2": "rosenbrock"}),
                   default="rosenbrock",
                   help="integrator: rosenbrock (fixed-step Rosenbrock-W ROS2, default) or a scipy solve_ivp "
                        "method (Radau, BDF, LSODA, RK45, DOP853, RK23)")
    add_output_options(p, plot=_PLOT)

    p = command(
        sub, "daf-study", _daf_study,
        description="All gust cases of Table 7 at 20-120 km/h for the five natural-frequency cases of "
        "Table 8 and the three damping cases of Table 9; a and b of Eq. (35) fitted per case, "
        "the planes of Eqs. (39)-(40) over (f_n, zeta), R^2 of the formula against the "
        "simulations (the paper: 0.91). Uses a process pool (forkserver) on both cores.",
    )
    add_vehicle(p, default="e233", bundled=True)
    add_ground(p)
    p.add_argument("--quick", action="store_true", help="3 x 2 parameter cases, 5 gusts, 3 speeds")
    p.add_argument("--step-s", type=STEP_S, default=0.01, metavar="S",
                   help="step of the rosenbrock method [s], (0, 0.05] (default 0.01)")
    _add_pool_options(p)
    add_output_options(p, plot=_PLOT)

    p = command(
        sub, "identify", _identify,
        description="e233: root search on the car-body roll inertia until the roll-mode eigenvalue is "
        "f_n (0.451 Hz), then Table 8's variations and Table 9's damping ratios beside the "
        "paper. model-103: Appendix A's bisections on K_zs2 and D_ys = D_zs for the measured "
        "free roll vibration (Table A1) and on A_sl, B_sl of Eq. (A1) (Table A2).",
    )
    add_vehicle(p, bundled=True)
    p.add_argument("--target-hz", type=quantity(0.0, 100.0, "Hz", low_open=True), default=0.451,
                   help="f_n to identify for [Hz], (0, 100] (default 0.451)")
    add_output_options(p)

    p = command(
        sub, "steady-factor", _steady_factor,
        description="Compare the multibody model's steady state with the quasi-static analysis where the "
        "latter is at the limit: at every 5 km/h up to 120 km/h, the largest steady multibody D over the "
        "quasi-static D over winds from three yaws on a straight flat track and the field-test curve. The "
        "predictor raises its ratio by this factor where it is above 1; --write stores it in the vehicle file.",
    )
    add_vehicle(p, default="e233", bundled=True)
    p.add_argument("--write", action="store_true",
                   help="store the table in the vehicle file (its multibody_steady: section)")
    _add_pool_options(p)
    add_output_options(p)

    p = command(
        sub, "model-test", _model_test,
        description="The 1/10 model vehicle at 9.8 km/h through the Eq. (34) wind: maximum roll angle "
        "without and with the Eq. (A1) irregularity force beside Table 6, and the maximum "
        "dynamic vs quasi-static D at 10-80 km/h (Fig. 12).",
    )
    add_output_options(p, plot=_PLOT)
