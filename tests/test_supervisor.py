"""A supervisor that never leaves a site unprotected (issue 13 item 5), and the console on a live
graph (issue 10 item 5): restart limit in a sliding window; the 6th crash of one node gives it up
while the rest of the graph keeps running, the other site normally and the affected site fail-safe;
`railwind watch --once --json` then shows strict JSON, no passed train, and the silent site's wind
as "no communication"; with no graph running it exits non-zero."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from railwind_ros.commands.launch import RestartBudget

SITE = """
site_id: {sid}
kind: open_line
ground: embankment
track_bearing: {{value: 90.0, unit: deg, source: "test"}}
curve_radius: {{value: 600.0, unit: m, source: "test"}}
cant: {{value: 85.0, unit: mm, source: "test"}}
reference_sensor: a2
sensor_timeout: {{value: 2.0, unit: s, source: "test"}}
correction:
  height_factor: {{value: 0.8, unit: "1", source: "test"}}
anemometers:
{anemometers}
"""


def test_restart_budget_is_a_sliding_window() -> None:
    b = RestartBudget(max_restarts=5, window_s=60.0)
    assert all(b.crashed(t) for t in (0.0, 1.0, 2.0, 3.0, 4.0))  # restarts 1-5
    assert not b.crashed(5.0)  # the 6th crash within 60 s: given up
    b = RestartBudget(max_restarts=5, window_s=60.0)
    assert all(b.crashed(t) for t in (0.0, 1.0, 2.0, 3.0, 4.0))
    assert b.crashed(70.0) and b.recent == 1  # healthy for a window: the count starts again
    assert all(b.crashed(t) for t in (71.0, 72.0, 73.0, 74.0))
    assert not b.crashed(75.0)


def test_isolated_sites_get_their_own_ingest_gust_and_predictor_and_ros_args_reach_every_node() -> None:
    import argparse

    from railwind_ros.commands.launch import node_command, units

    args = argparse.Namespace(without=None, isolate_sites=True, site=["field-test", "tunnel-exit"], params=None,
                              policy=None, use_sim_time=False, log_level="warn",
                              ros_args=["-p", "warning:prediction_timeout_s:=2.0", "-r", "/diagnostics:=/d"])
    us = units(args)
    assert sorted(u.label for u in us) == sorted(["field_test/ingest", "tunnel_exit/ingest", "field_test/gust",
                                                  "tunnel_exit/gust", "trains", "field_test/predictor",
                                                  "tunnel_exit/predictor", "warning"])
    gust = next(u for u in us if u.label == "tunnel_exit/gust")
    cmd = node_command("gust", args, gust)
    assert cmd[cmd.index("-r") + 1] == "__ns:=/tunnel_exit" and "site_files:=[tunnel-exit]" in cmd
    assert cmd[-4:] == ["-p", "warning:prediction_timeout_s:=2.0", "-r", "/diagnostics:=/d"]  # last: they win
    warning = node_command("warning", args, next(u for u in us if u.node == "warning"))
    assert "site_files:=[field-test,tunnel-exit]" in warning and "__ns:=/tunnel_exit" not in warning


def test_wayside_option_makes_ingest_gust_and_predictor_one_process_per_site() -> None:
    import argparse

    from railwind_ros.commands.launch import LaunchError, node_command, units

    base = dict(without=None, site=["field-test", "tunnel-exit"], params=None, policy=None, use_sim_time=False,
                log_level="warn", ros_args=None, wayside=True)
    assert [u.label for u in units(argparse.Namespace(isolate_sites=False, **base))] == [
        "wayside", "trains", "warning"]
    us = units(argparse.Namespace(isolate_sites=True, **base))
    assert sorted(u.label for u in us) == sorted(["field_test/wayside", "tunnel_exit/wayside", "trains", "warning"])
    cmd = node_command("wayside", argparse.Namespace(isolate_sites=True, **base),
                       next(u for u in us if u.label == "tunnel_exit/wayside"))
    assert cmd[2] == "railwind_ros.nodes.wayside" and "site_files:=[tunnel-exit]" in cmd
    assert cmd[3] == "--ros-args"  # the predictor inside
    # the predictor elsewhere (a central host predicts): the wayside process is told so
    without = units(argparse.Namespace(isolate_sites=False, **(base | {"without": ["predictor"]})))
    assert [u.label for u in without] == ["wayside", "trains", "warning"]
    cmd = node_command("wayside", argparse.Namespace(isolate_sites=False, **base), without[0])
    assert cmd[2:5] == ["railwind_ros.nodes.wayside", "--no-predictor", "--ros-args"]
    with pytest.raises(LaunchError, match="--wayside"):
        units(argparse.Namespace(isolate_sites=False, **(base | {"without": ["gust"]})))


@pytest.mark.ros
def test_launch_wayside_carries_the_wind_from_udp_to_a_warning(tmp_path: Path, spin_node) -> None:
    """`railwind launch --wayside`: one wayside process instead of ingest, gust and predictor, and a
    storm sent as NMEA over loopback UDP (ingest's UDP threads hand the readings over) still ends in
    a RESTRICT or STOP for a reported train."""
    import rclpy
    from railwind_msgs.msg import TrainApproach, WheelUnloadingWarning

    from railwind_ros.nodes.common import ALERT_QOS
    from railwind_ros.nodes.secure import secure_publisher
    from railwind_ros.nodes.trains import APPROACH_TOPIC, TRAINS_QOS

    ports = _free_ports(3)
    site = _site(tmp_path, "windy", ports)
    log = (tmp_path / "launch.log").open("w+")
    launch = subprocess.Popen([sys.executable, "-m", "railwind_ros.cli", "launch", "--wayside", "--site", str(site),
                               "--log-level", "warn"], stderr=log)
    feed = Feed(ports, 35.0)
    rclpy.init()
    node = rclpy.create_node("test_launch_wayside")
    got: dict[str, WheelUnloadingWarning] = {}
    node.create_subscription(WheelUnloadingWarning, "/railwind/alerts", lambda m: got.__setitem__(m.train_id, m),
                             ALERT_QOS)
    trains = secure_publisher(node, TrainApproach, APPROACH_TOPIC, TRAINS_QOS)

    def spin_until(cond, timeout: float) -> bool:
        return spin_node(node, cond, timeout)

    try:
        assert spin_until(lambda: trains.get_subscription_count() >= 1
                          and node.count_publishers("/windy/wind/gust") >= 1, 60), Path(log.name).read_text()
        assert len(_pids("railwind_ros.nodes.wayside", parent=launch.pid)) == 1
        assert not any(_pids(f"railwind_ros.nodes.{n}", parent=launch.pid) for n in ("ingest", "gust", "predictor"))
        feed.start()
        m = TrainApproach(train_id="W1", vehicle_type="e233", site_id="windy", speed_mps=100 / 3.6, eta_s=120.0,
                          direction=TrainApproach.DIRECTION_UP)
        m.header.stamp = node.get_clock().now().to_msg()
        trains.publish(m)
        ok = lambda: "W1" in got and not got["W1"].fail_safe and got["W1"].level >= WheelUnloadingWarning.RESTRICT  # noqa: E731
        assert spin_until(ok, 60), {k: (v.level, v.fail_safe, v.reason) for k, v in got.items()}
    finally:
        feed.stop = True
        node.destroy_node()
        rclpy.try_shutdown()
        launch.send_signal(signal.SIGINT)
        try:
            launch.wait(timeout=20)
        except subprocess.TimeoutExpired:
            launch.kill()
        log.close()


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def _site(tmp: Path, sid: str, ports: list[int]) -> Path:
    an = "\n".join(
        f"  - {{id: a{i + 1}, udp_port: {p}, position: {{value: {20.0 * (i - 1)}, unit: m, source: test}}, "
        f"height: {{value: 5.0, unit: m, source: test}}}}" for i, p in enumerate(ports))
    path = tmp / f"{sid}.yaml"
    path.write_text(SITE.format(sid=sid, anemometers=an))
    return path


class Feed(threading.Thread):
    """MWV sentences at 4 Hz to each port, the speed varying by +-0.1 m/s (a real cup is never
    exactly steady; identical samples in a row mark a sensor stuck)."""

    def __init__(self, ports: list[int], speed: float) -> None:
        super().__init__(daemon=True)
        from railwind_ros.monitoring.sensors import format_mwv

        self.lines = [format_mwv(180.0, speed + d).encode() for d in (0.0, 0.1, 0.0, -0.1)]
        self.ports, self.stop = ports, False
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def run(self) -> None:
        # on a fixed schedule (a late wake-up is not a lost sample: a real sensor's clock does not
        # stall with the test process), so the 3-s windows hold their 12 samples on a busy machine
        i, t0 = 0, time.monotonic()
        while not self.stop:
            for p in self.ports:
                self.sock.sendto(self.lines[i % len(self.lines)], ("127.0.0.1", p))
            i += 1
            time.sleep(max(0.0, t0 + 0.25 * i - time.monotonic()))


def _pids(*needles: str, parent: int) -> list[int]:
    """Processes started by ``parent`` (the launch supervisor under test; not another test's node
    processes on the same machine) whose command line holds every needle."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().split(b"\0")
            status = (d / "status").read_text()
        except OSError:
            continue
        ppid = re.search(r"^PPid:\s*(\d+)", status, re.MULTILINE)
        if ppid is None or int(ppid.group(1)) != parent:
            continue
        args = [c.decode(errors="replace") for c in cmd]
        if all(any(n in a for a in args) for n in needles):
            out.append(int(d.name))
    return out


def _strict_json(text: str) -> dict:
    def bad(c: str) -> None:
        raise ValueError(f"not strict JSON: {c}")

    return json.loads(text, parse_constant=bad)


@pytest.mark.ros
def test_no_graph_running_watch_exits_non_zero() -> None:
    env = dict(os.environ, ROS_DOMAIN_ID="231")  # a domain no test graph uses (conftest draws 10-200)
    p = subprocess.run([sys.executable, "-m", "railwind_ros.cli", "watch", "--once", "--json", "--timeout", "2"],
                       capture_output=True, text=True, timeout=60, env=env)
    assert p.returncode == 1, p.stderr
    snap = _strict_json(p.stdout)
    assert snap["status"] == "no_warning_node" and not snap["warning_node_heard"] and snap["warnings"] == []
    assert "no warning node heard" in p.stderr


@pytest.mark.ros
def test_sixth_crash_leaves_other_site_running_and_affected_site_fail_safe(tmp_path: Path, spin_node) -> None:
    import rclpy
    from railwind_msgs.msg import GustEstimate, TrainApproach, WheelUnloadingWarning

    from railwind_ros.nodes.common import ALERT_QOS, ESTIMATE_QOS
    from railwind_ros.nodes.secure import secure_publisher
    from railwind_ros.nodes.trains import APPROACH_TOPIC, TRAINS_QOS

    ports_w, ports_c = _free_ports(3), _free_ports(3)
    site_w, site_c = _site(tmp_path, "windy", ports_w), _site(tmp_path, "calm", ports_c)
    log = (tmp_path / "launch.log").open("w+")
    launch = subprocess.Popen([sys.executable, "-m", "railwind_ros.cli", "launch", "--isolate-sites",
                               "--site", str(site_w), "--site", str(site_c), "--log-level", "warn"],
                              stderr=log)
    feeds = [Feed(ports_w, 35.0), Feed(ports_c, 5.0)]
    rclpy.init()
    node = rclpy.create_node("test_supervisor")
    warnings: dict[str, WheelUnloadingWarning] = {}
    gusts: dict[str, list[tuple[float, GustEstimate]]] = {"windy": [], "calm": []}
    history: list[tuple[float, WheelUnloadingWarning]] = []

    def on_warning(m: WheelUnloadingWarning) -> None:
        warnings[m.train_id] = m
        history.append((time.monotonic(), m))

    node.create_subscription(WheelUnloadingWarning, "/railwind/alerts", on_warning, ALERT_QOS)
    for sid in gusts:
        node.create_subscription(GustEstimate, f"/{sid}/wind/gust",
                                 lambda m, s=sid: gusts[s].append((time.monotonic(), m)), ESTIMATE_QOS)
    trains = secure_publisher(node, TrainApproach, APPROACH_TOPIC, TRAINS_QOS)  # nodes accept only signed reports

    def spin_until(cond, timeout: float) -> bool:
        return spin_node(node, cond, timeout)

    def report(tid: str, sid: str, *, passed: bool = False) -> None:
        m = TrainApproach(train_id=tid, vehicle_type="e233", site_id=sid, speed_mps=100 / 3.6, eta_s=120.0,
                          direction=TrainApproach.DIRECTION_UP, passed=passed)
        m.header.stamp = node.get_clock().now().to_msg()
        trains.publish(m)

    def launch_log() -> str:
        log.flush()
        return Path(log.name).read_text()

    try:
        assert spin_until(
            lambda: trains.get_subscription_count() >= 1
            and node.count_publishers("/railwind/alerts") >= 1
            and len(_pids("railwind_ros.nodes.gust", "__ns:=/calm", parent=launch.pid)) == 1,
            60,
        ), launch_log()
        for f in feeds:
            f.start()
        report("W1", "windy")
        report("C1", "calm")
        report("W2", "windy")
        settled = lambda: all(t in warnings and not warnings[t].fail_safe for t in ("W1", "W2", "C1"))  # noqa: E731
        assert spin_until(settled, 60), ({k: (v.level, v.fail_safe, v.reason) for k, v in warnings.items()},
                                         {s: [g.quality_detail for _, g in v[-3:]] for s, v in gusts.items()})
        assert (
            warnings["W1"].level >= WheelUnloadingWarning.RESTRICT
            and warnings["C1"].level == WheelUnloadingWarning.NORMAL
        )

        # the calm site's gust node crashes 6 times in a row (SIGKILL); it is restarted 5 times, then given up
        t_first_crash = time.monotonic()
        def calm_gust() -> list[int]:
            return _pids("railwind_ros.nodes.gust", "__ns:=/calm", parent=launch.pid)

        for crash in range(6):
            (pid,) = calm_gust()
            os.kill(pid, signal.SIGKILL)
            if crash < 5:
                assert spin_until(lambda p=pid: calm_gust() not in ([], [p]), 30), launch_log()
        t_given_up = time.monotonic()
        assert spin_until(
            lambda: "calm/gust exited with status -9: 6 exits within 60 s; given up" in launch_log(), 10
        ), launch_log()
        assert launch.poll() is None, "the supervisor stopped the graph"
        assert _pids("railwind_ros.nodes.gust", "__ns:=/calm", parent=launch.pid) == []
        assert len(_pids("railwind_ros.nodes.gust", "__ns:=/windy", parent=launch.pid)) == 1

        # the affected site goes fail-safe through the warning node's watchdog (timeout 3 s) ...
        assert spin_until(
            lambda: warnings["C1"].fail_safe and warnings["C1"].level >= WheelUnloadingWarning.RESTRICT, 15
        )
        assert time.monotonic() - t_given_up < 3.0 + 10.0
        t_fs = min(t for t, m in history if m.train_id == "C1" and m.fail_safe and t > t_first_crash)
        print(f"C1 fail-safe {t_fs - t_first_crash:.1f} s after the calm gust node's first crash")
        # ... the other site keeps running normally: fresh, valid estimates and a train warned on them
        # (the MWV lines carry no time, so they are stamped on receipt: on a machine busy restarting the
        # dead node, a burst of late receipts can leave one 3-s window short of samples and honestly
        # DEGRADED; what must hold is that the site goes on and gives 4 fresh OK estimates in a row)
        n_before = len(gusts["windy"])

        def four_fresh_ok() -> bool:
            fresh = gusts["windy"][n_before:]
            return len(fresh) >= 4 and all(g.quality == GustEstimate.QUALITY_OK for _, g in fresh[-4:])

        assert spin_until(four_fresh_ok, 30), [g.quality_detail for _, g in gusts["windy"][n_before:]]
        assert not warnings["W1"].fail_safe and warnings["W1"].level >= WheelUnloadingWarning.RESTRICT
        report("W3", "windy")  # a train reported now is still predicted and warned normally
        assert spin_until(lambda: "W3" in warnings and not warnings["W3"].fail_safe, 20)

        # the console on this running graph: W2 passes and is gone; strict JSON; the dead gust node's site
        # shows "no communication" for its wind, not its last values
        report("W2", "windy", passed=True)
        spin_until(lambda: False, 1.0)
        out = subprocess.run([sys.executable, "-m", "railwind_ros.cli", "watch", "--once", "--json", "--timeout", "5"],
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        snap = _strict_json(out.stdout)
        rows = {r["train_id"]: r for r in snap["warnings"]}
        assert "W2" not in rows and {"W1", "W3", "C1"} <= set(rows), rows
        assert rows["C1"]["fail_safe"] and rows["C1"]["level"] in ("RESTRICT", "STOP")
        # W1 keeps its restriction; the dead gust node of the other site must not make it fail-safe. On a
        # busy machine its own site's receipt-stamped feed can leave one window DEGRADED (an honest
        # fail-safe RESTRICT, seen once in a fresh-clone run), so that reason alone is allowed
        w1 = rows["W1"]
        assert w1["level"] in ("RESTRICT", "STOP"), w1
        assert not w1["fail_safe"] or "wind data DEGRADED" in w1["reason"], w1
        sites = {s["site_id"]: s for s in snap["sites"]}
        # the same honest cause as above for the snapshot's one estimate (seen once in a fresh-clone run:
        # DEGRADED at that instant, after four fresh OK ones); any other quality is a failure
        windy = sites["windy"]
        assert windy["communication"], windy
        assert windy["quality"] == "OK" or (windy["quality"] == "DEGRADED"
                                            and windy["quality_detail"].startswith("few samples in window")), windy
        assert not sites["calm"]["communication"] and "gust_3s_mps" not in sites["calm"]
        assert snap["status"] == "warnings"
    finally:
        for f in feeds:
            f.stop = True
        node.destroy_node()
        rclpy.try_shutdown()
        launch.send_signal(signal.SIGINT)
        launch.wait(timeout=30)
        log.close()
    assert launch.returncode == 1  # a node was given up
