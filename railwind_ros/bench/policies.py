"""Benchmark of the policy comparison and the gust forecast (issue 11).

Goals:

- ``railwind compare-policies`` on the commuter bag with the multibody truth in under 3 minutes
  (replay through the cores and both policies, then the true ratio of every passage at every speed
  a policy let it run). Reported beside the baseline measured in the same run: the same multibody
  truth without the quasi-static screen (every passage and speed integrated), measured on a slice
  of the pairs and scaled to all of them (``unscreened_truth_s_estimate``, labelled so).
- The gust forecast calibrated on the real Iowa records: for each nominal exceedance probability,
  the fraction of 40-s horizons whose observed largest 3-s gust exceeded the forecast, with its 99 %
  Clopper-Pearson interval (``railwind_ros/analysis/forecast_calibration.py``). Beside it, reported
  and not a goal: the same count on all 17 record channels (every cup too) at 40-s and 120-s
  horizons, where the forecast's 1 % level is exceeded 4-7 % of the time (the tail of real wind is
  heavier than the model's, or the record's rising mean; 10 minutes of record cannot tell which).

``--quick`` uses the 20-min faulty-sensors bag instead of the 4-h commuter bag.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from railwind_ros.analysis.forecast_calibration import CalibrationRow

ROOT = Path(__file__).resolve().parents[2]


def _calibration() -> dict:
    from railwind_ros.analysis.forecast_calibration import REALDATA, calibrate, load_iowa

    if not REALDATA.is_dir():
        return {"calibration": f"skipped: no records at {REALDATA}"}
    out: dict[str, object] = {}
    rows = calibrate(load_iowa(), horizon=40.0)
    for r in rows:
        out[f"calibration_p{r.p:g}"] = (f"{r.exceeded}/{r.n} = {r.fraction:.3f} exceeded, 99 % CI "
                                        f"[{r.ci_low:.3f}, {r.ci_high:.3f}]: {'ok' if r.ok else 'OFF'}")
    out["calibration_ok"] = all(r.ok for r in rows)
    return out


def _storm_calibration(bags: list[str]) -> dict:
    """The same count on the bundled bags' storms (synthetic or scaled: their means change within
    minutes, which the stationary model does not know): reported, not a goal."""
    from railwind_ros.analysis.forecast_calibration import bag_channel, calibrate

    out: dict[str, object] = {}
    for name in bags:
        for r in calibrate([bag_channel(ROOT / "bags" / name)], horizon=40.0, probabilities=(0.1, 0.01)):
            out[f"storm_calibration_{name}_p{r.p:g}"] = (f"{r.exceeded}/{r.n} = {r.fraction:.3f} exceeded, 99 % CI "
                                                        f"[{r.ci_low:.3f}, {r.ci_high:.3f}]: {'ok' if r.ok else 'OFF'}")
    return out


def run(*, quick: bool = False) -> dict:
    """Measure the comparison's phases and the calibration."""
    import math

    from railwind_ros.analysis.policy_compare import _mbs_batch, replay, score, true_ratios
    from railwind_ros.monitoring.policy import load_policy

    bag = ROOT / "bags" / ("faulty-sensors" if quick else "commuter-field-test")
    policies = {"fixed_rule": load_policy("jr-east-2006"), "railwind": load_policy("railwind")}
    c0 = time.process_time()
    t0 = time.perf_counter()
    sites, passages, restricted = replay(bag, policies)
    t_replay = time.perf_counter() - t0
    t0 = time.perf_counter()
    truth = true_ratios(sites, passages, danger="mbs", limit=0.9, policies=list(policies))
    t_truth = time.perf_counter() - t0
    cpu = time.process_time() - c0
    res = score(passages, restricted, 0.9, sites)

    # baseline: integrate a slice of the screened-out pairs too (what the unscreened truth would do)
    import numpy as np

    from railwind_ros.analysis.policy_compare import MBS_LEAD_S, TruthSummary, _exposure_s

    pairs = []
    for p in passages:
        for v, model in p.truth_model.items():
            if model == "qsa (screened)":
                log = sites[p.site_id]
                t = np.asarray(log.t_s)
                g = np.asarray(log.gust_mps)
                b = np.asarray(log.beta_w_rad)
                sel = (t >= p.arrive_s - MBS_LEAD_S) & (t <= p.arrive_s + _exposure_s(log.site, p, v)) & np.isfinite(g)
                pairs.append((p, v, t[sel] - p.arrive_s, g[sel], b[sel]))
    n_slice = min(len(pairs), 24)
    per_pair = math.nan
    if n_slice:
        t0 = time.perf_counter()
        _mbs_batch(passages[0].vehicle_type, sites, pairs[:n_slice], TruthSummary())
        per_pair = (time.perf_counter() - t0) / n_slice
    est_unscreened = t_truth + per_pair * len(pairs) if n_slice else t_truth
    total = t_replay + t_truth
    fixed, ours = res["fixed_rule"], res["railwind"]
    return {
        "bag": bag.name,
        "passages": len(passages),
        "replay_s": t_replay,
        "true_ratios_s": t_truth,
        "compare_total_s": total,
        "compare_cpu_s": cpu,  # this process's CPU time: what the wall time would be on an idle core
        "pairs_judged": truth.pairs,
        "multibody_integrated": truth.integrated,
        "screened_quasi_static": truth.screened,
        "wheel_lift_quasi_static": truth.wheel_lift,
        "max_mbs_over_qsa": truth.max_mbs_over_qsa,
        "unscreened_truth_s_estimate": est_unscreened,
        "truth_speedup_vs_unscreened": est_unscreened / t_truth if t_truth > 0 else math.nan,
        "railwind_missed": ours["missed_dangers"],
        "railwind_restriction_cut": 1 - ours["restricted_time_s"] / fixed["restricted_time_s"]
        if fixed["restricted_time_s"]
        else math.nan,
        # reported beside the cut, not a goal: restricted time weighted by the share of speed taken
        "railwind_speed_taken_cut": 1 - ours["speed_taken_time_s"] / fixed["speed_taken_time_s"]
        if fixed["speed_taken_time_s"]
        else math.nan,
        **_calibration(),
        **(
            _storm_calibration(["real-turbulence"])
            if quick
            else _storm_calibration(["commuter-field-test", "real-turbulence", "tunnel-exit"])
        ),
        "goal": (
            "compare-policies on the commuter bag with the multibody truth < 180 s; "
            "calibration within the 99 % interval"
        ),
        "met": bool(total < 180.0) if not quick else "n/a (--quick: not the commuter bag)",
    }


def rows(size: str = "quick") -> list[dict]:
    """The rows of ``railwind bench policies`` (railwind_ros/bench/suite.py): the comparison's wall time
    beside the unscreened multibody truth (today's method, measured on a slice and scaled), and one
    row per nominal exceedance probability of the forecast's calibration on the real Iowa records
    (observed exceedance fraction beside the nominal probability; met = inside the 99 % interval)."""
    from railwind_ros.analysis.forecast_calibration import REALDATA, calibrate, load_iowa

    res = run(quick=size != "full")
    full = size == "full"
    out: list[dict] = [{
        "name": "compare_policies", "ours": res["compare_total_s"], "baseline": res["unscreened_truth_s_estimate"],
        "unit": "s", "goal": "< 180 s on the commuter bag, multibody truth" if full else "n/a (not the commuter bag)",
        "met": bool(res["compare_total_s"] < 180.0) if full else None,
        "what": f"compare-policies on {res['bag']} ({res['passages']} passages), replay + multibody truth",
        "baseline_what": "the same truth with every passage and speed integrated (slice, scaled)",
        **{k: v for k, v in res.items() if k not in ("goal", "met")},
    }]
    if REALDATA.is_dir() and size != "smoke":
        for r in calibrate(load_iowa(), horizon=40.0):
            out.append(_exceedance_row(
                r, f"forecast_exceedance_p{r.p:g}", bool(r.ok),
                f"inside the 99 % interval [{r.ci_low:.3f}, {r.ci_high:.3f}] of {r.n} horizons",
                "fraction of 40-s horizons (Iowa records) above the forecast"))
        out += _every_record_rows()
    return out


#: Horizons of the wider calibration: the decision that counts (about 40 s: the alert margin and the
#: passage) and a train's first report (about 130 s: 90 s ahead, plus both).
EVERY_RECORD_HORIZONS_S = (40.0, 120.0)


def _every_record_rows() -> list[dict]:
    """The same count on all 17 channels of the records (every cup as well), at the shortest and the
    longest horizon the predictor uses. Instruments at one height see the same gusts, so the
    interval (which assumes independent horizons) is too narrow here: a row outside it is a warning
    about the forecast's tail on real wind, not a settled verdict; reported, not the test's goal."""
    from railwind_ros.analysis.forecast_calibration import calibrate, load_iowa

    out = []
    channels = load_iowa(every_cup=True)
    for horizon in EVERY_RECORD_HORIZONS_S:
        for r in calibrate(channels, horizon=horizon, probabilities=(0.1, 0.05, 0.01)):
            out.append(_exceedance_row(
                r, f"forecast_exceedance_every_record_{horizon:g}s_p{r.p:g}", None,
                f"reported, not a goal: 99 % interval [{r.ci_low:.3f}, {r.ci_high:.3f}] of {r.n} horizons "
                "if they were independent (they are not: several instruments a height)",
                f"fraction of {horizon:g}-s horizons above the forecast, {len(channels)} record channels",
                inside_interval=bool(r.ok)))
    return out


def _exceedance_row(r: CalibrationRow, name: str, met: bool | None, goal: str, what: str, **extra: object) -> dict:
    """A calibration row: the observed exceedance fraction beside the nominal probability."""
    return {"name": name, "ours": r.fraction, "baseline": r.p, "unit": "1", "goal": goal, "met": met, "what": what,
            "baseline_what": "nominal exceedance probability", "repeats": r.n, **extra}
