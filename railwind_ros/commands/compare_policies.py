"""`railwind compare-policies BAG`: score railwind's physics policy against the fixed wind rule.

Replays the bag offline through the same cores as the node graph (validation, 3-s gust, wind
statistics and the gust forecast over each train's exposure, predictor) and both warning policies,
then judges every passage at the speed each policy let the train run: its own speed if NORMAL or
ADVISORY, the recommended limit if RESTRICT, not at all if STOP. A passage is safe if its true
ratio (reduced multibody model, or quasi-static with --danger qsa) stays at or below the limit over
its whole exposure; a missed danger otherwise (railwind_ros/analysis/policy_compare.py explains the scores
and the quasi-static screen that spares the multibody model the calm passages).

The aim of railwind's policy: at least 50 % less restricted time than the fixed rule with zero
missed dangers. --passages writes the per-passage table (CSV, km/h), --plot the gust over time
with each policy's restricted periods, the dangers and the misses.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from typing import Any

from railwind_ros.commands._args import command
from railwind_ros.commands._output import add_output_options, dumps, pyplot, save_figure, table
from railwind_ros.errors import RailwindError

POLICIES = ("fixed_rule", "railwind")


def _bar(desc: str, total: int, args: argparse.Namespace) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=args.json or args.quiet, file=sys.stderr, leave=True,
                bar_format="{desc:<22} {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}]")


def _run(args: argparse.Namespace) -> int:
    from railwind_ros.analysis.policy_compare import danger_count, passage_rows, replay, score, true_ratios
    from railwind_ros.monitoring.policy import load_policy

    policies = {"fixed_rule": load_policy(args.fixed), "railwind": load_policy(args.policy)}
    limit = policies["railwind"].limit
    t0 = time.perf_counter()
    bar = _bar("replay", 100, args)

    def progress(frac: float) -> None:
        bar.n = int(100 * frac)
        bar.refresh()

    sites, passages, restricted = replay(args.bag, policies, site_files=args.site, progress=progress,
                                         forecast=not args.no_forecast)
    bar.close()
    t_replay = time.perf_counter() - t0
    if not passages:
        raise RailwindError(f"{args.bag}: no train passages (TrainApproach messages) to score")
    bar = None

    def mbs_progress(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = _bar(f"{args.danger} true ratios", total, args)
        bar.n = done
        bar.refresh()

    truth = true_ratios(
        sites, passages, danger=args.danger, limit=limit, policies=list(POLICIES), progress=mbs_progress
    )
    if bar is not None:
        bar.close()
    t_truth = time.perf_counter() - t0 - t_replay
    res = score(passages, restricted, limit, sites)
    fixed, ours = res["fixed_rule"], res["railwind"]
    cut = 1 - ours["restricted_time_s"] / fixed["restricted_time_s"] if fixed["restricted_time_s"] > 0 else math.nan
    summary = {
        **res,
        "passages": len(passages),
        "dangers": danger_count(passages, limit),
        "limit": limit,
        "danger_model": args.danger,
        "forecast": not args.no_forecast,
        "restriction_reduction": cut,
        "aim_met": bool(cut >= 0.5 and ours["missed_dangers"] == 0),
        "truth": {"pairs": truth.pairs, "multibody_runs": truth.integrated, "screened_quasi_static": truth.screened,
                  "wheel_lift_quasi_static": truth.wheel_lift,
                  "no_wind": truth.no_wind, "diverged": truth.diverged, "max_mbs_over_qsa": truth.max_mbs_over_qsa,
                  "numpy_fp_events": truth.fp_events},
        "wall_s": {"replay": t_replay, "true_ratios": t_truth},
    }
    rows = passage_rows(passages, list(POLICIES), limit)
    if args.passages:
        _write_passages(args.passages, rows)
    if args.plot:
        _plot(args.plot, args.bag, sites, passages, limit)
    if args.json:
        print(dumps(summary))
        return 0
    print(f"\n{args.bag}: {len(passages)} passages, {summary['dangers']} with a true ratio above D_lim = {limit:.2f} "
          f"at their own speed ({args.danger} model"
          + (f"; {truth.integrated} multibody runs, {truth.screened} screened and {truth.wheel_lift} wheel-lift "
             "passages quasi-static" if args.danger == "mbs" else "")
          + ")\n")
    print("\n".join(table([(name, f"{res[name]['restricted_time_s'] / 60:.1f} min",
                             f"{res[name]['speed_taken_time_s'] / 60:.1f} min", res[name]["trains_restricted"],
                             res[name]["missed_dangers"]) for name in POLICIES],
                           head=("policy", "restricted time", "speed-weighted", "trains restricted",
                                 "missed dangers"))))
    print("(speed-weighted: restricted time times the share of speed taken away, STOP all of it; reported, "
          "the aim is on restricted time)")
    if truth.integrated:
        print(f"\nmultibody / quasi-static ratio of the integrated passages: at most {truth.max_mbs_over_qsa:.3f}"
              + (f"; {truth.diverged} runs diverged (counted as dangers)" if truth.diverged else ""))
    if truth.fp_events:
        print(f"note: {truth.fp_events} numpy floating-point overflow events inside the multibody model "
              "(railwind_ros/physics/mbs/contact.py, fully unloaded wheels); results checked finite")
    if truth.no_wind:
        print(f"\n{truth.no_wind} passages had no wind data over their exposure and could not be judged")
    print(f"\nrailwind restricts {100 * cut:.0f} % less than the fixed rule; aim (>= 50 % less, 0 missed): "
          f"{'met' if summary['aim_met'] else 'NOT met'}   [replay {t_replay:.0f} s, true ratios {t_truth:.0f} s]")
    return 0


def _write_passages(path: str, rows: list[dict[str, Any]]) -> None:
    """CSV, one row a passage; speeds in km/h (the human edge), ratios as they are."""
    out = []
    for r in rows:
        o: dict[str, Any] = {}
        for k, v in r.items():
            if k.endswith("_mps"):
                o[k[:-4] + "_kmh"] = round(float(v) * 3.6, 1) if math.isfinite(float(v)) else ""
            elif isinstance(v, float):
                o[k] = round(v, 4) if math.isfinite(v) else ("inf" if v > 0 and math.isinf(v) else "")
            else:
                o[k] = v
        out.append(o)
    try:
        with open(path, "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(out[0]))
            w.writeheader()
            w.writerows(out)
    except OSError as exc:
        raise RailwindError(f"cannot write passage table {path}: {exc.strerror}") from None


def _plot(path: str, bag: str, sites: dict, passages: list, limit: float) -> None:
    import numpy as np

    fig, axes = pyplot().subplots(len(sites), 1, figsize=(12, 4.5 * len(sites)), squeeze=False)
    for ax, (sid, log) in zip(axes[:, 0], sites.items(), strict=True):
        t = np.asarray(log.t_s)
        t0 = t[0] if t.size else 0.0
        tm = (t - t0) / 60.0
        ax.plot(tm, np.asarray(log.gust_mps) * 3.6, lw=0.6, color="0.3", label="3-s gust at the vehicle")
        top = float(np.nanmax(np.asarray(log.gust_mps))) * 3.6 if t.size else 1.0
        for k, (name, color) in enumerate((("fixed_rule", "tab:orange"), ("railwind", "tab:blue"))):
            flags = np.asarray(log.restricted.get(name, []), dtype=bool)
            if flags.size == tm.size and flags.any():
                ax.fill_between(tm, top * (1.02 + 0.04 * k), top * (1.05 + 0.04 * k), where=flags, color=color,
                                step="post", label=f"{name} restricting")
        ps = [p for p in passages if p.site_id == sid]
        dz = [p for p in ps if p.d_own > limit]
        if dz:
            ax.scatter([(p.arrive_s - t0) / 60 for p in dz], [p.gust_at_arrival_mps * 3.6 for p in dz], marker="^",
                       color="k", zorder=3, label=f"danger (D > {limit:.2f} at own speed)")
        for name, color, mk in (("fixed_rule", "tab:orange", "x"), ("railwind", "tab:red", "X")):
            miss = [p for p in ps if p.ratio_at(p.run_speed(name)) > limit]
            if miss:
                ax.scatter(
                    [(p.arrive_s - t0) / 60 for p in miss],
                    [p.gust_at_arrival_mps * 3.6 for p in miss],
                    marker=mk,
                    s=80,
                    color=color,
                    zorder=4,
                    label=f"missed by {name}",
                )
        ax.set_title(f"{bag}: site {sid}")
        ax.set_xlabel("time from start [min]")
        ax.set_ylabel("wind [km/h]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    save_figure(fig, path)


def register(sub: argparse._SubParsersAction) -> None:
    p = command(sub, "compare-policies", _run, description=__doc__, raw=True)
    p.add_argument("bag", help="bag with raw anemometer readings and TrainApproach messages")
    p.add_argument(
        "--site", action="append", help="site file for the bag's site (default: the bundled one with its site_id)"
    )
    p.add_argument("--policy", default="railwind", help="railwind's policy (name or YAML; default: %(default)s)")
    p.add_argument("--fixed", default="jr-east-2006", help="the fixed rule (name or YAML; default: %(default)s)")
    p.add_argument(
        "--danger",
        choices=["mbs", "qsa"],
        default="mbs",
        help="model of the true ratio of a passage: reduced multibody on the recorded gust (default) or quasi-static",
    )
    p.add_argument(
        "--passages",
        metavar="CSV",
        help="write the per-passage table: train, arrival, speed, each policy's "
        "decision and run speed, true ratio at that speed, safe or missed",
    )
    p.add_argument(
        "--no-forecast",
        action="store_true",
        help="railwind decides on the current gust instead of the forecast over the exposure (for comparison)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    add_output_options(p, plot="draw the gust over time, each policy's restricted periods, dangers and misses",
                       json_help="one JSON object with a member per policy")
