"""Shared test set-up: ROS environment isolation and markers.

Every test session gets its own ROS_DOMAIN_ID (so parallel runs on one machine don't hear each
other), discovery limited to localhost, and ROS logs under build/ instead of ~/.ros.
"""

from __future__ import annotations

import os
import random
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

os.environ.setdefault("ROS_LOG_DIR", str(ROOT / "build" / "ros-log"))
os.environ.setdefault("RAILWIND_CACHE_DIR", str(ROOT / "build" / "cache"))  # aero pieces (physics/aero.py)
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
if "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(random.Random(os.getpid()).randint(10, 200))
if "RAILWIND_KEY_FILE" not in os.environ:  # nodes sign and verify: one temporary key for the session and its children
    import tempfile

    from railwind_ros.monitoring.security import generate_key_file

    _keys = Path(tempfile.mkdtemp(prefix="railwind-test-keys-")) / "keys"
    generate_key_file(_keys)
    os.environ["RAILWIND_KEY_FILE"] = str(_keys)
from railwind_ros import dds  # noqa: E402

dds.apply()  # this process and the nodes tests start: loopback-only DDS, as railwind launch and every node


def _have_ros() -> bool:
    try:
        import rclpy  # noqa: F401
        from railwind_msgs.msg import GustEstimate  # noqa: F401
    except ImportError:
        return False
    return True


HAVE_ROS = _have_ros()


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if HAVE_ROS:
        return
    skip = pytest.mark.skip(reason="rclpy / railwind_msgs not installed (run `make test`)")
    for item in items:
        if "ros" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


@pytest.fixture(autouse=True)
def _state_dir(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Every test gets its own state folder (the warning node's journal), so no test inherits the
    warnings in force or the cleared trains of another."""
    d = tmp_path_factory.mktemp("state")
    monkeypatch.setenv("RAILWIND_STATE_DIR", str(d))
    return d


@pytest.fixture
def spin_node():
    """``spin_node(node, cond, timeout_s)``: spin ``node`` until ``cond()`` holds (True) or the time is
    up (``cond()`` once more), for the tests that drive a live graph from an rclpy node."""
    import time

    def spin(node, cond, timeout_s: float) -> bool:
        import rclpy

        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
            if cond():
                return True
        return cond()

    return spin


@pytest.fixture
def diagnostics_of():
    """``diagnostics_of(node)``: a dict that ``node``'s subscription to ``/diagnostics`` keeps at the
    latest key/values of every status name (``{name: {key: value}}``)."""

    def collect(node) -> dict[str, dict[str, str]]:
        from diagnostic_msgs.msg import DiagnosticArray

        latest: dict[str, dict[str, str]] = {}

        def on_diag(arr: DiagnosticArray) -> None:
            for s in arr.status:
                latest[s.name] = {kv.key: kv.value for kv in s.values}

        node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 50)
        return latest

    return collect


@pytest.fixture
def decision_graph():
    """``decision_graph(site)``: ``railwind launch`` of the site's trains, predictor and warning
    nodes (no ingest, no gust: the test publishes the estimates), as a ``Popen``; stopped with
    Ctrl-C at the end of the test if it still runs."""
    import signal
    import subprocess
    import sys

    procs: list[subprocess.Popen] = []

    def start(site: str = "field-test") -> subprocess.Popen:
        p = subprocess.Popen([sys.executable, "-m", "railwind_ros.cli", "launch", "--site", site,
                              "--without", "ingest", "--without", "gust", "--log-level", "error"])
        procs.append(p)
        return p

    yield start
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            p.wait(timeout=30)
