"""Issue 13's UDP attacks on real ingest and gust processes: dilution of the reference anemometer
(1-2 m/s at 40 Hz from a foreign source) and a hijacker on a sensor's port."""

from __future__ import annotations

import contextlib
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from railwind_ros.monitoring.sensors import format_mwv

pytestmark = pytest.mark.ros

SITE = """
site_id: {sid}
kind: open_line
ground: embankment
track_bearing: {{value: 90.0, unit: deg, source: test}}
curve_radius: {{value: 600.0, unit: m, source: test}}
cant: {{value: 85.0, unit: mm, source: test}}
reference_sensor: a2
sensor_timeout: {{value: 2.0, unit: s, source: test}}
sample_rate: {{value: 4.0, unit: Hz, source: test}}
correction:
  height_factor: {{value: 0.8, unit: "1", source: test}}
anemometers:
{anemometers}
"""
WIND_MPS = 40.0
RATE_HZ = 4.0


def _udp(host: str = "127.0.0.1") -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((host, 0))
    return s


def _site(tmp: Path, sid: str, ports: list[int], sources: list[socket.socket], *, pin_port: bool) -> Path:
    rows = []
    for i, (p, src) in enumerate(zip(ports, sources, strict=True)):
        pin = f"source_port: {src.getsockname()[1]}, " if pin_port else ""
        rows.append(
            f"  - {{id: a{i + 1}, udp_port: {p}, source_host: 127.0.0.1, {pin}"
            f"position: {{value: {20.0 * (i - 1)}, unit: m, source: test}}, "
            f"height: {{value: 5.0, unit: m, source: test}}}}"
        )
    path = tmp / f"{sid}.yaml"
    path.write_text(SITE.format(sid=sid, anemometers="\n".join(rows)))
    return path


class _Sender(threading.Thread):
    """Sends MWV datagrams at ``rate_hz`` on a fixed schedule (catching up when the busy test process
    was late, so the rate holds), ``burst`` at a time."""

    def __init__(self, sock: socket.socket, port: int, rate_hz: float, speed, *, burst: int = 1) -> None:
        super().__init__(daemon=True)
        self.sock, self.port, self.period, self.speed, self.burst = sock, port, burst / rate_hz, speed, burst
        self.stop = False

    def run(self) -> None:
        k = 0
        next_t = time.monotonic()
        while not self.stop:
            for _ in range(self.burst):
                with contextlib.suppress(OSError):
                    self.sock.sendto(format_mwv(180.0, self.speed(k)).encode(), ("127.0.0.1", self.port))
                k += 1
            next_t += self.period
            time.sleep(max(0.0, next_t - time.monotonic()))


def _free_ports(n: int) -> list[int]:
    socks = [_udp() for _ in range(n)]
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def test_dilution_from_foreign_sources_and_a_port_hijacker_change_nothing(tmp_path: Path) -> None:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from railwind_msgs.msg import GustEstimate

    from railwind_ros.nodes.common import ESTIMATE_QOS

    ports = {"strict": _free_ports(3), "loose": _free_ports(3)}
    genuine = {sid: [_udp() for _ in range(3)] for sid in ports}
    files = [_site(tmp_path, "strict", ports["strict"], genuine["strict"], pin_port=True),
             _site(tmp_path, "loose", ports["loose"], genuine["loose"], pin_port=False)]
    # a hijacker holds strict/a3's port before ingest starts (SO_REUSEADDR + SO_REUSEPORT, as in the issue)
    thief = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    thief.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    thief.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    thief.bind(("127.0.0.1", ports["strict"][2]))
    param = "site_files:=[" + ",".join(str(f) for f in files) + "]"
    procs = [subprocess.Popen([sys.executable, "-m", f"railwind_ros.nodes.{n}", "--ros-args", "-p", param,
                               "--log-level", "error"], stderr=subprocess.PIPE, text=True) for n in ("ingest", "gust")]
    rclpy.init()
    node = rclpy.create_node("test_ingest_attacks")
    gusts: dict[str, list[tuple[float, GustEstimate]]] = {"strict": [], "loose": []}
    diags: dict[str, tuple[int, str, dict[str, str]]] = {}
    for sid in gusts:
        node.create_subscription(GustEstimate, f"/{sid}/wind/gust",
                                 lambda m, sid=sid: gusts[sid].append((time.monotonic(), m)), ESTIMATE_QOS)

    def on_diag(arr: DiagnosticArray) -> None:
        for st in arr.status:
            diags[st.name] = (st.level[0] if isinstance(st.level, bytes) else st.level, st.message,
                              {kv.key: kv.value for kv in st.values})

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 50)
    senders: list[_Sender] = []

    def spin(seconds: float, until=None) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
            if until is not None and until():
                return True
        return until() if until else True

    try:
        # ingest reports the port it cannot bind, as an ERROR naming the cause
        assert spin(30, lambda: "railwind ingest: strict/a3" in diags), "no ingest diagnostics"
        level, text, values = diags["railwind ingest: strict/a3"]
        assert level == 2 and "in use by another process" in text and values["udp_bound_count"] == "0"
        thief.close()  # the hijacker leaves: ingest takes the port within its retry period
        assert spin(10, lambda: diags["railwind ingest: strict/a3"][2]["udp_bound_count"] == "1")
        # while ingest holds the ports nobody else can bind them
        for p in ports["strict"] + ports["loose"]:
            second = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            second.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            second.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
            with pytest.raises(OSError):  # noqa: PT011 - any refusal to bind is the outcome wanted
                second.bind(("127.0.0.1", p))
            second.close()
        for sid in ports:
            for src, p in zip(genuine[sid], ports[sid], strict=True):
                senders.append(_Sender(src, p, RATE_HZ, lambda k: WIND_MPS + (k % 5) * 0.2))
        for s in senders:
            s.start()
        assert spin(20, lambda: all(len(v) > 10 for v in gusts.values())), {k: len(v) for k, v in gusts.items()}
        t_attack = time.monotonic()
        # 1-2 m/s at 40 Hz to the reference anemometer's port: from another address, and from loopback
        # on another port (on "loose", whose site file pins no source port, that one is the sensor's address)
        forged = lambda k: 1.0 + (k % 10) * 0.1  # noqa: E731
        attackers = [_Sender(_udp("127.0.0.2"), ports["strict"][1], 40.0, forged),
                     _Sender(_udp(), ports["strict"][1], 40.0, forged),
                     _Sender(_udp(), ports["loose"][1], 40.0, forged)]
        for a in attackers:
            a.start()
        senders += attackers
        spin(12)
    finally:
        for s in senders:
            s.stop = True
        for p in procs:
            p.send_signal(signal.SIGINT)
        errs = [p.communicate(timeout=20)[1] for p in procs]
        node.destroy_node()
        rclpy.try_shutdown()
    assert all("Traceback" not in e for e in errs), errs
    genuine_gust = 0.8 * WIND_MPS
    for sid in ("strict", "loose"):
        during = [m for t, m in gusts[sid] if t > t_attack + 1.0]
        assert len(during) > 10, sid
        low = min(m.gust_3s_mps for m in during)
        assert low > 0.95 * genuine_gust, (sid, low)  # the issue: 32.1 -> 2.6 m/s
    # strict: every forged datagram dropped by source, a2 never looks diluted (a busy machine may
    # still starve the test's own 4 Hz feed now and then: "few samples" is not what is tested here)
    flagged = [m.quality_detail for t, m in gusts["strict"] if t > t_attack and "far below" in m.quality_detail]
    assert not flagged, flagged
    strict_a2 = diags["railwind ingest: strict/a2"][2]
    assert int(strict_a2["rejected_foreign_source_count"]) > 200 and "rejected_rate_exceeded_count" not in strict_a2
    # loose: the forger's datagrams come from the sensor's own address; the rate limit drops most,
    # the cross-check flags a2, and the site's gust is the 2-out-of-3 vote
    loose_a2 = diags["railwind ingest: loose/a2"][2]
    assert int(loose_a2["rejected_rate_exceeded_count"]) > 200
    # (whether a2 is also flagged "far below" depends on how much of the flood the rate limit lets
    # through beside the genuine samples: on a busy machine the senders' timing varies, so that is
    # tested deterministically in test_sensor_hardening; here: a flag, when raised, degrades)
    flagged = [m for t, m in gusts["loose"] if t > t_attack and "a2 far below its neighbours" in m.quality_detail]
    assert all(m.quality == GustEstimate.QUALITY_DEGRADED for m in flagged)


def test_ingest_stamps_readings_past_2038_correctly(tmp_path: Path) -> None:
    """The ingest node on a clock in 2040 stamps NMEA samples 2040, not 1904. (The node clock is
    replaced in-process: a /clock message cannot carry 2040, rclpy's time source refuses it.)"""
    import rclpy

    from railwind_ros.monitoring.site import load_site
    from railwind_ros.nodes.common import stamp_to_s
    from railwind_ros.nodes.ingest import IngestNode

    path = _site(tmp_path, "future", _free_ports(3), [_udp() for _ in range(3)], pin_port=False)
    t_2040 = 2_240_000_000 * 10**9

    class _Clock:
        ns = t_2040

        def now(self) -> object:
            _Clock.ns += 250_000_000
            return type("T", (), {"nanoseconds": _Clock.ns})()

    rclpy.init(args=["test", "--ros-args", "-p", f"site_files:=[{path}]", "-p", "udp:=false"])
    try:
        node = IngestNode()
        out: list[object] = []
        node.get_clock = _Clock  # type: ignore[method-assign]
        node._pub.publish = out.append  # type: ignore[method-assign]
        site = load_site(path)
        a = site.anemometers[0]
        for _ in range(5):
            node._on_nmea(site, a, (site.site_id, a.sensor_id), format_mwv(180.0, 20.0).encode())
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    assert len(out) == 5
    stamps = [stamp_to_s(m.header.stamp) for m in out]
    assert stamps == pytest.approx([t_2040 / 1e9 + 0.25 * (k + 1) for k in range(5)])  # 2040-12-25, not 1904
    assert out[0].header.stamp.sec < 0  # the int32 field holds the bits; read unsigned (railwind_ros.monitoring.stamps)


def test_ingest_logs_each_udp_sensor_it_listens_to_at_start_up(tmp_path: Path) -> None:
    """The start-up line deploying.md promises (`<site>/<sensor>: NMEA MWV on udp://host:port, only
    from ...`), once per sensor, as soon as its port is bound: the first bind is made at start-up."""
    import rclpy

    from railwind_ros.nodes.ingest import IngestNode

    ports = _free_ports(3)
    path = _site(tmp_path, "logged", ports, [_udp() for _ in range(3)], pin_port=False)
    lines: list[str] = []

    class _Log:
        def __getattr__(self, level: str) -> object:
            return lambda msg, *a, **k: lines.append(f"{level}: {msg}")

    class _Captured(IngestNode):
        def get_logger(self) -> object:  # type: ignore[override]
            return _Log()

    rclpy.init(args=["test", "--ros-args", "-p", f"site_files:=[{path}]"])
    try:
        node = _Captured()
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    listening = [ln for ln in lines if "NMEA MWV on udp://" in ln]
    assert len(listening) == 3, lines
    for sensor, port in zip(("a1", "a2", "a3"), ports, strict=True):
        assert any(ln.startswith(f"info: logged/{sensor}: NMEA MWV on udp://127.0.0.1:{port}, only from 127.0.0.1")
                   for ln in listening), listening
