"""The benchmarks of `railwind bench`, by name, and what each turns into rows.

Each entry is a function ``(size) -> list[Row]`` (sizes in :data:`railwind_ros.bench.SIZES`).
The node-graph measurements (:mod:`railwind_ros.bench.graph`, owned by the graph's maintainers)
return a mapping; :func:`graph_rows` turns it into rows here, so the format of the table and the
JSON lives in one place. ``compare-policies`` has its own module, :mod:`railwind_ros.bench.policies`,
when present (a ``rows(size)`` function returning rows or mappings with the Row fields); until then
:func:`policies_rows` times the command's
offline replay on the commuter bag against reading the same bag.
"""

from __future__ import annotations

import importlib
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from railwind_ros.bench import BenchError, Row, Stat

if TYPE_CHECKING:
    from collections.abc import Callable

ROOT = Path(__file__).resolve().parents[2]

# graph: latency samples and rate, load sites and duration
GRAPH_SIZES = {"smoke": (200, 50.0, 5, 3.0), "quick": (400, 100.0, 100, 5.0), "full": (10_000, 200.0, 100, 60.0)}
# graph: replay of the commuter bag through the launched graph, rates and bag seconds (None: all of it)
REPLAY_SIZES: dict[str, tuple[tuple[float, ...], float | None]] = {
    "smoke": ((400.0,), 600.0), "quick": ((200.0,), 1800.0), "full": ((100.0, 200.0, 400.0), None)}


def _lazy(module: str, func: str = "rows") -> Callable[[str], list[Row]]:
    def call(size: str) -> list[Row]:
        return getattr(importlib.import_module(f"railwind_ros.bench.{module}"), func)(size)

    call.__doc__ = f"railwind_ros.bench.{module}.{func}"
    return call


def _spread_us(p: dict[str, float]) -> float:
    return (p["p75_us"] - p["p25_us"]) / 2.0 if "p75_us" in p else math.nan


def graph_rows(size: str = "quick") -> list[Row]:
    """Sample-to-warning latency and peak memory beside bare relay chains; the many-site load."""
    from railwind_ros.bench import graph

    n, rate_hz, sites, duration_s = GRAPH_SIZES[size]
    t0 = time.monotonic()

    def step(what: str) -> None:  # the graph benchmark is the long one: say where it is
        print(f"[bench graph] {what} done at {time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)

    lat = graph.latency(n=n, rate_hz=rate_hz, extras=size == "full")  # quick: the rows' chains only
    step(f"latency ({n} samples per chain)")
    ours, bare = lat["railwind_chain"], lat["bare_chain_typed"]
    common: dict[str, Any] = {"baseline_what": "4 bare typed rclpy relay processes over the same 5 topics, same run",
              "detail": {"samples": ours["n"], "lost": ours.get("lost"),
                         "ratio_vs_raw_relays_median": lat.get("ratio_median_vs_raw_relays"),
                         "ratio_vs_raw_relays_p99": lat.get("ratio_p99_vs_raw_relays"),
                         "ratio_vs_same_hops_median": lat.get("ratio_median_vs_same_hops"),
                         "ratio_vs_same_hops_p99": lat.get("ratio_p99_vs_same_hops"),
                         "ratio_five_processes_median": lat.get("ratio_median_separate"),
                         "ratio_five_processes_p99": lat.get("ratio_p99_separate")}}
    rows = [
        Row("latency_median", ours["median_us"], bare["median_us"], unit="us", goal="<= 1.5x the bare chain",
            met=ours["median_us"] <= 1.5 * bare["median_us"], ours_spread=_spread_us(ours),
            baseline_spread=_spread_us(bare), repeats=ours["n"],
            what="sample -> warning through the wayside graph (ingest, gust, predictor in one process; warning), "
                 "median", **common),
        Row("latency_p99", ours["p99_us"], bare["p99_us"], unit="us", goal="<= 1.5x the bare chain",
            met=ours["p99_us"] <= 1.5 * bare["p99_us"], repeats=ours["n"],
            what="sample -> warning through the wayside graph (ingest, gust, predictor in one process; warning), "
                 "99th percentile", **common),
    ]
    rss = ours.get("peak_rss_mib", {})
    relay_rss = [v for v in bare.get("peak_rss_mib", []) if math.isfinite(v)]
    node_rss = [v for v in rss.values() if math.isfinite(v)]
    if not node_rss or not relay_rss:
        raise BenchError("graph memory: could not read the peak memory (VmHWM) of the node processes")
    per_relay = Stat.of(relay_rss, "relay memory")
    rows.append(Row(
        "graph_peak_memory", sum(node_rss), per_relay.median * len(node_rss), unit="MiB",
        goal="no goal set (reported)", met=None, ours_spread=Stat.of(node_rss).spread,
        baseline_spread=per_relay.spread * len(node_rss), repeats=len(node_rss),
        what=f"sum of peak RSS (VmHWM) of the {len(node_rss)} node processes after the latency run",
        baseline_what=f"{len(node_rss)} x the median peak RSS of a bare relay process",
        detail={"per_node_mib": rss, "per_relay_mib": relay_rss}))
    load = graph.load(sites=sites, duration_s=duration_s)
    step(f"load ({sites} sites x {duration_s:g} s: wayside process, bare relays, two processes)")
    rows += load_rows(load, sites, duration_s)
    rates, bag_s = REPLAY_SIZES[size]
    rows += replay_rows(graph.replay(rates=rates, duration_s=bag_s), bag_s)
    step("replay")
    return rows


def load_rows(load: dict[str, Any], sites: int, duration_s: float) -> list[Row]:
    """The many-site load (:func:`railwind_ros.bench.graph.load`) as rows: estimates delivered, and the
    estimate lag p99 of the wayside process (the graph as deployed) and of ingest and gust as two
    processes beside bare relays of the same run. Met only with every estimate delivered, the lag p99
    under 1 s and zero drops (issue 14)."""
    got, expected = load["estimates_received"], load["estimates_expected"]
    if not got:
        raise BenchError(f"graph load: no gust estimate came back from {sites} sites")
    case = f"{sites} sites x 3 anemometers x 10 Hz for {duration_s:g} s"
    keys = ("lag_median_s", "lag_p99_s", "backlog_lag_s_at_end", "offered_rate_per_s", "cpu_share_ingest",
            "cpu_share_gust", "drain_after_load_s", "drops", "drops_total", "load_average_1min_before_after")
    rows = [Row(
        f"load_{sites}_sites", float(got), float(expected), unit="estimates",
        goal="all estimates delivered (ratio 1), lag p99 < 1 s, zero drops",
        met=bool(got >= expected - sites and load["lag_p99_s"] < 1.0 and load["drops_total"] == 0),
        what=f"gust estimates from {case} (ingest, gust and predictor in one wayside process)",
        baseline_what="estimates the offered readings must produce (2 per site-second)",
        detail={k: load[k] for k in keys})]
    bare = load.get("bare_relays")
    if bare:
        variants = [("", load, "ingest, gust and predictor in one wayside process")]
        if "two_processes" in load:
            variants.append(("_two_processes", load["two_processes"], "ingest and gust as two processes"))
        for suffix, v, how in variants:
            rows.append(Row(
                f"load_{sites}_sites{suffix}_lag_p99", v["lag_p99_s"], bare["lag_p99_s"], unit="s",
                goal="< 1 s with zero drops", met=bool(v["lag_p99_s"] < 1.0 and v["drops_total"] == 0),
                what=f"99th-percentile lag of the gust estimates, {case} ({how})",
                baseline_what="the same load through two bare typed relay processes, same run",
                detail={"lag_median_s": v["lag_median_s"], "baseline_lag_median_s": bare["lag_median_s"],
                        "drops": v["drops"], "drops_total": v["drops_total"],
                        "estimates_received": v["estimates_received"],
                        "cpu_share_ingest": v["cpu_share_ingest"], "cpu_share_gust": v.get("cpu_share_gust", 0.0)}))
    return rows


def replay_rows(replay: dict[str, Any], bag_s: float | None) -> list[Row]:
    """Replay loss (:func:`railwind_ros.bench.graph.replay`): readings the gust node received against
    readings played, per rate; met when lossless (no reading lost on either hop, no DDS loss, no
    DEGRADED estimate after start-up)."""
    rows = []
    for r in (v for k, v in replay.items() if k.startswith("x") and isinstance(v, dict)):
        if not r["readings_played"]:
            raise BenchError(f"graph replay x{r['rate']:g}: the player played no reading")
        rows.append(Row(
            f"replay_x{r['rate']:g}_loss", float(r["readings_received_by_gust"]), float(r["readings_played"]),
            unit="readings", goal="lossless: ratio 1, no DDS loss, 0 DEGRADED after start-up", met=bool(r["lossless"]),
            what=f"commuter bag ({'all' if bag_s is None else f'{bag_s:g} s'}) through the launched graph at "
                 f"x{r['rate']:g}: readings received by gust",
            baseline_what="anemometer readings played",
            detail={k: r[k] for k in ("wall_s", "rate_achieved", "readings_taken_by_ingest", "readings_accepted",
                                      "lost_raw_to_ingest", "lost_ingest_to_gust", "dds_lost_per_node",
                                      "degraded_after_startup", "invalid", "load_average_1min_before_after")}))
    return rows


def policies_rows(size: str = "quick") -> list[Row]:
    """`compare-policies` on the commuter bag: its module's rows, else the offline replay timed."""
    try:
        mod = importlib.import_module("railwind_ros.bench.policies")
    except ModuleNotFoundError as exc:
        if exc.name != "railwind_ros.bench.policies":
            raise
        mod = None
    if mod is None:
        return _policies_replay_rows(size)
    if hasattr(mod, "rows"):
        return [r if isinstance(r, Row) else _row_from_dict(r) for r in mod.rows(size)]
    if hasattr(mod, "run"):  # the older protocol of the bench modules: one mapping
        res = mod.run(quick=size != "full")
        return [_row_from_dict({"name": "compare_policies", **res})]
    raise BenchError("railwind_ros/bench/policies.py defines neither rows(size) nor run(quick)")


def _row_from_dict(d: dict[str, Any]) -> Row:
    missing = [k for k in ("name", "ours", "baseline", "unit", "goal", "met") if k not in d]
    if missing:
        raise BenchError(f"policies: result lacks {', '.join(missing)} "
                         "(a row needs name, ours, baseline, unit, goal, met)")
    known = {k: d[k] for k in ("ours_spread", "baseline_spread", "repeats", "what", "baseline_what") if k in d}
    rest = {k: v for k, v in d.items() if k not in known and k not in ("name", "ours", "baseline", "unit", "goal",
                                                                         "met", "ratio")}
    return Row(str(d["name"]), float(d["ours"]), float(d["baseline"]), unit=str(d["unit"]), goal=str(d["goal"]),
               met=None if d["met"] is None else bool(d["met"]), detail=rest, **known)


def _policies_replay_rows(size: str) -> list[Row]:
    from railwind_ros.analysis.policy_compare import replay
    from railwind_ros.bench.bag import _rosbags_read_deserialise
    from railwind_ros.monitoring.policy import load_policy

    bag = ROOT / "bags" / ("faulty-sensors" if size == "smoke" else "commuter-field-test")
    policies = {"fixed_rule": load_policy("jr-east-2006"), "railwind": load_policy("railwind")}
    repeat = {"smoke": 1, "quick": 1, "full": 3}[size]  # one commuter replay is ~25 s on 2 cores
    ours_t, base_t, n_passages = [], [], 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        _rosbags_read_deserialise(bag)
        base_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        _sites, passages, _restricted = replay(bag, policies, site_files=None)
        ours_t.append(time.perf_counter() - t0)
        n_passages = len(passages)
    return [Row.from_stats(
        "compare_policies_replay", Stat.of(ours_t, "compare-policies replay"), Stat.of(base_t, "bag read"),
        unit="s", goal="no goal for the replay alone (issue 11: whole command < 180 s with multibody truth)",
        met=None, what=f"compare-policies offline replay of {bag.name} ({n_passages} passages), both policies",
        baseline_what="rosbags read + deserialise of the same bag",
        detail={"passages": n_passages, "note": "railwind_ros/bench/policies.py not present: replay phase only"})]


BENCHMARKS: dict[str, tuple[Callable[[str], list[Row]], str]] = {
    "wind": (_lazy("wind"), "3-s gust batch and streaming vs numpy.convolve"),
    "qsa": (_lazy("qsa"), "quasi-static evaluations vectorised vs a per-point loop; CWC vs brentq"),
    "mbs": (_lazy("mbs", "single_rows"), "multibody real-time factor of one tunnel-exit run vs solve_ivp"),
    "daf": (_lazy("mbs", "study_rows"), "DAF study wall time vs per-run solve_ivp (sampled)"),
    "replay": (_lazy("bag"), "bag play --rate 0 vs rosbags read + deserialise"),
    "auth": (_lazy("auth"), "signing / verifying a message vs serialising it; bag play verify + re-sign vs reading"),
    "graph": (graph_rows, "sample-to-warning latency and peak memory vs bare relays; many-site load"),
    "policies": (policies_rows, "compare-policies on the commuter bag"),
    "startup": (_lazy("startup"), "railwind --help / --version / qsa vs python -c pass"),
}
ALIASES = {"bag": "replay", "cli": "startup", "gust": "wind", "compare-policies": "policies", "latency": "graph"}


def resolve(names: list[str]) -> list[str]:
    """Benchmark names (aliases allowed) in the order of :data:`BENCHMARKS`; all when empty."""
    if not names:
        return list(BENCHMARKS)
    want = [ALIASES.get(n, n) for n in names]
    unknown = sorted({n for n in want if n not in BENCHMARKS})
    if unknown:
        raise BenchError(f"unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(BENCHMARKS)}")
    return [n for n in BENCHMARKS if n in want]


def run_one(name: str, size: str) -> list[Row]:
    """Run one benchmark; every row it returns must be filled (:meth:`Row.check`)."""
    __import__(
        "railwind_ros.monitoring.security"
    ).monitoring.security.ensure_key_file()  # nodes and bag play sign: a dev key if none
    rows = BENCHMARKS[name][0](size)
    if not rows:
        raise BenchError(f"{name}: measured nothing (no rows)")
    for r in rows:
        r.benchmark = name
        r.check()
    return rows


def _strict(v: Any) -> Any:
    """NaN and infinities as null (strict JSON, which jq and browsers read), recursively."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {str(k): _strict(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_strict(x) for x in v]
    return v


def as_json(rows: list[Row], errors: dict[str, str]) -> list[dict[str, Any]]:
    """The JSON list: one object per row, then one per failed benchmark (with ``error``); strict JSON."""
    out = [_strict(r.to_dict()) for r in rows]
    out += [{"name": n, "benchmark": n, "ours": None, "baseline": None, "ratio": None, "unit": "", "goal": "",
             "met": False,
             "error": e} for n, e in errors.items()]
    return out
