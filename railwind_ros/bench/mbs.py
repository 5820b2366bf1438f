"""Multibody speed: one 20-s tunnel-exit run, and the DAF study, beside per-run ``solve_ivp``.

Goals (issue 5): one run of the 31-DOF model (20 s simulated) at least 50x faster than real time
on one core; the full DAF study (Tables 7 x 8 x 9, 900 runs) in under 5 minutes on two cores,
the quick study under 1 minute. The baseline is the straightforward way on the same model: each
run on its own through :func:`scipy.integrate.solve_ivp` (Radau, the stiff solver that copes with
the creep forces, scipy's sparse finite-difference Jacobian). For the study the baseline is
measured on a sample of the study's runs and scaled to its run count over the same number of
workers (running it in full would take far too long); the sample size is in the row's detail.
"""

from __future__ import annotations

import time
from typing import Any

from railwind_ros.bench import Row, Stat, timings

# (ours repeats, baseline repeats, study baseline sample, study quick?)
SIZES = {"smoke": (2, 1, 1, True), "quick": (3, 1, 3, True), "full": (5, 3, 6, False)}  # one solve_ivp run: ~15 s
WORKERS = 2


def _models() -> tuple[Any, Any, Any]:
    from railwind_ros.physics.aero import AeroTable
    from railwind_ros.physics.mbs.params import load_mbs_params
    from railwind_ros.physics.vehicle import load_vehicle

    return load_mbs_params("e233"), load_vehicle("e233"), AeroTable.load("e233", "flat")


def _single(method: str, *, settle_s: float) -> Any:
    from railwind_ros.physics.mbs.study import TunnelExitCase, run_tunnel_exit

    params, vehicle, table = _models()
    case = TunnelExitCase(20.0, 15.0, 60.0 / 3.6)
    return lambda: run_tunnel_exit(params, vehicle, table, [case], method=method, settle_s=settle_s)


def single_rows(size: str = "quick") -> list[Row]:
    """Real-time factor of one 20-s tunnel-exit run: our integrator vs solve_ivp Radau."""
    n_ours, n_base, _, _ = SIZES[size]
    simulated_s = 20.0
    # lead 0.5 s + passing time (20 + 19.5) m / (60 km/h) = 2.37 s + settle = 20 s
    settle = simulated_s - 0.5 - 39.5 / (60.0 / 3.6)
    ours_fn = _single("ros2", settle_s=settle)
    base_fn = _single("Radau", settle_s=settle)
    ours_run = ours_fn()
    sim_s = float(ours_run.result.time_s[-1])
    ours = Stat.of([sim_s / t for t in timings(ours_fn, repeat=n_ours, min_time_s=0.0)], "multibody run")
    base_t = []
    for _ in range(n_base):
        t0 = time.perf_counter()
        base_run = base_fn()
        base_t.append(time.perf_counter() - t0)
    base = Stat.of([float(base_run.result.time_s[-1]) / t for t in base_t], "solve_ivp Radau run")
    return [Row.from_stats(
        "mbs_realtime_factor", ours, base, unit="x real time",
        goal=">= 50x real time, one 20-s run (one core)", met=ours.median >= 50.0,
        what="31-DOF tunnel-exit run, 20 s simulated, railwind's Rosenbrock integrator",
        baseline_what="the same run through scipy solve_ivp (Radau)",
        detail={"simulated_s": sim_s, "d_max_ours": float(ours_run.d_dynamic_max[0]),
                "d_max_baseline": float(base_run.d_dynamic_max[0])})]


def study_rows(size: str = "quick") -> list[Row]:
    """Wall time of the DAF study on two workers vs per-run solve_ivp scaled to the same runs."""
    from railwind_ros.physics.mbs.study import daf_study, run_tunnel_exit, study_cases

    _, _, n_sample, quick = SIZES[size]
    study = daf_study("e233", quick=quick, workers=WORKERS)
    runs, f_cases, z_cases = study_cases(quick)
    n_runs = len(runs) * len(f_cases) * len(z_cases)
    params, vehicle, table = _models()
    pick = [runs[0], runs[len(runs) // 2], runs[-1], *runs[1::max(1, len(runs) // 6)]]
    per_run = []
    for case in pick[:n_sample]:
        t0 = time.perf_counter()
        run_tunnel_exit(params, vehicle, table, [case], method="Radau")
        per_run.append(time.perf_counter() - t0)
    base = Stat.of([t * n_runs / WORKERS for t in per_run], "solve_ivp study estimate")
    ours = Stat.of([float(study["wall_s"])], "DAF study")
    limit = 60.0 if quick else 300.0
    return [Row.from_stats(
        "daf_study_wall", ours, base, unit="s",
        goal=f"< {limit:.0f} s for {n_runs} runs on {WORKERS} cores", met=ours.median < limit,
        what=f"DAF study, {'quick' if quick else 'full'} set ({n_runs} runs), {WORKERS} workers",
        baseline_what=f"per-run solve_ivp Radau on {len(per_run)} sampled runs, x {n_runs} runs / {WORKERS} workers",
        detail={"runs": n_runs, "r2_planes": study.get("r2_planes"), "baseline_sample_runs": len(per_run)})]
