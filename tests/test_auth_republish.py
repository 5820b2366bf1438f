"""A recorded, validly signed alert published again, unchanged, into a live graph (issue 13: the
replay gap of transient-local topics).

A recording keeps every message's MAC, so anyone with a bag holds valid signatures. A console
started after the recording has no sequence of that source to compare with, and transient-local
topics accept signatures up to 1 h old (late joiners get old history by design), so before this
check a fresh ``railwind watch`` showed a train that had passed ten minutes earlier. The DDS
source timestamp tells the two apart: genuine history keeps the time it was first written; a
recording published again is written now, long after its sequence (the signer's wall clock).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from typing import Any

import pytest

pytestmark = pytest.mark.ros

RECORDED_AGO_S = 600.0  # inside the 1-h late-joiner bound: the age check alone lets it through


def _alert(node: Any, train_id: str, stamp_ns: int) -> Any:
    from railwind_msgs.msg import WheelUnloadingWarning

    m = WheelUnloadingWarning(site_id="field-test", train_id=train_id, level=WheelUnloadingWarning.RESTRICT,
                              predicted_ratio=1.1, limit_ratio=0.9, recommended_speed_limit_mps=15.0,
                              reason="gust 32.0 m/s", policy="railwind", train_speed_mps=100 / 3.6)
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    m.header.frame_id = "field-test"
    return m


def test_a_recorded_alert_published_again_is_refused_while_genuine_history_is_accepted(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import rclpy
    from railwind_msgs.msg import WheelUnloadingWarning

    from railwind_ros.monitoring import security
    from railwind_ros.nodes.common import ALERT_QOS
    from railwind_ros.nodes.secure import key_ring, secure_subscription, verifier_counts
    from railwind_ros.nodes.warning import ALERT_TOPIC

    signer = security.Signer(key_ring(), "/warning@wayside")  # the warning node's identity
    rclpy.init()
    node = rclpy.create_node("test_auth_republish")
    # a plain, unsigning rclpy publisher: what anyone on the host can make
    pub = node.create_publisher(WheelUnloadingWarning, ALERT_TOPIC, ALERT_QOS)
    try:
        # genuine history: signed and written now, read by a console that starts 6 s later
        now = time.time_ns()
        pub.publish(signer.sign(_alert(node, "HISTORY", now), ALERT_TOPIC, now))
        time.sleep(security.REPUBLISH_MAX_S + 1.0)

        # the recording: signed ten minutes ago (sequence and signed_at then) by the warning node of
        # an earlier run (its own source id: otherwise the live node's newer sequences could refuse
        # it as replayed, depending on which writer's history arrives first), published now
        then = time.time_ns() - int(RECORDED_AGO_S * 1e9)
        monkeypatch.setattr(security.time, "time_ns", lambda: then)
        recorded = security.Signer(key_ring(), "/warning@earlier-run").sign(_alert(node, "GHOST", then), ALERT_TOPIC,
                                                                         then)
        monkeypatch.undo()
        assert time.time_ns() - recorded.auth.sequence > RECORDED_AGO_S * 1e9 * 0.99
        pub.publish(recorded)

        # 1. a verifier that does not read write times takes the recording: it is validly signed
        #    and young enough for a transient-local topic (the gap as it was)
        old_style: list[Any] = []
        new_style: list[Any] = []
        node_b = rclpy.create_node("test_auth_republish_b")  # its own verifier state
        secure_subscription(node_b, WheelUnloadingWarning, ALERT_TOPIC, old_style.append, ALERT_QOS,
                            write_times=False)
        secure_subscription(node, WheelUnloadingWarning, ALERT_TOPIC, new_style.append, ALERT_QOS)
        end = time.monotonic() + 15
        while time.monotonic() < end and (len(old_style) < 2 or len(new_style) < 1
                                          or sum(verifier_counts(node)[ALERT_TOPIC].values()) < 2):
            rclpy.spin_once(node, timeout_sec=0.05)
            rclpy.spin_once(node_b, timeout_sec=0.05)
        assert sorted(m.train_id for m in old_style) == ["GHOST", "HISTORY"]
        # 2. one that reads them refuses the recording, counted as republished, and keeps the history
        assert [m.train_id for m in new_style] == ["HISTORY"]
        c = verifier_counts(node)[ALERT_TOPIC]
        assert (c["accepted"], c[security.REPUBLISHED]) == (1, 1), c
        node_b.destroy_node()

        # 3. the operator console, started fresh: the history is shown, the ghost is not
        watch = subprocess.run([sys.executable, "-m", "railwind_ros.cli", "watch", "--once", "--json",
                                "--timeout", "4"], capture_output=True, text=True, timeout=90)
        snap = json.loads(watch.stdout)
        seen = {r["train_id"] for r in snap["warnings"]}
        assert "HISTORY" in seen, (seen, watch.stderr[-2000:])
        assert "GHOST" not in seen, seen
        assert "republished" in watch.stderr, watch.stderr[-2000:]
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def test_the_nodes_refuse_a_recorded_train_report_published_again(monkeypatch: pytest.MonkeyPatch,
                                                                  diagnostics_of: Any, decision_graph: Any) -> None:
    """The same attack on the nodes, which spin the EventsExecutor: a train report signed ten
    minutes ago by the trains node of an earlier run, for a train still to come, published again on
    ``/<site>/trains``. The predictor and the warning node refuse it (counted as republished on
    their auth diagnostics) and no alert names the train, while a report signed now, sent the same
    way, is warned for (so the path itself works)."""
    import math

    import rclpy
    from railwind_msgs.msg import GustEstimate, TrainApproach, WheelUnloadingWarning

    from railwind_ros.monitoring import security
    from railwind_ros.monitoring.site import load_site
    from railwind_ros.nodes.common import ALERT_QOS, ESTIMATE_QOS
    from railwind_ros.nodes.secure import key_ring, secure_publisher
    from railwind_ros.nodes.trains import TRAINS_QOS
    from railwind_ros.nodes.warning import ALERT_TOPIC

    site = load_site("field-test")
    launch = decision_graph("field-test")
    rclpy.init()
    node = rclpy.create_node("test_auth_republish_nodes")
    gust_pub = secure_publisher(node, GustEstimate, site.gust_topic, ESTIMATE_QOS)
    plain = node.create_publisher(TrainApproach, site.trains_topic, TRAINS_QOS)  # anyone's publisher
    alerts: list[WheelUnloadingWarning] = []
    node.create_subscription(WheelUnloadingWarning, ALERT_TOPIC, alerts.append, ALERT_QOS)
    diags = diagnostics_of(node)
    last_gust = [0.0]

    def spin(cond: Any, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() - last_gust[0] > 0.25:  # a storm: every train is warned for
                last_gust[0] = time.monotonic()
                g = GustEstimate(site_id=site.site_id, gust_3s_mps=32.0, spatial_average_mps=32.0,
                                 instantaneous_max_mps=32.0, beta_w_rad=math.pi / 2, window_s=3.0, samples_used=30,
                                 sensors_total=3, sensors_reporting=3, quality=GustEstimate.QUALITY_OK)
                g.header.stamp = node.get_clock().now().to_msg()
                g.header.frame_id = site.site_id
                gust_pub.publish(g)
            if cond():
                return True
        return cond()

    def report(train_id: str, signed_ns: int) -> TrainApproach:
        t = TrainApproach(train_id=train_id, vehicle_type="e233", site_id=site.site_id, speed_mps=100 / 3.6,
                          eta_s=RECORDED_AGO_S + 300.0 if train_id == "GHOST" else 300.0,
                          direction=TrainApproach.DIRECTION_UP)
        t.header.stamp.sec, t.header.stamp.nanosec = divmod(signed_ns, 1_000_000_000)
        t.header.frame_id = site.site_id
        return t

    def republished(name: str) -> int:
        return int(diags.get(name, {}).get(f"{site.trains_topic} republished_count", 0))

    try:
        assert spin(lambda: plain.get_subscription_count() >= 2 and gust_pub.get_subscription_count() >= 1
                    and node.count_publishers(ALERT_TOPIC) >= 1, 40), "graph did not come up"
        then = time.time_ns() - int(RECORDED_AGO_S * 1e9)
        monkeypatch.setattr(security.time, "time_ns", lambda: then)
        recorded = security.Signer(key_ring(), "/trains@earlier-run").sign(report("GHOST", then), site.trains_topic,
                                                                            then)
        monkeypatch.undo()
        plain.publish(recorded)
        now = time.time_ns()
        plain.publish(security.Signer(key_ring(), "/trains@this-run").sign(report("FRESH", now), site.trains_topic,
                                                                            now))
        assert spin(lambda: any(m.train_id == "FRESH" and m.level >= WheelUnloadingWarning.RESTRICT for m in alerts)
                    and republished("railwind auth: predictor") >= 1 and republished("railwind auth: warning") >= 1,
                    40), ({n: diags.get(n) for n in ("railwind auth: predictor", "railwind auth: warning")},
                          [(m.train_id, m.level) for m in alerts])
        spin(lambda: False, 2.0)
        assert launch.poll() is None, "a node died"
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    assert republished("railwind auth: predictor") == 1 and republished("railwind auth: warning") == 1
    assert not [m for m in alerts if m.train_id == "GHOST"]
