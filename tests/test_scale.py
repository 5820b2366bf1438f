"""The nodes' executor loop and loss accounting (issue 14), in real processes over real DDS.

- A node spins on the EventsExecutor (or, with ``RAILWIND_EXECUTOR=single``, the default executor)
  and stops cleanly, exit status 0, on SIGTERM and on SIGINT, well within the 5-s forced-exit guard.
- Readings a writer had to overwrite before the gust node took them are counted on
  ``/diagnostics``: received + lost = sent, exactly.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.ros


def _spin_until(node: object, cond: object, timeout: float) -> bool:
    import rclpy

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
        if cond():
            return True
    return False


@pytest.fixture
def ros_node():
    import rclpy

    rclpy.init()
    node = rclpy.create_node(f"test_scale_{os.getpid()}")
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _gust(env: dict[str, str] | None = None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "railwind_ros.nodes.gust", "--ros-args", "-p",
                             "site_files:=[field-test]", "--log-level", "warn"],
                            env=env or dict(os.environ), stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize(("executor", "sig"), [("events", signal.SIGTERM), ("events", signal.SIGINT),
                                               ("single", signal.SIGTERM)])
def test_node_stops_cleanly_on_a_signal(ros_node, executor: str, sig: int) -> None:
    env = dict(os.environ, RAILWIND_EXECUTOR=executor)
    p = _gust(env)
    try:
        assert _spin_until(ros_node, lambda: ros_node.count_publishers("/field_test/wind/gust") >= 1, 30), \
            "gust node did not come up"
        time.sleep(0.5)  # a few spins
        t0 = time.monotonic()
        p.send_signal(sig)
        rc = p.wait(timeout=10)
        took = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
    err = p.stderr.read()
    assert rc == 0, err
    assert "shutdown took over" not in err, err  # stopped by itself, not by the forced-exit guard
    assert took < 4.0, f"{took:.1f} s to stop"


def test_bad_executor_name_is_a_clear_error(ros_node) -> None:
    p = _gust(dict(os.environ, RAILWIND_EXECUTOR="turbo"))
    rc = p.wait(timeout=30)
    err = p.stderr.read()
    assert rc == 2
    assert "RAILWIND_EXECUTOR='turbo'" in err


def test_readings_overwritten_before_gust_took_them_are_counted(ros_node) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from railwind_msgs.msg import AnemometerReading
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from railwind_ros.monitoring.site import READINGS_TOPIC

    diag: dict[str, dict[str, str]] = {}

    def on_diag(a: DiagnosticArray) -> None:
        for st in a.status:
            diag[st.name] = {kv.key: kv.value for kv in st.values}

    ros_node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 50)
    # a writer with a short history, so a stalled reader loses readings
    from railwind_ros.nodes.secure import secure_publisher

    pub = secure_publisher(ros_node, AnemometerReading, READINGS_TOPIC,
                           QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                                               reliability=ReliabilityPolicy.RELIABLE))
    p = _gust()
    n = 3000
    try:
        assert _spin_until(
            ros_node, lambda: pub.get_subscription_count() >= 1 and "railwind gust: transport" in diag, 30
        )
        os.kill(p.pid, signal.SIGSTOP)  # the gust node stalls: it acknowledges nothing
        try:
            for k in range(n):
                m = AnemometerReading(site_id="field_test", sensor_id=f"a{1 + k % 3}", speed_mps=10.0, height_m=5.0,
                                      direction_from_north_cw_rad=0.0)
                t = 1000.0 + (k // 3) * 0.5
                m.header.stamp.sec, m.header.stamp.nanosec = int(t), round((t - int(t)) * 1e9)
                pub.publish(m)
            time.sleep(1.0)
        finally:
            os.kill(p.pid, signal.SIGCONT)

        def accounted() -> bool:
            got = int(diag.get("railwind gust: readings", {}).get("received_count", 0))
            lost = int(diag.get("railwind gust: transport", {}).get("lost_total", 0))
            return got + lost == n

        assert _spin_until(ros_node, accounted, 30), (
            diag.get("railwind gust: readings"),
            diag.get("railwind gust: transport"),
        )
        lost = int(diag["railwind gust: transport"]["lost_total"])
        assert lost > 0  # the stall really lost readings, and they were all counted
        assert int(diag["railwind gust: transport"][f"lost {READINGS_TOPIC}"]) == lost
    finally:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


def test_wayside_process_gives_the_offline_gusts_and_still_publishes_the_readings(ros_node, repo_root) -> None:
    """Ingest, gust and predictor in one process (nodes/wayside.py): every estimate equals Eqs.
    (B1)-(B2) computed offline from the bag, the readings and gust topics still carry every accepted
    reading and every estimate to a subscriber (the README's topic contract), and the predictor in
    it publishes the site's predictions."""
    import numpy as np
    import rclpy
    from railwind_msgs.msg import AnemometerReading, GustEstimate
    from test_skeleton_replay import _bag_samples

    from railwind_ros.monitoring.site import READINGS_TOPIC, load_site
    from railwind_ros.nodes.common import ESTIMATE_QOS, LOSSLESS_SUB_QOS, stamp_to_s
    from railwind_ros.physics.anemometer import gust_3s, spatial_average

    bag = repo_root / "bags" / "field-test-skeleton"
    site = load_site("field-test")
    got: list[GustEstimate] = []
    readings: list[AnemometerReading] = []
    ros_node.create_subscription(GustEstimate, site.gust_topic,
                                 lambda m: got.append(m) if m.quality != GustEstimate.QUALITY_INVALID else None,
                                 ESTIMATE_QOS)
    ros_node.create_subscription(AnemometerReading, READINGS_TOPIC, readings.append, LOSSLESS_SUB_QOS)
    proc = subprocess.Popen([sys.executable, "-m", "railwind_ros.nodes.wayside", "--ros-args", "-p",
                             "site_files:=[field-test]", "-p", "udp:=false", "--log-level", "warn"])
    try:
        assert _spin_until(ros_node, lambda: ros_node.count_publishers(site.gust_topic) == 1
                           and ros_node.count_subscribers(site.raw_topic) == 1
                           and ros_node.count_publishers(READINGS_TOPIC) == 1
                           and ros_node.count_publishers(site.predictions_topic) == 1
                           and ros_node.count_subscribers(site.trains_topic) == 1, 30), \
        "wayside process did not come up"
        time.sleep(1.5)  # the hand-over looks for readings subscribers once a second
        player = subprocess.Popen([sys.executable, "-m", "railwind_ros.cli", "bag", "play", str(bag),
                                   "--rate", "60", "--wait-for-subscribers", "20", "--quiet"])
        deadline = time.monotonic() + 120
        while (player.poll() is None or len(got) < 600 or len(readings) < 1800) and time.monotonic() < deadline:
            rclpy.spin_once(ros_node, timeout_sec=0.05)
        assert player.wait(timeout=5) == 0
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
    assert proc.returncode == 0
    samples = _bag_samples(bag, site)
    t_ref, v_ref = samples[site.reference_sensor]
    k = site.correction.height_factor
    assert len(got) == t_ref.size == 600
    np.testing.assert_allclose([stamp_to_s(m.header.stamp) for m in got], t_ref, atol=1e-6)
    # Eq. (B2) on the reference anemometer, never below the site's 2-out-of-N vote (physics/site_gust.py)
    each = np.array([k * gust_3s(samples[a][0], samples[a][1]) for a in site.sensor_ids])
    expected_gust = np.maximum(k * gust_3s(t_ref, v_ref), np.sort(each, axis=0)[-2])
    np.testing.assert_allclose([m.gust_3s_mps for m in got], expected_gust, atol=1e-9)
    np.testing.assert_allclose(
        [m.spatial_average_mps for m in got],
        k * spatial_average(np.vstack([samples[a][1] for a in site.sensor_ids]), axis=0),
        atol=1e-9,
    )
    assert len(readings) == 1800  # every reading of the bag (all valid) on the readings topic too
