"""`railwind demo`: the main job on the bundled field-test bag, in real processes over real DDS.

1. starts the node graph for the bag's site as a wayside computer runs it (`railwind launch
   --wayside`: ingest, gust and predictor in one ``wayside`` process, readings and estimates handed
   over in memory; trains and warning one process each; ``--separate-processes``: one process per
   node);
2. starts `railwind bag record` on the outputs (gust estimates, predictions, operator alerts,
   diagnostics) into ``results/demo-<time>/``;
3. replays the commuter field-test bag (4 h of natural wind, 237 E233 passages) with
   `railwind bag play` at ``--rate`` times real time;
4. reads the recorded bag back and prints what it says, with nothing filtered out: what the gust
   node published (count, maximum 3-s gust, beside the same maximum computed offline from the bag
   by batch Eq. B2), the trains by final state, a table of the worst warning per train (level,
   predicted ratio, recommended speed), and the path of the recorded bag.

It exits non-zero if the recorded alerts break what an operator relies on
(:mod:`railwind_ros.monitoring.alert_audit`): a passed train that was not cleared, an alert after a train's
clear, a ghost fail-safe after a train's ``passed`` report, a reported train never warned before its
clear, or a stamp outside the bag's time range.

The nodes run on the wall clock (no ``/clock``): estimates, predictions and warnings are stamped
with the bag's sample times (data time), so holds and summaries are in bag time whatever the
replay speed.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from railwind_ros.commands._args import integer, quantity
from railwind_ros.errors import RailwindError

#: --rate: a replay speed [x real time].
RATE = quantity(0.0, 10_000.0, "x real time", low_open=True)

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_BAG = ROOT / "bags" / "commuter-field-test"
LEVELS = ("NORMAL", "ADVISORY", "RESTRICT", "STOP")
#: The graph is through once no prediction nor alert came for this long after the player ended [s];
#: longer than the warning node's re-send period, shorter than anything a user would wait for.
QUIET_S = 4.0
DRAIN_MAX_S = 300.0


class DemoError(RailwindError):
    """The demo could not run (missing bag, a node failed to start)."""


def offline_gust(bag: Path, site_file: str = "field-test") -> tuple[float, float]:
    """Max batch 3-s gust (Eq. B2 on the reference sensor, height-corrected) from the bag, and its time."""
    import numpy as np

    from railwind_ros.bag.player import open_reader
    from railwind_ros.monitoring.site import load_site
    from railwind_ros.physics.site_gust import batch_site_gust
    from railwind_ros.typestore import typestore

    site = load_site(site_file)
    store = typestore()
    reader = open_reader(bag)
    per: dict[str, tuple[list[float], list[float]]] = {}
    try:
        for conn, _, raw in reader.messages():
            if conn.topic != site.raw_topic:
                continue
            m: Any = store.deserialize_cdr(raw, conn.msgtype)
            t, v = per.setdefault(m.sensor_id, ([], []))
            t.append(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
            v.append(m.speed_mps)
    finally:
        reader.close()
    tg, g = batch_site_gust({k: (np.array(a), np.array(b)) for k, (a, b) in per.items()}, site)  # B2, 2-of-N vote
    i = int(np.argmax(g))
    return float(g[i]), float(tg[i])


def read_topics(bag: Path, topics: set[str]) -> dict[str, list[object]]:
    """Every message of ``topics`` in a bag, deserialized, in recorded order."""
    from railwind_ros.bag.player import open_reader
    from railwind_ros.typestore import bag_typestore

    got: dict[str, list[object]] = {t: [] for t in topics}
    reader = open_reader(bag)
    store = bag_typestore(reader.connections)  # a recording of an older railwind reads as it was written
    try:
        for conn, _, raw in reader.messages():
            if conn.topic in topics:
                got[conn.topic].append(store.deserialize_cdr(raw, conn.msgtype))
    finally:
        reader.close()
    return got


def bag_range_s(bag: Path) -> tuple[float, float]:
    """First and last message time of a bag [s]."""
    from railwind_ros.bag.player import open_reader

    reader = open_reader(bag)
    try:
        return reader.start_time * 1e-9, (reader.end_time - 1) * 1e-9
    finally:
        reader.close()


def _fmt(t_s: float) -> str:
    return datetime.fromtimestamp(t_s, tz=UTC).strftime("%Y-%m-%d %H:%M:%S")


def _stop(procs: list[subprocess.Popen], timeout: float = 15.0) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()


def _run(args: argparse.Namespace) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from railwind_msgs.msg import GustEstimate, WheelUnloadingPrediction, WheelUnloadingWarning

    from railwind_ros.monitoring.site import load_site
    from railwind_ros.nodes.common import ALERT_QOS, ESTIMATE_QOS, LOSSLESS_SUB_QOS, make_executor, stamp_to_s
    from railwind_ros.nodes.secure import secure_subscription
    from railwind_ros.nodes.warning import ALERT_TOPIC

    bag = Path(args.bag)
    if not bag.exists():
        raise DemoError(f"{bag}: bag not found (remake it with `railwind bag generate commuter -o {bag}`)")
    site = load_site(args.site)
    __import__("railwind_ros.monitoring.security").monitoring.security.ensure_key_file(
        notice=lambda s: print(f"[demo] {s}", flush=True)
    )
    out = Path(args.results) / f"demo-{datetime.now(tz=UTC).strftime('%Y%m%dT%H%M%SZ')}"
    out.parent.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    # a fresh warning journal per run: a replay must not inherit the trains cleared by the last one
    env["RAILWIND_STATE_DIR"] = str(out.with_name(out.name + "-state"))
    py = sys.executable
    t0 = time.monotonic()
    print(f"[demo] starting the node graph for site {site.site_id} ...", flush=True)
    graph = subprocess.Popen(
        [py, "-m", "railwind_ros.cli", "launch", "--site", args.site, "--log-level", "warn",
         *([] if args.separate_processes else ["--wayside"])], env=env
    )
    procs = [graph]
    gusts: list[GustEstimate] = []
    warnings: list[WheelUnloadingWarning] = []
    rclpy.init(args=["railwind_demo"])
    node = rclpy.create_node("demo_summary")
    secure_subscription(node, GustEstimate, site.gust_topic, gusts.append, LOSSLESS_SUB_QOS)  # authenticated only
    secure_subscription(node, WheelUnloadingWarning, ALERT_TOPIC, warnings.append, ALERT_QOS)
    heard = [time.monotonic(), 0.0]  # when the last prediction came, and the latest data time predicted on

    def on_prediction(m: WheelUnloadingPrediction) -> None:
        heard[0], heard[1] = time.monotonic(), max(heard[1], stamp_to_s(m.header.stamp))

    secure_subscription(node, WheelUnloadingPrediction, site.predictions_topic, on_prediction, ESTIMATE_QOS)
    warned_to = [0.0]  # the warning node's data clock, from its diagnostics

    def on_diag(arr: DiagnosticArray) -> None:
        for st in arr.status:
            if st.name == "railwind warning":
                for kv in st.values:
                    if kv.key == "data_time_s":
                        warned_to[0] = max(warned_to[0], float(kv.value))

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 50)
    # the nodes' executor: rclpy.spin_once's SingleThreadedExecutor rebuilds its wait set for every
    # callback, which took 73 % of this process's time at x200 (py-spy), a quarter of a core
    executor = make_executor()
    executor.add_node(node)

    def spin(timeout_s: float = 0.05) -> None:
        executor.spin_once(timeout_sec=timeout_s)

    def wait(cond: Any, what: str, timeout: float = 30.0) -> None:
        end = time.monotonic() + timeout
        while not cond():
            if graph.poll() is not None:
                raise DemoError(f"the node graph exited with status {graph.returncode}")
            if time.monotonic() > end:
                raise DemoError(f"{what} within {timeout:.0f} s")
            spin()

    try:
        wait(lambda: node.count_publishers(ALERT_TOPIC) >= 1 and node.count_subscribers(site.raw_topic) >= 1
             and node.count_subscribers("/trains/approach") >= 1 and node.count_publishers(site.predictions_topic) >= 1,
             "the node graph did not come up")
        topics = [site.gust_topic, site.predictions_topic, ALERT_TOPIC, "/diagnostics"]
        recorder = subprocess.Popen(
            [py, "-m", "railwind_ros.cli", "bag", "record", "-o", str(out), *topics, "--quiet"], env=env
        )
        procs.insert(0, recorder)
        wait(lambda: node.count_subscribers(ALERT_TOPIC) >= 2 and node.count_subscribers(site.predictions_topic) >= 2,
             "the recorder did not subscribe")
        print(f"[demo] replaying {bag} at x{args.rate:g} (recording to {out}) ...", flush=True)
        player = subprocess.Popen([py, "-m", "railwind_ros.cli", "bag", "play", str(bag), "--rate", str(args.rate),
                                   "--wait-for-subscribers", "20", "--linger", "1.0", "--no-keyboard"], env=env)
        procs.insert(0, player)
        while player.poll() is None:
            spin()
            if graph.poll() is not None:
                raise DemoError(f"the node graph exited with status {graph.returncode} during the replay")
        if player.returncode != 0:
            raise DemoError(f"bag player exited with status {player.returncode}")
        # drain: the graph may be behind the player (a fast replay on a busy machine); wait until the
        # predictions reach the end of the bag, or none came for QUIET_S, at most DRAIN_MAX_S
        t_end = time.monotonic()
        last_s = bag_range_s(bag)[1] - 1.0
        while (heard[1] < last_s and time.monotonic() - max(heard[0], t_end) < QUIET_S
               and time.monotonic() - t_end < DRAIN_MAX_S):
            spin()
        while warned_to[0] < heard[1] - 1.0 and time.monotonic() - t_end < DRAIN_MAX_S:  # and the warning node
            spin()
        lag = time.monotonic() - t_end
        if lag > 2.0:
            print(f"[demo] the graph got through {lag:.0f} s after the player (it runs behind at x{args.rate:g} here)",
                  flush=True)
        end = time.monotonic() + 2.0  # the alerts decided last
        while time.monotonic() < end:
            spin()
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
        _stop(procs)
    wall = time.monotonic() - t0

    from railwind_ros.monitoring.alert_audit import audit

    rec = read_topics(out, {site.gust_topic, ALERT_TOPIC})
    inp = read_topics(bag, {"/trains/approach", site.raw_topic})
    lo, hi = bag_range_s(bag)
    verdict = audit(rec[ALERT_TOPIC], inp["/trains/approach"], (lo, hi))
    recorded: list[Any] = rec[site.gust_topic]
    real: list[Any] = [g for g in recorded if g.samples_used > 0 and math.isfinite(g.gust_3s_mps)]
    if not real:
        raise DemoError("the gust node published no estimate from the bag")
    best: Any = max(real, key=lambda g: g.gust_3s_mps)
    off_max, off_t = offline_gust(bag, args.site)
    q = {k: sum(1 for g in real if g.quality == k) for k in (0, 1, 2)}
    # lossless: one estimate per reference sample of the bag, and none DEGRADED after the first OK one
    # (start-up: the first 3-s window filling; a DEGRADED estimate later means samples were lost or late)
    raw: list[Any] = inp[site.raw_topic]
    ref_samples = sum(1 for r in raw if r.sensor_id == site.reference_sensor)
    first_ok = next((i for i, g in enumerate(real) if g.quality == 0), len(real))
    late_degraded = sum(1 for g in real[first_ok:] if g.quality != 0)
    worst = {tid: s.worst for tid, s in verdict.trains.items() if s.worst is not None}
    print()
    print(f"railwind demo: {bag.name} through the node graph, x{args.rate:g}, {wall:.0f} s wall "
          f"(live subscriber saw {len(gusts)} estimates, {len(warnings)} alerts)")
    print(f"  gust estimates (Eq. B2)    {len(real)} (OK {q[0]}, DEGRADED {q[1]}) on {site.gust_topic}, "
          f"{_fmt(stamp_to_s(real[0].header.stamp))} .. {_fmt(stamp_to_s(real[-1].header.stamp))} UTC")
    lossless = len(real) == ref_samples and late_degraded == 0
    print(f"  lossless                   {'yes' if lossless else 'NO'}: {len(real)} estimates for {ref_samples} "
          f"{site.reference_sensor} samples in the bag, {late_degraded} DEGRADED after start-up"
          + ("" if lossless else f" (samples lost or late at x{args.rate:g} on this machine: try a lower --rate)"))
    print(f"  max 3-s gust at the car    {best.gust_3s_mps:.2f} m/s at {_fmt(stamp_to_s(best.header.stamp))}"
          f"   (offline batch Eq. B2 on the bag: {off_max:.2f} m/s at {_fmt(off_t)})")
    resends = sum(1 for a in rec[ALERT_TOPIC] if getattr(a, "resend", False))
    print(f"  recorded alerts            {verdict.alerts}, all read back ({_fmt(lo)} .. {_fmt(hi)} UTC is the bag): "
          f"{verdict.alerts - resends} decisions and clears, {resends} re-sends")
    print(f"  trains                     {len(verdict.trains)} reported or alerted, {len(verdict.passed)} passed, "
          f"{sum(1 for s in verdict.trains.values() if s.cleared)} cleared; worst level per train: "
          + ", ".join(f"{LEVELS[k]} {sum(1 for w in worst.values() if w.level == k)}" for k in range(4)))
    print(
        "  by final state             "
        + "; ".join(f"{state} {len(ids)}" for state, ids in verdict.by_final_state().items())
    )
    shown = sorted((w for w in worst.values() if w.level > 0), key=lambda w: (-w.level, w.train_id))
    print()
    print(
        f"  {'train':<8} {'worst':<9} {'D':>5} {'limit':>5} {'speed limit':>12} {'fail-safe':>9}  "
        f"{'final state':<26} reason"
    )
    for w in shown[: args.max_rows]:
        sp = w.recommended_speed_limit_mps
        sp_txt = "-" if math.isinf(sp) else f"{sp * 3.6:.0f} km/h"
        d = "n/a" if not math.isfinite(w.predicted_ratio) else f"{w.predicted_ratio:.2f}"
        print(f"  {w.train_id:<8} {LEVELS[w.level]:<9} {d:>5} {w.limit_ratio:5.2f} {sp_txt:>12} "
              f"{'yes' if w.fail_safe else 'no':>9}  {verdict.trains[w.train_id].final_state:<26} {w.reason}")
    if len(shown) > args.max_rows:
        print(f"  ... and {len(shown) - args.max_rows} more (railwind watch / the recorded bag have them all)")
    if not shown:
        print("  (no train above NORMAL)")
    print()
    print(f"  recorded outputs           {out}  (`railwind bag info {out}`)")
    from railwind_ros.report import write_report  # (report) the run's HTML page with figures

    page = write_report(out, out / "report", input_bag=bag, site=args.site,
                        progress=lambda m: print(f"[report] {m} ...", file=sys.stderr))
    print(f"  report                     {page}", flush=True)

    status = 0
    for problem in verdict.problems():
        print(f"  FAIL: {problem}", file=sys.stderr)
        status = 1
    if abs(best.gust_3s_mps - off_max) > 1e-9:
        print("  FAIL: live and offline maximum 3-s gusts differ", file=sys.stderr)
        status = 1
    if status == 0:
        print("  checks                     every passed train cleared, nothing after a clear, "
              "no ghost fail-safe, every reported train warned, every stamp inside the bag: OK")
    return status


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the main job on the bundled field-test bag (real processes, real DDS)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bag", default=str(DEFAULT_BAG), help="bag to replay (default: %(default)s)")
    p.add_argument("--site", default="field-test", help="the bag's site file (default: %(default)s)")
    p.add_argument("--rate", type=RATE, default=50.0,
                   help="replay speed, x real time (default: %(default)s: lossless on every 2-core machine measured; "
                        "x100 and x200 were lossless on faster ones and lost readings on slower ones, see README)")
    p.add_argument("--separate-processes", action="store_true",
                   help="run ingest, gust and predictor as separate processes joined by DDS (two hops more per "
                        "reading: lossless at x100, not at x200 on a 2-core machine) instead of one wayside process")
    p.add_argument("--results", default="results", help="folder for the recorded outputs (default: %(default)s)")
    p.add_argument("--max-rows", type=integer(0, 100_000, "rows"), default=25,
                   help="warning rows to print (default: %(default)s)")
    p.set_defaults(func=_run)
