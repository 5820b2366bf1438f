"""The node graph for real: `railwind launch` (five node processes over DDS), NMEA 0183 over UDP on
loopback, train approaches, and separate subscriber processes; what operators would see."""

from __future__ import annotations

import json
import math
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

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
        f"height: {{value: 5.0, unit: m, source: test}}}}"
        for i, p in enumerate(ports)
    )
    path = tmp / f"{sid}.yaml"
    path.write_text(SITE.format(sid=sid, anemometers=an))
    return path


class Feed(threading.Thread):
    """Sends MWV sentences at 4 Hz to each port while ``on``; ``speed`` and ``angle`` settable."""

    def __init__(self, ports: list[int], speed: float, angle_deg: float) -> None:
        super().__init__(daemon=True)
        from railwind_ros.monitoring.sensors import format_mwv

        self.fmt = format_mwv
        self.ports, self.speed, self.angle = ports, speed, angle_deg
        self.on, self.stop = True, False
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def run(self) -> None:
        # +-0.1 m/s (a real cup is never exactly steady: identical samples in a row mark a sensor
        # stuck), on a fixed schedule so a busy test process does not thin the 3-s windows
        i, t0 = 0, time.monotonic()
        while not self.stop:
            if self.on:
                d = (0.0, 0.1, 0.0, -0.1)[i % 4]
                for p in self.ports:
                    self.sock.sendto(self.fmt(self.angle, self.speed + d).encode(), ("127.0.0.1", p))
            i += 1
            time.sleep(max(0.0, t0 + 0.25 * i - time.monotonic()))


def test_udp_nmea_and_trains_through_the_graph_to_operator_warnings(tmp_path: Path, spin_node) -> None:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from railwind_msgs.msg import TrainApproach, WheelUnloadingWarning

    from railwind_ros.nodes.common import ALERT_QOS
    from railwind_ros.nodes.secure import secure_publisher
    from railwind_ros.nodes.trains import APPROACH_TOPIC, TRAINS_QOS
    from railwind_ros.physics.qsa import wheel_unloading_in_wind
    from railwind_ros.physics.vehicle import load_vehicle

    ports_a, ports_b = _free_ports(3), _free_ports(3)
    site_a, site_b = _site(tmp_path, "windy", ports_a), _site(tmp_path, "calm", ports_b)
    launch = subprocess.Popen([sys.executable, "-m", "railwind_ros.cli", "launch", "--site", str(site_a),
                               "--site", str(site_b), "--log-level", "warn"])
    feed_a = Feed(ports_a, speed=35.0, angle_deg=180.0)  # from the south: from the right of the UP track
    feed_b = Feed(ports_b, speed=5.0, angle_deg=180.0)
    rclpy.init()
    node = rclpy.create_node("test_graph_operator")
    warnings: dict[str, WheelUnloadingWarning] = {}
    history: list[WheelUnloadingWarning] = []
    diags: dict[str, dict[str, str]] = {}

    def on_warning(m: WheelUnloadingWarning) -> None:
        warnings[m.train_id] = m
        history.append(m)

    def on_diag(arr: DiagnosticArray) -> None:
        for st in arr.status:
            diags[st.name] = {kv.key: kv.value for kv in st.values}

    node.create_subscription(WheelUnloadingWarning, "/railwind/alerts", on_warning, ALERT_QOS)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 50)
    trains = secure_publisher(node, TrainApproach, APPROACH_TOPIC, TRAINS_QOS)

    def spin_until(cond, timeout: float) -> bool:
        return spin_node(node, cond, timeout)

    try:
        assert spin_until(
            lambda: trains.get_subscription_count() >= 1 and node.count_publishers("/railwind/alerts") >= 1, 30
        )
        feed_a.start()
        feed_b.start()
        speed = 100 / 3.6
        for tid, sid in (("T1", "windy"), ("T2", "calm")):
            m = TrainApproach(train_id=tid, vehicle_type="e233", site_id=sid, speed_mps=speed, eta_s=120.0,
                              direction=TrainApproach.DIRECTION_UP)
            m.header.stamp = node.get_clock().now().to_msg()
            trains.publish(m)

        def settled() -> bool:
            w1, w2 = warnings.get("T1"), warnings.get("T2")
            return bool(w1 and w2 and not w1.fail_safe and not w2.fail_safe)

        assert spin_until(settled, 30), f"no settled warnings: {warnings}"
        w1, w2 = warnings["T1"], warnings["T2"]
        # strong wind: the quasi-static ratio at the 3-s gust (35 m/s x 0.8) exceeds the limit
        e233 = load_vehicle("e233")
        d_expected = float(wheel_unloading_in_wind(e233, 35.0 * 0.8, speed, yaw_rad=math.pi / 2, ground="embankment",
                                                   curve_radius_m=600.0, cant_m=0.085).d_static)
        assert d_expected > 0.9
        assert w1.level in (WheelUnloadingWarning.RESTRICT, WheelUnloadingWarning.STOP)
        assert w1.predicted_ratio == pytest.approx(d_expected, abs=2e-3)  # the predictor's table lookup
        assert w1.recommended_speed_limit_mps < speed
        assert w2.level == WheelUnloadingWarning.NORMAL and math.isinf(w2.recommended_speed_limit_mps)

        # a console that joins now still gets the current warnings (transient-local)
        out = subprocess.run([sys.executable, "-m", "railwind_ros.cli", "watch", "--once", "--json", "--timeout", "4"],
                             capture_output=True, text=True, timeout=60, check=True)
        seen = {r["train_id"]: r for r in json.loads(out.stdout)["warnings"]}
        assert set(seen) == {"T1", "T2"}
        spin_until(lambda: False, 0.5)
        for tid, row in seen.items():  # the late joiner's newest warning is one the live subscriber saw
            same = [m for m in history if m.train_id == tid
                    and abs(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 - row["stamp_s"]) < 1e-6]
            assert same and same[-1].level == row["level_code"], (tid, row)
        assert seen["T1"]["level"] in ("RESTRICT", "STOP")

        # malformed NMEA is counted and rejected; nothing dies
        junk = [b"$WIMWV,180.0,R,10.00,M,A*00\r\n", b"$WIMWV,180.0,R,10.0", bytes(range(256)),
                b"$WIMWV,180.0,R,500.00,M,A*" + b"%02X" % 0, b"\xff\xfe garbage"]
        from railwind_ros.monitoring.sensors import format_mwv

        junk[3] = format_mwv(180.0, 500.0).encode()  # a valid sentence with an absurd speed
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for j in junk:
            s.sendto(j, ("127.0.0.1", ports_a[0]))

        def counted() -> bool:
            d = diags.get("railwind ingest: windy/a1", {})
            return all(
                int(d.get(f"rejected_{k}_count", 0)) >= 1 for k in ("checksum", "framing", "not_text", "out_of_range")
            )

        assert spin_until(counted, 10), diags.get("railwind ingest: windy/a1")
        assert launch.poll() is None

        # kill the calm site's feed: fail-safe RESTRICT within the sensor timeout (2 s) plus a margin
        feed_b.on = False
        t_kill = time.monotonic()
        assert spin_until(
            lambda: warnings["T2"].fail_safe and warnings["T2"].level >= WheelUnloadingWarning.RESTRICT, 10
        )
        to_fail_safe = time.monotonic() - t_kill
        print(f"\nsensor feed dead -> fail-safe RESTRICT after {to_fail_safe:.2f} s (sensor timeout 2 s)")
        assert to_fail_safe < 2.0 + 3.0
        assert warnings["T2"].recommended_speed_limit_mps == pytest.approx(25 / 3.6)
        assert launch.poll() is None, "a node died"
    finally:
        feed_a.stop = feed_b.stop = True
        node.destroy_node()
        rclpy.try_shutdown()
        launch.send_signal(signal.SIGINT)
        launch.wait(timeout=20)
    assert launch.returncode == 0
