"""Node-graph benchmarks (issue "node suite"): end-to-end latency beside a bare relay chain, and
sustained load of many sites.

Latency: a driver in this process publishes anemometer samples on ``/bench/wind/raw``; they go
through the wayside process (ingest, gust, predictor) to the warning node and the driver times each
warning it receives back, matched by stamp, against when the sample left. The site has one
anemometer and samples are 0.5 s apart in sample time, so every sample completes one gust estimate,
one prediction and (``publish_all``) one warning. The baseline is a chain of four bare rclpy relay
processes, one per stage (ingest, gust, predictor, warning), over five topics: "typed" relays take
each message (deserialised) and publish it on, as any node must; "raw" relays pass the serialized
bytes through. The chains are driven in turns (2 to 4 blocks each, see :func:`latency`), so the noise
of a shared machine falls on each alike; the graph as five processes comes after, in turns with the
four typed relays again.

Load: ``sites`` sites x 3 anemometers x ``rate_hz`` samples into one ingest and one gust process;
reported: messages offered and estimates received against expected, the lag of the estimates
(median, p99, and of the last ones: the backlog), each node's CPU share, the drops hop by hop from
the nodes' own diagnostics, and the same load through two bare relay processes in the same run
(``ratio_*``), with the machine's load average: the machine is shared, absolute figures are noisy.

Replay: the commuter field-test bag through the whole launched graph at 100x, 200x and 400x;
readings played, taken by ingest and received by gust, DDS-lost counts, DEGRADED estimates after
start-up.
"""

from __future__ import annotations

import functools
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from railwind_ros.bench import BenchError

SITE = """site_id: {sid}
kind: open_line
ground: flat
track_bearing: {{value: 0.0, unit: deg, source: bench}}
reference_sensor: {ref}
sensor_timeout: {{value: 5.0, unit: s, source: bench}}
correction:
  height_factor: {{value: 1.0, unit: "1", source: bench}}
anemometers:
{an}
"""


def _site(folder: Path, sid: str, n: int) -> Path:
    an = "\n".join(f"  - {{id: a{i}, position: {{value: {10.0 * i}, unit: m, source: bench}}, "
                   f"height: {{value: 5.0, unit: m, source: bench}}}}" for i in range(n))
    p = folder / f"{sid}.yaml"
    p.write_text(SITE.format(sid=sid, ref="a0" if n == 1 else "a1", an=an))
    return p


def _cpu_s(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return math.nan


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


def _percentiles(lat_s: list[float], what: str = "chain") -> dict[str, float]:
    import numpy as np

    from railwind_ros.bench import BenchError  # (report) an empty result is one line, not an IndexError

    if not lat_s:
        raise BenchError(f"graph latency: the {what} delivered nothing to time")
    a = np.asarray(lat_s) * 1e6
    if float(a.min()) < 0:
        # a message that arrived before its sample was sent is not this run's: the measure is void
        raise BenchError(f"graph latency: the {what} delivered {int((a < 0).sum())} of {a.size} messages before "
                         f"their samples were sent (stale state from an earlier run?)")
    return {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "n": int(a.size),
            "p25_us": float(np.percentile(a, 25)), "p75_us": float(np.percentile(a, 75))}


def _peak_rss_mib(procs: list[subprocess.Popen]) -> list[float]:
    """(report) Peak resident memory (VmHWM) of each live process, MiB; read before stopping them."""
    out = []
    for p in procs:
        try:
            line = next(x for x in Path(f"/proc/{p.pid}/status").read_text().splitlines() if x.startswith("VmHWM:"))
            out.append(int(line.split()[1]) / 1024.0)
        except (OSError, StopIteration, ValueError):
            out.append(math.nan)
    return out


def _note_arrival(recv: dict[int, float], m: Any) -> None:
    """Subscription callback: the arrival time of each reading, by its stamp's second."""
    recv.setdefault(m.header.stamp.sec, time.monotonic())


def _drive(node: Any, pub: Any, make: Any, ks: range, rate_hz: float, recv: dict[int, float]) -> dict[int, float]:
    """Publish ``make(k)`` for every k of ``ks`` at ``rate_hz``; wait (at most 3 s) for them to come
    back into ``recv``; the send time of each."""
    import rclpy

    sent: dict[int, float] = {}
    period = 1.0 / rate_hz
    t0 = time.monotonic()
    for i, k in enumerate(ks):
        target = t0 + i * period
        while True:
            now = time.monotonic()
            if now >= target:
                break
            rclpy.spin_once(node, timeout_sec=min(0.001, target - now))
        msg = make(k)
        sent[k] = time.monotonic()
        pub.publish(msg)
        rclpy.spin_once(node, timeout_sec=0)
    end = time.monotonic() + 3.0
    while time.monotonic() < end and any(k not in recv for k in ks):
        rclpy.spin_once(node, timeout_sec=0.01)
    return sent


class _Chain:
    """One chain under test, up and warmed: its processes, the driver's publisher into it, the
    arrivals out of it (by sample number), and the latencies of the samples it was driven with."""

    def __init__(self, name: str, procs: list[subprocess.Popen], pub: Any, make: Any, recv: dict[int, float],
                 *, first_k: int, cleanup: Any = None, labels: list[str] | None = None) -> None:
        self.name, self.procs, self.pub, self.make, self.recv = name, procs, pub, make, recv
        self.labels = labels or [f"{name}_{i}" for i in range(len(procs))]  # each process's name
        self.next_k, self.cleanup = first_k, cleanup
        self.lat: list[float] = []
        self.driven = 0

    def measure(self, node: Any, n: int, rate_hz: float, *, warm: int = 0) -> None:
        """Drive ``n`` timed samples, after ``warm`` untimed ones."""
        if warm:
            _drive(node, self.pub, self.make, range(self.next_k, self.next_k + warm), rate_hz, self.recv)
            self.next_k += warm
        ks = range(self.next_k, self.next_k + n)
        self.next_k += n
        sent = _drive(node, self.pub, self.make, ks, rate_hz, self.recv)
        self.lat += [self.recv[k] - sent[k] for k in ks if k in self.recv and k in sent]
        self.driven += n

    def result(self, what: str) -> dict[str, Any]:
        res: dict[str, Any] = _percentiles(self.lat, what)
        res["lost"] = self.driven - len(self.lat)
        return res

    def stop(self) -> None:
        _stop(self.procs)
        if self.cleanup is not None:
            self.cleanup()


#: Untimed samples before each timed block of a relay chain: the first after a chain sat idle while
#: the others ran are slower (caches, a sleeping executor), an artefact of taking turns.
BLOCK_WARM = 25


def latency(n: int = 10_000, rate_hz: float = 200.0, *, extras: bool = True) -> dict[str, Any]:
    """Median and p99 latency of the railwind chain (the wayside graph: ingest, gust and predictor in
    one process, then warning) and of a bare relay chain of 4 typed relays (one per stage), in turns
    in the same run; with ``extras`` also 4 raw-bytes relays and 2 typed relays (the wayside graph's
    own DDS hops: what railwind's work costs beyond them) in the same turns, and then the graph as
    five processes in turns with the 4 typed relays again (about 2 min more at full size).

    Turns: 2 to 4 blocks of samples per chain, the order reversed every block, so a noisy minute of a
    shared machine falls on every chain alike. The relays stay up throughout (idle, they cost
    nothing); the railwind processes are started afresh for each of their blocks and stopped after
    it, so their timers, diagnostics and journal commits never run during the relays' turns.
    """
    import rclpy

    __import__("railwind_ros.monitoring.security").monitoring.security.ensure_key_file(
        notice=print
    )  # nodes sign: a dev key if none

    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        site = _site(Path(tmp), "bench", 1)
        env = dict(os.environ)
        env["ROS_DOMAIN_ID"] = str(60 + os.getpid() % 60)
        os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
        rclpy.init()
        node = rclpy.create_node("bench_driver")
        up: list[_Chain] = []
        try:
            # baselines: (name, message kind, relays); 4 relays are the baseline (one per stage:
            # ingest, gust, predictor, warning); 2 relays make the same DDS hops as the wayside graph
            specs = [("bare_chain_typed", "typed", 4)]
            if extras:
                specs += [("bare_chain_raw", "raw", 4), ("bare_chain_typed_2_relays", "typed", 2)]
            bare = {name: _bare_chain(node, name, kind, relays, env, rate_hz) for name, kind, relays in specs}
            up += bare.values()
            base = [sys.executable, "-m"]
            args = ["--ros-args", "-p", f"site_files:=[{site}]", "--log-level", "warn"]
            warning = ("warning", ["-p", "publish_all:=true", "-p", "prediction_timeout_s:=30.0"])
            variants: tuple[tuple[str, tuple[tuple[str, list[str]], ...]], ...] = (
                ("railwind_chain", (("wayside", ["-p", "udp:=false"]), ("trains", []), warning)),
                ("railwind_chain_separate", (("ingest", ["-p", "udp:=false"]), ("gust", []), ("trains", []),
                                             ("predictor", []), warning)))
            blocks = max(2, min(4, n // 1000))
            k0 = 0  # sample numbers (stamps) go on from block to block: no warning of an earlier one matches
            for variant, nodes in variants if extras else variants[:1]:
                commands = [[*base, f"railwind_ros.nodes.{nm}", *args, *extra] for nm, extra in nodes]
                beside = list(bare.values()) if variant == "railwind_chain" else [bare["bare_chain_typed"]]
                for c in beside:
                    c.lat, c.driven = [], 0  # this variant's turns only
                lat: list[float] = []
                driven, rss = 0, {}
                for b in range(blocks):
                    per = n // blocks + (1 if b < n % blocks else 0)
                    relays_first = b % 2 == 1
                    if relays_first:
                        for c in beside:
                            c.measure(node, per, rate_hz, warm=BLOCK_WARM)
                    # a fresh warning journal each time: a restored warning's stamp is an earlier sample's
                    fresh = {**env, "RAILWIND_STATE_DIR": str(Path(tmp) / f"state-{variant}-{b}")}
                    ours = _railwind_chain(node, variant, commands, fresh, rate_hz, first_k=k0)
                    up.append(ours)
                    ours.measure(node, per, rate_hz)
                    k0 = ours.next_k
                    lat += ours.lat
                    driven += ours.driven
                    rss = dict(zip(ours.labels, _peak_rss_mib(ours.procs), strict=True))
                    ours.stop()
                    up.remove(ours)
                    if not relays_first:
                        for c in beside:
                            c.measure(node, per, rate_hz, warm=BLOCK_WARM)
                out[variant] = _percentiles(lat, "railwind chain")
                out[variant]["lost"] = driven - len(lat)
                out[variant]["peak_rss_mib"] = rss
                out[variant]["blocks"] = blocks
                if variant == "railwind_chain":
                    for name, c in bare.items():
                        out[name] = c.result(f"bare {name} relay chain")
                        out[name]["relays"] = len(c.procs)
                        out[name]["peak_rss_mib"] = _peak_rss_mib(c.procs)
                else:
                    out["bare_chain_typed_beside_separate"] = bare["bare_chain_typed"].result("bare relay chain")
        finally:
            for c in up:
                c.stop()
            node.destroy_node()
            rclpy.try_shutdown()
    bare_t, ours_r = out["bare_chain_typed"], out["railwind_chain"]
    out["ratio_median"] = ours_r["median_us"] / bare_t["median_us"]
    out["ratio_p99"] = ours_r["p99_us"] / bare_t["p99_us"]
    if extras:
        out["ratio_median_vs_raw_relays"] = ours_r["median_us"] / out["bare_chain_raw"]["median_us"]
        out["ratio_p99_vs_raw_relays"] = ours_r["p99_us"] / out["bare_chain_raw"]["p99_us"]
        same = out["bare_chain_typed_2_relays"]  # the same DDS hops as ours: what railwind's own work costs
        out["ratio_median_vs_same_hops"] = ours_r["median_us"] / same["median_us"]
        out["ratio_p99_vs_same_hops"] = ours_r["p99_us"] / same["p99_us"]
        sep, beside_sep = out["railwind_chain_separate"], out["bare_chain_typed_beside_separate"]
        out["ratio_median_separate"] = sep["median_us"] / beside_sep["median_us"]
        out["ratio_p99_separate"] = sep["p99_us"] / beside_sep["p99_us"]
    out["goal"] = ("median and p99 at most 1.5x the bare chain (4 typed relays, one per stage: take the message, "
                   "publish it on), in turns in the same run; the raw-bytes relays, 2 typed relays making our "
                   "DDS hops, and the graph as five processes are reported beside")
    out["met"] = bool(out["ratio_median"] <= 1.5 and out["ratio_p99"] <= 1.5)
    return out


def _bare_chain(node: Any, name: str, kind: str, relays: int, env: dict[str, str], rate_hz: float) -> _Chain:
    """``relays`` bare relay processes over ``relays + 1`` topics, up and warmed (200 samples)."""
    from railwind_msgs.msg import AnemometerReading

    from railwind_ros.nodes.common import READINGS_QOS

    def reading(k: int) -> AnemometerReading:
        m = AnemometerReading(site_id="bench", sensor_id="a0", speed_mps=10.0 + (k % 97) * 1e-3)
        m.header.stamp.sec = k
        return m

    topics = [f"/bench/{name}{i}" for i in range(relays + 1)]
    procs = [subprocess.Popen([sys.executable, "-m", "railwind_ros.bench.graph", "relay", topics[i],
                               topics[i + 1], kind], env=env) for i in range(relays)]
    recv: dict[int, float] = {}
    sub = node.create_subscription(AnemometerReading, topics[-1], functools.partial(_note_arrival, recv),
                                   READINGS_QOS)
    pub = node.create_publisher(AnemometerReading, topics[0], READINGS_QOS)

    def cleanup() -> None:
        node.destroy_subscription(sub)
        node.destroy_publisher(pub)

    chain = _Chain(name, procs, pub, reading, recv, first_k=200, cleanup=cleanup)
    if not _wait(node, lambda: pub.get_subscription_count() >= 1 and node.count_publishers(topics[-1]) >= 1):
        chain.stop()
        raise BenchError(f"graph latency: the {name} relays did not come up within 30 s")
    _drive(node, pub, reading, range(200), rate_hz, recv)  # warm-up, not timed
    return chain


def _railwind_chain(node: Any, name: str, commands: list[list[str]], env: dict[str, str], rate_hz: float,
                    *, first_k: int = 0) -> _Chain:
    """The node processes of ``commands`` up, one train approaching, warmed (200 samples from
    sample ``first_k`` on; the timed ones follow)."""
    from railwind_msgs.msg import AnemometerReading, TrainApproach, WheelUnloadingWarning

    from railwind_ros.nodes.common import ALERT_QOS, READINGS_QOS
    from railwind_ros.nodes.secure import secure_publisher
    from railwind_ros.nodes.trains import APPROACH_TOPIC, TRAINS_QOS

    procs = [subprocess.Popen(cmd, env=env) for cmd in commands]
    recv: dict[int, float] = {}

    def on_warning(m: WheelUnloadingWarning) -> None:
        recv.setdefault(round((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 - 1000.0) / 0.5), time.monotonic())

    sub = node.create_subscription(WheelUnloadingWarning, "/railwind/alerts", on_warning, ALERT_QOS)
    raw = secure_publisher(node, AnemometerReading, "/bench/wind/raw", READINGS_QOS)
    trains = secure_publisher(node, TrainApproach, APPROACH_TOPIC, TRAINS_QOS)

    def cleanup() -> None:
        node.destroy_subscription(sub)
        node.destroy_publisher(raw)
        node.destroy_publisher(trains)

    def sample(k: int) -> AnemometerReading:
        m = AnemometerReading(site_id="bench", sensor_id="a0", speed_mps=10.0 + (k % 97) * 1e-3,
                              direction_from_north_cw_rad=math.pi / 2, height_m=5.0)
        t = 1000.0 + 0.5 * k
        m.header.stamp.sec = int(t)
        m.header.stamp.nanosec = round((t - int(t)) * 1e9)
        return m

    warm = 200
    chain = _Chain(name, procs, raw, sample, recv, first_k=first_k + warm, cleanup=cleanup,
                   labels=[c[2].rsplit(".", 1)[-1] for c in commands])
    try:
        if not _wait(node, lambda: raw.get_subscription_count() >= 1 and trains.get_subscription_count() >= 1
                     and node.count_publishers("/railwind/alerts") >= 1
                     and node.count_subscribers("/bench/trains") >= 2):
            raise BenchError(f"graph latency: the {name} processes did not come up within 30 s")
        ta = TrainApproach(
            train_id="B1", vehicle_type="e233", site_id="bench", speed_mps=25.0, eta_s=7000.0, direction=1
        )
        ta.header.stamp.sec = int(1000 + 0.5 * first_k)  # data time, as the samples; not the wall clock
        trains.publish(ta)
        _wait(node, lambda: False, 1.0)
        # The first samples load vehicle and aerodynamic tables in the predictor: not timed, and the
        # timed ones start once the warm-up's warnings are through (a loaded machine can take seconds).
        _drive(node, raw, sample, range(first_k, first_k + warm), rate_hz, recv)
        _wait(node, lambda: sum(1 for k in recv if first_k <= k < first_k + warm) >= warm - 1, 30.0)
    except BaseException:
        chain.stop()
        raise
    return chain


def _wait(node: Any, cond: Any, timeout: float = 30.0) -> bool:
    import rclpy

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)
        if cond():
            return True
    return False


def _diag_values(latest: dict[str, Any], prefix: str) -> list[dict[str, str]]:
    """Key/values of the latest diagnostic statuses whose name starts with ``prefix``."""
    return [{kv.key: kv.value for kv in st.values} for name, st in latest.items() if name.startswith(prefix)]


def _diag_total(latest: dict[str, Any], prefix: str, key: str) -> int:
    """The sum of the counter ``key`` over the latest statuses named ``prefix...``.

    Every such status must carry the key: a counter renamed in a node (``accepted`` became
    ``accepted_count``) is a :class:`BenchError`, never a silent 0 (which once reported every
    offered reading of the 100-site load as dropped)."""
    vals = _diag_values(latest, prefix)
    if not vals:
        raise BenchError(f"no diagnostics status named {prefix!r}... arrived (is the node up?)")
    lacking = [v for v in vals if key not in v]
    if lacking:
        raise BenchError(f"diagnostics {prefix!r}... lack the counter {key!r} (keys: {', '.join(sorted(lacking[0]))})")
    return sum(int(float(v[key])) for v in vals)


def _diag_rejected(latest: dict[str, Any], prefix: str) -> int:
    """Rejected samples (every ``rejected_<reason>_count``) over the statuses named ``prefix...``."""
    return sum(int(float(x)) for v in _diag_values(latest, prefix) for k, x in v.items()
               if k.startswith("rejected_") and k.endswith("_count"))


def load(sites: int = 100, sensors: int = 3, rate_hz: float = 10.0, duration_s: float = 20.0,
         *, baseline: bool = True, two_processes: bool = True) -> dict[str, Any]:
    """Sustained load through railwind's wayside process (ingest, gust and predictor in one, as
    ``railwind launch --wayside`` and ``railwind demo`` run them), through (``baseline``) two bare
    relay processes in its place, and (``two_processes``) through ingest and gust as two processes,
    in the same run: ``ratio_lag_*`` says how much of the lag is railwind's own work and how much
    the machine's (a 2-core machine shared with other jobs)."""
    __import__("railwind_ros.monitoring.security").monitoring.security.ensure_key_file(
        notice=print
    )  # nodes sign: a dev key if none
    out = _load(sites, sensors, rate_hz, duration_s, bare=False, wayside=True)
    out["graph"] = "wayside process (ingest, gust, predictor)"
    if baseline:
        bare = _load(sites, sensors, rate_hz, duration_s, bare=True)
        out["bare_relays"] = {
            k: bare[k]
            for k in (
                "estimates_received",
                "lag_median_s",
                "lag_p99_s",
                "lag_max_by_5s",
                "cpu_share_ingest",
                "cpu_share_gust",
                "cpu_us_per_reading_ingest",
                "cpu_us_per_reading_gust",
                "load_average_1min_before_after",
            )
        }
        out["ratio_cpu_per_reading"] = out["cpu_us_per_reading_ingest"] / (
            bare["cpu_us_per_reading_ingest"] + bare["cpu_us_per_reading_gust"])
        out["ratio_lag_median"] = out["lag_median_s"] / bare["lag_median_s"]
        out["ratio_lag_p99"] = out["lag_p99_s"] / bare["lag_p99_s"]
        out["ratio_cpu"] = out["cpu_share_ingest"] / (bare["cpu_share_ingest"] + bare["cpu_share_gust"])
    if two_processes:  # ingest and gust as separate processes, the readings over DDS between them
        two = _load(sites, sensors, rate_hz, duration_s, bare=False)
        out["two_processes"] = {
            k: two[k]
            for k in (
                "estimates_received",
                "lag_median_s",
                "lag_p99_s",
                "lag_max_by_5s",
                "cpu_share_ingest",
                "cpu_share_gust",
                "cpu_us_per_reading_ingest",
                "cpu_us_per_reading_gust",
                "drops",
                "drops_total",
                "load_average_1min_before_after",
            )
        }
        out["ratio_cpu_per_reading_wayside_vs_two_processes"] = out["cpu_us_per_reading_ingest"] / (
            two["cpu_us_per_reading_ingest"] + two["cpu_us_per_reading_gust"])
    return out


def _load(sites: int, sensors: int, rate_hz: float, duration_s: float, *, bare: bool,
          wayside: bool = False) -> dict[str, Any]:
    """Sustained load through one ingest and one gust process (``wayside``: one wayside process); the
    load comes from a generator process and is watched from this one (on an EventsExecutor, so the
    watcher's own executor is not what is measured), so neither end is the bottleneck of the other.

    Drops are counted hop by hop from the nodes' own ``/diagnostics``: readings offered by the
    generator against those ingest accepted (loss or rejection on ``/<site>/wind/raw``), accepted
    against those gust received (loss on ``/railwind/wind/readings``), the DDS message-lost counts
    of both nodes, and estimates expected against received here.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from railwind_msgs.msg import GustEstimate

    from railwind_ros.nodes.common import ESTIMATE_QOS, make_executor

    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        files = [_site(Path(tmp), f"s{i:03d}", sensors) for i in range(sites)]
        params = Path(tmp) / "params.yaml"
        params.write_text("/**:\n  ros__parameters:\n    site_files: [" + ", ".join(str(f) for f in files) + "]\n")
        env = dict(os.environ)
        env["ROS_DOMAIN_ID"] = str(120 + os.getpid() % 60)
        env["RAILWIND_STATE_DIR"] = str(Path(tmp) / "state")  # a fresh warning journal (see latency())
        os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
        if bare:  # the same hops, topics and message counts with no railwind work in them
            procs = {nm: subprocess.Popen([sys.executable, "-m", "railwind_ros.bench.graph", f"bare-{nm}", str(sites),
                                           str(sensors)], env=env) for nm in ("ingest", "gust")}
        else:
            procs = {
                nm: subprocess.Popen(
                    [
                        sys.executable,
                        "-m",
                        f"railwind_ros.nodes.{mod}",
                        "--ros-args",
                        "--params-file",
                        str(params),
                        "-p",
                        "udp:=false",
                        "--log-level",
                        "warn",
                    ],
                    env=env,
                )
                for nm, mod in ((("ingest", "wayside"),) if wayside else (("ingest", "ingest"), ("gust", "gust")))
            }
        rclpy.init()
        node = rclpy.create_node("bench_load_monitor")
        ex = make_executor("events")
        ex.add_node(node)
        got: dict[str, Any] = {"n": 0, "lag": [], "at": []}
        diag: dict[str, Any] = {}

        def on_gust(m: GustEstimate) -> None:
            got["n"] += 1
            now = time.time()
            got["lag"].append(now - (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9))
            got["at"].append(now)

        def on_diag(a: DiagnosticArray) -> None:
            for st in a.status:
                diag[st.name] = st

        for i in range(sites):
            node.create_subscription(GustEstimate, f"/s{i:03d}/wind/gust", on_gust, ESTIMATE_QOS)
        node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 100)

        def wait(cond: Any, timeout: float) -> bool:
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                ex.spin_once(timeout_sec=0.02)
                if cond():
                    return True
            return False

        try:
            wait(lambda: all(node.count_publishers(f"/s{i:03d}/wind/gust") >= 1 for i in range(sites)), 60)
            gen = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "railwind_ros.bench.graph",
                    "loadgen",
                    str(sites),
                    str(sensors),
                    str(rate_hz),
                    str(duration_s),
                ],
                env=env,
                stdout=subprocess.PIPE,
                text=True,
            )
            cpu0 = {nm: _cpu_s(p.pid) for nm, p in procs.items()}
            wall0 = time.monotonic()
            while gen.poll() is None:
                ex.spin_once(timeout_sec=0.01)
            wall_pub = time.monotonic() - wall0
            cpu = {nm: (_cpu_s(p.pid) - cpu0[nm]) / wall_pub for nm, p in procs.items()}
            assert gen.stdout is not None  # stdout=PIPE
            offered, offered_rate = (float(x) for x in gen.stdout.read().split())
            expected = int(duration_s / 0.5) * sites
            wait(lambda: got["n"] >= expected - sites, 20)
            drain_s = time.monotonic() - wall0 - wall_pub
            # CPU per reading, over the load and its drain: a cost that does not depend on how much
            # of the machine the nodes got (the share above does)
            cpu_per_reading_us = {nm: (_cpu_s(p.pid) - cpu0[nm]) / max(offered, 1) * 1e6 for nm, p in procs.items()}
            if not bare:  # the stand-ins publish no diagnostics
                wait(lambda: False, 2.5)  # two more diagnostics rounds, after the last reading
            load_after = os.getloadavg()
        finally:
            ex.shutdown(timeout_sec=1.0)
            node.destroy_node()
            rclpy.try_shutdown()
            _stop(list(procs.values()))
    import numpy as np

    lag = np.asarray(got["lag"]) if got["lag"] else np.array([math.nan])
    # the largest lag of every 5 s of arrivals: a start-up transient and a sustained backlog look different
    at = np.asarray(got["at"]) - (got["at"][0] if got["at"] else 0.0)
    lag_max_by_5s = [round(float(lag[(at >= t0) & (at < t0 + 5.0)].max()), 3)
                     for t0 in np.arange(0.0, float(at.max()) + 5.0, 5.0) if ((at >= t0) & (at < t0 + 5.0)).any()] \
        if at.size else []
    tail = lag[-sites:]
    estimates_missing = max(0, expected - sites - got["n"])
    if bare:  # no diagnostics from the stand-ins
        accepted = received = int(offered)
        lost_ingest = lost_gust = 0
    else:
        accepted = _diag_total(diag, "railwind ingest: s", "accepted_count")
        received = _diag_total(diag, "railwind gust: readings", "received_count")
        lost_ingest = _diag_total(diag, "railwind ingest: transport", "lost_total")
        lost_gust = _diag_total(diag, "railwind gust: transport", "lost_total")
    drops = {
        "raw_to_ingest": int(offered) - accepted,  # lost or rejected on /<site>/wind/raw
        "ingest_to_gust": accepted - received,  # lost on /railwind/wind/readings
        "dds_lost_reported_ingest": lost_ingest, "dds_lost_reported_gust": lost_gust,
        "estimates_missing": estimates_missing,
    }
    return {
        "sites": sites,
        "sensors_per_site": sensors,
        "rate_hz": rate_hz,
        "duration_s": duration_s,
        "offered_msgs": int(offered),
        "offered_rate_per_s": offered_rate,
        "estimates_expected": expected,
        "estimates_received": got["n"],
        "lag_median_s": float(np.median(lag)),
        "lag_p99_s": float(np.percentile(lag, 99)),
        "backlog_lag_s_at_end": float(np.max(tail)),
        "drain_after_load_s": drain_s,
        "lag_max_by_5s": lag_max_by_5s,
        "cpu_share_ingest": cpu["ingest"],
        "cpu_share_gust": cpu.get("gust", 0.0),
        "cpu_us_per_reading_ingest": cpu_per_reading_us["ingest"],
        "cpu_us_per_reading_gust": cpu_per_reading_us.get("gust", 0.0),
        "executor": os.environ.get("RAILWIND_EXECUTOR", "events"),
        "drops": drops,
        "drops_total": sum(v for k, v in drops.items() if k != "estimates_missing") + estimates_missing,
        "load_average_1min_before_after": [round(load_before[0], 2), round(load_after[0], 2)],
        "goal": f"{sites} sites x {sensors} anemometers x {rate_hz:g} Hz: estimate lag p99 under 1 s, zero drops",
        "met": bool(
            float(np.percentile(lag, 99)) < 1.0 and estimates_missing == 0 and all(v == 0 for v in drops.values())
        ),
    }


def replay(rates: tuple[float, ...] = (100.0, 200.0, 400.0), duration_s: float | None = None,
           bag: str | None = None, site: str = "field-test") -> dict[str, Any]:
    """Replay loss: the commuter field-test bag (or ``bag``) through the whole graph
    (``railwind launch --wayside``, as ``railwind demo`` runs it: ingest and gust in one process)
    at each of ``rates``; ``duration_s`` bag
    seconds of it (all by default). Counted hop by hop from the player's own count and the nodes'
    ``/diagnostics``: readings played, taken by ingest (accepted + rejected), received by gust, the
    DDS message-lost counts of every node, and the DEGRADED estimates after start-up (the first
    window plus the site's sensor timeout of bag time)."""
    from railwind_ros.bag import DEFAULT_BAG

    out: dict[str, Any] = {"bag": str(bag or DEFAULT_BAG), "duration_s": duration_s}
    for rate in rates:
        out[f"x{rate:g}"] = _replay_once(Path(bag or DEFAULT_BAG), site, rate, duration_s)
    out["goal"] = "lossless replay at 200x (and below): every reading reaches gust, 0 DEGRADED estimates after start-up"
    out["met"] = all(out[f"x{r:g}"]["lossless"] for r in rates if r <= 200.0)
    return out


def _replay_once(bag: Path, site_name: str, rate: float, duration_s: float | None) -> dict[str, Any]:
    import json

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from railwind_msgs.msg import GustEstimate

    from railwind_ros.monitoring.site import load_site
    from railwind_ros.nodes.common import ESTIMATE_QOS, make_executor

    site = load_site(site_name)
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(180 + os.getpid() % 50)
    os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
    state = tempfile.TemporaryDirectory(prefix="railwind-bench-state-")  # a fresh journal, as `railwind demo`
    env["RAILWIND_STATE_DIR"] = state.name
    py = [sys.executable, "-m", "railwind_ros.cli"]
    load_before = os.getloadavg()[0]
    graph = subprocess.Popen([*py, "launch", "--site", site_name, "--log-level", "warn", "--wayside"], env=env)
    rclpy.init()
    node = rclpy.create_node("bench_replay_monitor")
    ex = make_executor("events")
    ex.add_node(node)
    gusts: list[tuple[float, int, int]] = []  # (bag time, quality, samples_used)
    diag: dict[str, Any] = {}

    def on_diag(a: DiagnosticArray) -> None:
        for st in a.status:
            diag[st.name] = st

    def on_gust(g: Any) -> None:
        gusts.append((g.header.stamp.sec + g.header.stamp.nanosec * 1e-9, g.quality, g.samples_used))

    node.create_subscription(GustEstimate, site.gust_topic, on_gust, ESTIMATE_QOS)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 100)
    player = None
    try:
        end = time.monotonic() + 60
        while not (
            node.count_subscribers(site.raw_topic) >= 1
            and node.count_publishers(site.gust_topic) >= 1
            and node.count_subscribers("/trains/approach") >= 1
            and node.count_publishers("/railwind/alerts") >= 1
        ):
            if time.monotonic() > end or graph.poll() is not None:
                raise RuntimeError("the node graph did not come up")
            ex.spin_once(timeout_sec=0.05)
        cmd = [*py, "bag", "play", str(bag), "--rate", str(rate), "--wait-for-subscribers", "20", "--linger", "1.0",
               "--no-keyboard", "--json"]
        if duration_s:
            cmd += ["--duration", str(duration_s)]
        wall0 = time.monotonic()
        player = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True)
        while player.poll() is None:
            ex.spin_once(timeout_sec=0.05)
        wall = time.monotonic() - wall0
        assert player.stdout is not None  # stdout=PIPE
        played = json.loads(player.stdout.read() or "{}")
        # Drain: until the counters stop moving (a graph that fell behind is still working through
        # its backlog), at most 60 s; then two more diagnostics rounds.
        last, still_since, end = None, time.monotonic(), time.monotonic() + 60.0
        while time.monotonic() < end and time.monotonic() - still_since < 4.0:
            ex.spin_once(timeout_sec=0.05)
            # what the readings made: estimates from samples and the readings counted at each hop. Not
            # the whole diagnostics (ages and rates change every round) nor every estimate (once the bag
            # has ended the gust watchdog publishes an INVALID one every period): either kept this loop
            # waiting its full 60 s
            now = (sum(1 for g in gusts if g[2] > 0),
                   *(tuple(kv.value for kv in st.values if kv.key in ("accepted_count", "received_count"))
                     for name, st in sorted(diag.items()) if name.startswith(("railwind ingest", "railwind gust"))))
            if now != last:
                last, still_since = now, time.monotonic()
        drain_s = time.monotonic() - wall0 - wall
    finally:
        ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
        for p in (player, graph):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in (player, graph):
            if p is not None:
                try:
                    p.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.kill()
        state.cleanup()
    ingest = _diag_values(diag, f"railwind ingest: {site.site_id}/")
    if not ingest:
        raise BenchError(f"replay x{rate:g}: no ingest diagnostics for site {site.site_id} arrived")
    accepted = _diag_total(diag, f"railwind ingest: {site.site_id}/", "accepted_count")
    taken = accepted + _diag_rejected(diag, f"railwind ingest: {site.site_id}/")  # every sample ingest judged
    received = _diag_total(diag, "railwind gust: readings", "received_count")
    lost = {name.split(":")[0].removeprefix("railwind "): _diag_total(diag, name, "lost_total")
            for name in diag if name.endswith(": transport")}
    raw_played = int(played.get("per_topic", {}).get(site.raw_topic, 0))
    data = [g for g in gusts if g[2] > 0]
    start = (data[0][0] if data else 0.0) + 3.0 + site.sensor_timeout_s
    degraded = sum(1 for t, q, _ in data if q == 1 and t > start)
    invalid = sum(1 for _, q, _ in gusts if q == 2)
    res = {
        "rate": rate, "graph": "launch --wayside",
        "wall_s": wall, "drain_after_play_s": drain_s, "rate_achieved": played.get("rate_achieved"),
        "readings_played": raw_played, "readings_taken_by_ingest": taken, "readings_accepted": accepted,
        "readings_received_by_gust": received, "dds_lost_per_node": lost,
        "lost_raw_to_ingest": raw_played - taken, "lost_ingest_to_gust": accepted - received,
        "estimates": len(data), "degraded_after_startup": degraded, "invalid": invalid,
        "load_average_1min_before_after": [round(load_before, 2), round(os.getloadavg()[0], 2)],
    }
    res["lossless"] = bool(raw_played > 0 and res["lost_raw_to_ingest"] == 0 and res["lost_ingest_to_gust"] == 0
                           and sum(lost.values()) == 0 and degraded == 0)
    return res


def _loadgen(sites: int, sensors: int, rate_hz: float, duration_s: float) -> int:
    import rclpy
    from railwind_msgs.msg import AnemometerReading

    from railwind_ros.nodes.common import READINGS_QOS
    from railwind_ros.nodes.secure import secure_publisher

    rclpy.init()
    node = rclpy.create_node("bench_loadgen")
    pubs = [secure_publisher(node, AnemometerReading, f"/s{i:03d}/wind/raw", READINGS_QOS) for i in range(sites)]
    _wait(node, lambda: all(p.get_subscription_count() >= 1 for p in pubs), 60)
    time.sleep(0.5)
    msg = AnemometerReading(direction_from_north_cw_rad=1.0, height_m=5.0)
    period = 1.0 / rate_hz
    wall0 = time.monotonic()
    t_origin = time.time()
    offered = 0
    for k in range(int(duration_s * rate_hz)):
        target = wall0 + k * period
        delay = target - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        t = t_origin + k * period
        msg.header.stamp.sec = int(t)
        msg.header.stamp.nanosec = int((t - int(t)) * 1e9)
        for i, p in enumerate(pubs):
            msg.site_id = f"s{i:03d}"
            for j in range(sensors):
                msg.sensor_id = f"a{j}"
                msg.speed_mps = 8.0 + ((k * 7 + j) % 50) * 0.01
                p.publish(msg)
                offered += 1
    rate = offered / (time.monotonic() - wall0)
    time.sleep(1.0)
    node.destroy_node()
    rclpy.try_shutdown()
    print(offered, rate)
    return 0


def run(*, quick: bool = False) -> dict[str, Any]:
    if quick:
        return {"latency": latency(n=1000, rate_hz=200.0), "load": load(sites=20, duration_s=5.0),
                "replay": replay(rates=(200.0,), duration_s=1800.0)}
    return {"latency": latency(), "load": load(duration_s=60.0), "replay": replay()}


def _relay(src: str, dst: str, kind: str = "raw") -> int:
    from railwind_msgs.msg import AnemometerReading
    from rclpy.node import Node

    from railwind_ros.nodes.common import READINGS_QOS, run_node

    class Relay(Node):
        def __init__(self) -> None:
            super().__init__("relay_" + src.strip("/").replace("/", "_"))
            pub = self.create_publisher(AnemometerReading, dst, READINGS_QOS)
            self.create_subscription(AnemometerReading, src, pub.publish, READINGS_QOS, raw=kind == "raw")

    return run_node(Relay, ["relay"])


def _bare(kind: str, sites: int, sensors: int) -> int:
    """Bare stand-ins for ingest (every ``/<site>/wind/raw`` onto one topic) and gust (one
    ``GustEstimate`` per site per 0.5 s of sample time, once the site's last anemometer has
    reported that instant), on the same executor and QoS as the nodes."""
    from railwind_msgs.msg import AnemometerReading, GustEstimate
    from rclpy.node import Node

    from railwind_ros.monitoring.site import READINGS_TOPIC
    from railwind_ros.nodes.common import ESTIMATE_QOS, READINGS_QOS, READINGS_SUB_QOS, run_node

    class BareIngest(Node):
        def __init__(self) -> None:
            super().__init__("bare_ingest")
            pub = self.create_publisher(AnemometerReading, READINGS_TOPIC, READINGS_QOS)
            for i in range(sites):
                self.create_subscription(AnemometerReading, f"/s{i:03d}/wind/raw", pub.publish, READINGS_SUB_QOS)

    class BareGust(Node):
        def __init__(self) -> None:
            super().__init__("bare_gust")
            self._pubs = {f"s{i:03d}": self.create_publisher(GustEstimate, f"/s{i:03d}/wind/gust", ESTIMATE_QOS)
                          for i in range(sites)}
            self._next: dict[str, float] = {}
            self._last = f"a{sensors - 1}"
            self.create_subscription(AnemometerReading, READINGS_TOPIC, self._on, READINGS_SUB_QOS)

        def _on(self, m: AnemometerReading) -> None:
            if m.sensor_id != self._last:
                return
            t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            nxt = self._next.setdefault(m.site_id, math.ceil(t / 0.5 - 1e-9) * 0.5)
            while t >= nxt - 1e-9:
                g = GustEstimate(site_id=m.site_id, gust_3s_mps=m.speed_mps)
                g.header.stamp.sec = int(nxt)
                g.header.stamp.nanosec = round((nxt - int(nxt)) * 1e9)
                self._pubs[m.site_id].publish(g)
                nxt += 0.5
            self._next[m.site_id] = nxt

    return run_node(BareIngest if kind == "ingest" else BareGust, ["bare"])


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] in ("bare-ingest", "bare-gust"):
        sys.exit(_bare(sys.argv[1][5:], int(sys.argv[2]), int(sys.argv[3])))
    if len(sys.argv) in (4, 5) and sys.argv[1] == "relay":
        sys.exit(_relay(*sys.argv[2:]))
    if len(sys.argv) == 6 and sys.argv[1] == "loadgen":
        sys.exit(_loadgen(int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])))
    sys.exit("usage: python -m railwind_ros.bench.graph relay IN OUT [raw|typed]")
