"""A forger on the same DDS domain against the real graph (trains, predictor, warning processes) and
the operator console: forged, unsigned, far-future, far-past and replayed messages are all rejected
and counted, and no level is lowered (issue 13 item 1)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
import typing
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros
HERE = Path(__file__).resolve().parent


def test_a_forger_on_the_domain_changes_nothing(tmp_path: Path, diagnostics_of: typing.Any,
                                                decision_graph: typing.Any) -> None:
    import os

    import rclpy
    from railwind_msgs.msg import GustEstimate, TrainApproach, WheelUnloadingWarning
    from rclpy.serialization import serialize_message

    from railwind_ros.monitoring.security import generate_key_file
    from railwind_ros.monitoring.site import load_site
    from railwind_ros.nodes.common import ALERT_QOS, ESTIMATE_QOS
    from railwind_ros.nodes.secure import secure_publisher, secure_subscription, verifier_counts
    from railwind_ros.nodes.trains import APPROACH_TOPIC, TRAINS_QOS
    from railwind_ros.nodes.warning import ALERT_TOPIC

    site = load_site("field-test")
    launch = decision_graph("field-test")
    rclpy.init()
    node = rclpy.create_node("test_auth_graph")
    gust_pub = secure_publisher(node, GustEstimate, site.gust_topic, ESTIMATE_QOS)
    train_pub = secure_publisher(node, TrainApproach, APPROACH_TOPIC, TRAINS_QOS)
    verified: list[WheelUnloadingWarning] = []  # what a verifying console accepts
    delivered: list[WheelUnloadingWarning] = []  # everything DDS delivered, unverified
    secure_subscription(node, WheelUnloadingWarning, ALERT_TOPIC, verified.append, ALERT_QOS)
    node.create_subscription(WheelUnloadingWarning, ALERT_TOPIC, delivered.append, ALERT_QOS)
    diags = diagnostics_of(node)

    def gust(speed: float) -> GustEstimate:
        g = GustEstimate(site_id=site.site_id, gust_3s_mps=speed, spatial_average_mps=speed,
                         instantaneous_max_mps=speed,
                         beta_w_rad=math.pi / 2, window_s=3.0, samples_used=30, sensors_total=3, sensors_reporting=3,
                         quality=GustEstimate.QUALITY_OK)
        g.header.stamp = node.get_clock().now().to_msg()
        g.header.frame_id = site.site_id
        return g

    last_gust = [0.0]

    def spin(cond, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() - last_gust[0] > 0.25:  # the genuine wind keeps blowing
                last_gust[0] = time.monotonic()
                gust_pub.publish(gust(32.0))
            if cond():
                return True
        return cond()

    forger = None
    try:
        assert spin(lambda: gust_pub.get_subscription_count() >= 1 and train_pub.get_subscription_count() >= 1
                    and node.count_publishers(ALERT_TOPIC) >= 1, 40), "graph did not come up"
        calm = gust(3.0)
        gust_pub.publish(calm)  # a genuine calm estimate: the forger will replay its exact bytes later
        replay = tmp_path / "calm.cdr"
        replay.write_bytes(serialize_message(calm))
        t = TrainApproach(train_id="T1", vehicle_type="e233", site_id=site.site_id, speed_mps=100 / 3.6, eta_s=600.0,
                          direction=TrainApproach.DIRECTION_UP)
        t.header.stamp = node.get_clock().now().to_msg()
        train_pub.publish(t)

        def restricted() -> bool:
            w = [m for m in verified if m.train_id == "T1"]
            return bool(w) and w[-1].level >= WheelUnloadingWarning.RESTRICT and not w[-1].fail_safe

        assert spin(restricted, 30), [(m.level, m.reason) for m in verified]
        n_before = len(verified)

        forger_keys = generate_key_file(tmp_path / "forger-keys")
        out = tmp_path / "forger.json"
        env = dict(os.environ, FORGER_KEY_FILE=str(forger_keys.path))
        with out.open("w") as f:
            forger = subprocess.Popen([sys.executable, str(HERE / "auth_forger.py"), "field-test", "T1", str(replay),
                                       "5", "10"], stdout=f, env=env)
        assert spin(lambda: out.read_text().strip() != "" or forger.poll() is not None, 40), "forger did not finish"
        sent = json.loads(out.read_text())
        # a console that joins while the forger still offers its transient-local alerts
        watch = subprocess.Popen([sys.executable, "-m", "railwind_ros.cli", "watch", "--once", "--json",
                                  "--timeout", "4"], stdout=subprocess.PIPE, text=True)
        spin(lambda: watch.poll() is not None, 60)
        seen = {r["train_id"]: r for r in json.loads(watch.communicate(timeout=10)[0])["warnings"]}

        expect = {"railwind auth: trains": {f"{APPROACH_TOPIC} unsigned_count": 5},
                  "railwind auth: predictor": {f"{site.gust_topic} far_future_count": 5,
                                               f"{site.gust_topic} far_past_count": 5,
                                               f"{site.gust_topic} replayed_count": 5,
                                               f"{site.trains_topic} unsigned_count": 5},
                  "railwind auth: warning": {f"{site.trains_topic} unsigned_count": 5}}

        def counted() -> bool:
            return all(int(diags.get(n, {}).get(k, 0)) >= v for n, want in expect.items() for k, v in want.items())

        assert spin(counted, 10), {n: diags.get(n) for n in expect}
        spin(lambda: False, 1.5)
        alerts_counts = verifier_counts(node)[ALERT_TOPIC]
        assert launch.poll() is None, "a node died"
    finally:
        if forger is not None and forger.poll() is None:
            forger.kill()
        node.destroy_node()
        rclpy.try_shutdown()

    assert sent == {"alerts": 15, "gusts": 10, "passed": 10, "replayed": 5}
    # the forgeries did reach this process ...
    assert sum(m.reason == "FORGED" for m in delivered) == 15
    # ... and none was accepted: each rejected for its own reason, and counted
    assert not [m for m in verified if m.reason == "FORGED"]
    c = alerts_counts
    assert (c["unknown_key"], c["bad_mac"], c["unsigned"]) == (5, 5, 5), c
    # every node counted what it refused, exactly what was sent to it
    for name, want in expect.items():
        for key, n in want.items():
            assert int(diags[name][key]) == n, (name, key, diags[name])
    # no level lowered: T1 stays at RESTRICT or above in every warning after the forgeries, never cleared
    after = [m for m in verified[n_before:] if m.train_id == "T1"]
    assert after
    assert all(m.level >= WheelUnloadingWarning.RESTRICT and not m.cleared for m in after), [
        (m.level, m.reason) for m in after]
    assert seen["T1"]["level"] in ("RESTRICT", "STOP"), seen
    assert seen["T1"]["reason"] != "FORGED", seen


def test_a_flood_of_rejected_messages_is_counted_and_logged_once() -> None:
    """Rejection must stay cheap: counted, never passed on, one log line per 5 s (rclpy's own log
    throttling inspects the caller's source file on every call)."""
    import rclpy
    from railwind_msgs.msg import WheelUnloadingWarning

    from railwind_ros.nodes.common import ALERT_QOS
    from railwind_ros.nodes.secure import secure_subscription, verifier_counts

    class Log:
        lines: typing.ClassVar[list[str]] = []

        def warning(self, text: str) -> None:
            self.lines.append(text)

    rclpy.init()
    try:
        node = rclpy.create_node("test_auth_flood")
        node.get_logger = Log  # the subscription takes its logger when it is made
        passed: list[object] = []
        sub = secure_subscription(node, WheelUnloadingWarning, "/railwind/alerts", passed.append, ALERT_QOS)
        for k in range(2000):
            sub.callback(WheelUnloadingWarning(train_id=f"T{k}", reason="FORGED"))
        counts = verifier_counts(node)["/railwind/alerts"]
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    assert not passed
    assert counts["unsigned"] == 2000
    assert counts["accepted"] == 0
    assert len(Log.lines) == 1
    assert "unsigned" in Log.lines[0]


def test_the_wait_of_each_verified_message_is_kept_for_the_diagnostics() -> None:
    """How long a message waited between its DDS write and its handling (the source timestamp
    rclpy delivers): what a wayside process's predictor reports as ``input_delay_max_s``. A
    rejected message does not count; reading the value resets it."""
    import time

    import rclpy
    from railwind_msgs.msg import WheelUnloadingWarning

    from railwind_ros.nodes.common import ALERT_QOS
    from railwind_ros.nodes.secure import node_security, secure_subscription

    rclpy.init()
    try:
        node = rclpy.create_node("test_auth_wait")
        sec = node_security(node)
        passed: list[object] = []
        sub = secure_subscription(node, WheelUnloadingWarning, "/railwind/alerts", passed.append, ALERT_QOS)
        now = time.time_ns()
        forged = WheelUnloadingWarning(train_id="F1")
        sub.callback(forged, {"source_timestamp": now - 9_000_000_000})  # unsigned: refused, not timed
        assert sec.input_delay_max_s == 0.0
        for k, waited_s in enumerate((1.0, 3.0, 2.0)):
            m = WheelUnloadingWarning(train_id=f"T{k}")
            sec.signer.sign(m, "/railwind/alerts", time.time_ns() - int(waited_s * 1e9))  # signed as written
            sub.callback(m, {"source_timestamp": time.time_ns() - int(waited_s * 1e9)})
        assert len(passed) == 3
        assert 3.0 <= sec.take_input_delay_s() < 3.5
        assert sec.input_delay_max_s == 0.0
        node.destroy_node()
    finally:
        rclpy.try_shutdown()


def test_messages_published_from_many_threads_reach_dds_in_sequence_order() -> None:
    """Ingest publishes from one thread per UDP sensor. Signing and writing are one step, so the
    writes come in sequence order and no receiver refuses a genuine reading as ``replayed``: with a
    thread switch between the two (forced here by a sleep after signing), an unlocked publisher
    wrote them out of order (CI, 2026-12-22: 180 readings refused by the gust node in 25 s)."""
    import random
    import threading
    import time

    import rclpy
    from railwind_msgs.msg import AnemometerReading

    from railwind_ros.monitoring.security import Verifier
    from railwind_ros.nodes.common import READINGS_QOS
    from railwind_ros.nodes.secure import key_ring, secure_publisher

    topic = "/railwind/wind/readings"
    rclpy.init()
    try:
        node = rclpy.create_node("test_auth_threads")
        pub = secure_publisher(node, AnemometerReading, topic, READINGS_QOS)
        written: list[int] = []
        sign = pub._sign

        def slow_sign(*args: typing.Any) -> typing.Any:
            out = sign(*args)
            time.sleep(random.uniform(0.0, 0.002))  # the GIL may switch threads right here
            return out

        pub._sign = slow_sign
        pub._pub = type("Writer", (), {"publish": staticmethod(lambda m: written.append(m))})()

        def sensor(k: int) -> None:
            for j in range(40):
                pub.publish(AnemometerReading(sensor_id=f"a{k}", speed_mps=float(j)))

        threads = [threading.Thread(target=sensor, args=(k,)) for k in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    sequences = [m.auth.sequence for m in written]
    assert len(sequences) == 160 and sequences == sorted(sequences) and len(set(sequences)) == 160
    receiver = Verifier(key_ring())
    refused = [r for m in written if (r := receiver.check(m, topic, time.time_ns())) is not None]
    assert refused == []
