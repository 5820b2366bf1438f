"""Signed publishers and verifying subscriptions for rclpy nodes (the shell of :mod:`railwind_ros.monitoring.security`).

``secure_publisher(node, T, topic, qos)`` is ``node.create_publisher`` whose ``publish`` signs
each message first (source id = the node's name and host, sequence per topic, ``signed_at`` = the
node's clock, which follows ``/clock`` under sim time). ``secure_subscription(node, T, topic,
callback, qos)`` is ``node.create_subscription`` whose callback sees only messages that verify:
an unsigned, forged, replayed, far-future or far-past message is dropped, counted by reason, and
logged (throttled). The counts of every node are on ``/diagnostics`` as ``railwind auth: <node>``.

The key ring is read once per process from :func:`railwind_ros.monitoring.security.default_key_file`
(``$RAILWIND_KEY_FILE``); a missing or open key file stops the node at start-up with one line.

Age bounds: 30 s in the past, 5 s in the future, against the receiver's clock; transient-local
subscriptions (a late joiner gets history that may be old by design) accept up to 1 h. A message
written to DDS more than 5 s after it was signed (a recording published again: its DDS source
timestamp, which transient-local history keeps from the first write, is long after the signature's
wall-clock sequence) is refused whatever its age. Under sim
time the bounds are scaled by the rate the receiver's clock runs at (a replay at 100x runs 100 sim
seconds per wall second), and while the sim clock has not started (reads 0) the age is not checked.
"""

from __future__ import annotations

import functools
import inspect
import socket
import threading
import time
from typing import TYPE_CHECKING, Any

from railwind_ros.monitoring import security

if TYPE_CHECKING:
    from collections.abc import Callable

    from rclpy.node import Node
    from rclpy.qos import QoSProfile

    from railwind_ros.nodes.common import DiagnosticsPublisher

#: Far-past bound of transient-local subscriptions [s] (trains still approaching, current alerts).
LATE_JOINER_MAX_AGE_S = 3600.0


@functools.cache
def key_ring() -> security.KeyRing:
    """The process's key ring (read once)."""
    return security.load_keys()


class NodeSecurity:
    """One node's signer, verifier, clock-rate estimate and auth diagnostics."""

    def __init__(self, node: Node) -> None:
        self.node = node
        keys = key_ring()
        self.source_id = f"{node.get_fully_qualified_name()}@{socket.gethostname()}"
        self.signer = security.Signer(keys, self.source_id)
        self.verifiers: dict[str, security.Verifier] = {}
        self._clock = node.get_clock()
        self._anchor: tuple[int, int] | None = None  # (monotonic ns, ROS ns)
        self._rate = 1.0
        self._rated = False
        self._lock = threading.Lock()
        self._diag: DiagnosticsPublisher | None = None
        from railwind_ros.nodes.diagnostics import WindowRates

        self._rates = WindowRates(10.0)
        #: the longest a verified message of any of this node's subscriptions waited from its DDS
        #: write to its handling [s] (writer's wall clock against this host's: one clock on one host;
        #: transient-local history counts its age), since :meth:`take_input_delay_s`
        self.input_delay_max_s = 0.0
        self._publish_locks: dict[str, threading.Lock] = {}

    def publish_lock(self, topic: str) -> threading.Lock:
        """The lock every :class:`SecurePublisher` of this node on ``topic`` holds from signing to
        writing, so that the sequences reach DDS in the order they were given (ingest publishes
        from one thread per UDP sensor; without it a receiver saw later-signed readings first and
        refused the earlier ones as ``replayed``: readings lost)."""
        with self._lock:
            lock = self._publish_locks.get(topic)
            if lock is None:
                lock = self._publish_locks[topic] = threading.Lock()
            return lock

    def take_input_delay_s(self) -> float:
        """:attr:`input_delay_max_s`, then reset it (once per diagnostics report)."""
        d, self.input_delay_max_s = self.input_delay_max_s, 0.0
        return d

    def start_diagnostics(self) -> None:
        if self._diag is None:
            from railwind_ros.nodes.common import DiagnosticsPublisher

            self._diag = DiagnosticsPublisher(self.node, self._diagnostics)

    def now_ns(self) -> int:
        return self._clock.now().nanoseconds

    def receiver_time(self) -> tuple[int | None, float]:
        """(clock now [ns] or None while a sim clock has not started, clock rate vs wall)."""
        now = self._clock.now().nanoseconds
        if not getattr(self._clock, "ros_time_is_active", False):
            return now, 1.0
        if now == 0:
            return None, 1.0
        mono = time.monotonic_ns()
        with self._lock:
            if self._anchor is None or now < self._anchor[1]:
                self._anchor = (mono, now)  # first reading, or the replay clock jumped back (loop)
            elif mono - self._anchor[0] >= (2_000_000_000 if self._rated else 250_000_000):
                self._rate = (now - self._anchor[1]) / (mono - self._anchor[0])
                self._anchor = (mono, now)
                self._rated = True  # first estimate after 0.25 s, then every 2 s
            return now, max(1.0, self._rate)

    def _diagnostics(self) -> list[object]:
        """``railwind auth: <node>`` after the diagnostics conventions (nodes/diagnostics.py): WARN
        while messages are being rejected (rate over the last 10 s), totals as ``_count`` values."""
        from railwind_ros.nodes.diagnostics import OK, WARN, status

        values: dict[str, Any] = {"signed_count": self.signer.signed}
        rejecting: dict[str, float] = {}
        for topic, v in sorted(self.verifiers.items()):
            c = v.counts()
            for k, n in c.items():
                if k == "accepted" or n:
                    values[f"{topic} {k}_count"] = n
            rates = self._rates.update(topic, c)
            bad = sum(r for k, r in rates.items() if k != "accepted")
            values[f"{topic} rejected_per_s"] = bad
            if bad > 0:
                rejecting[topic] = bad
        msg = (f"{self.signer.signed} signed; rejecting " + ", ".join(f"{t} {r:.3g}/s" for t, r in rejecting.items())
               if rejecting else f"{self.signer.signed} signed; no message rejected in the last 10 s")
        return [
            status(f"railwind auth: {self.node.get_name()}", self.source_id, WARN if rejecting else OK, msg, values)
        ]


_lock = threading.Lock()


def node_security(node: Node) -> NodeSecurity:
    """The :class:`NodeSecurity` of ``node`` (made at first use)."""
    sec = getattr(node, "_railwind_security", None)
    if sec is None:
        with _lock:
            sec = getattr(node, "_railwind_security", None)
            if sec is None:
                sec = NodeSecurity(node)
                node._railwind_security = sec  # type: ignore[attr-defined]  # one per node, kept on it
                sec.start_diagnostics()
    return sec


class SecurePublisher:
    """A publisher that signs every message before publishing it (other attributes: the rclpy
    publisher's)."""

    def __init__(self, node: Node, msg_type: Any, topic: str, qos: QoSProfile | int, **kw: Any) -> None:
        self._sec = node_security(node)
        self._pub = node.create_publisher(msg_type, topic, qos, **kw)
        self.topic = self._pub.topic_name
        self._typename = security.typename_of(msg_type())
        security.prepare(self._typename, self.topic)  # at start-up, not on the first message
        self._sign = self._sec.signer.sign
        self._now = self._sec.now_ns
        self._order = self._sec.publish_lock(self.topic)

    def publish(self, msg: Any) -> None:
        """Sign and write ``msg`` as one step (:meth:`NodeSecurity.publish_lock`): safe from any thread."""
        with self._order:
            self._sign(msg, self.topic, self._now(), self._typename)
            self._pub.publish(msg)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._pub, name)


def secure_publisher(node: Node, msg_type: Any, topic: str, qos: QoSProfile | int, **kw: Any) -> SecurePublisher:
    """``node.create_publisher`` that signs (see the module docstring)."""
    return SecurePublisher(node, msg_type, topic, qos, **kw)


def secure_subscription(node: Node, msg_type: Any, topic: str, callback: Callable[[Any], None],
                        qos: QoSProfile | int, *, max_age_s: float | None = None,
                        write_times: bool = True, **kw: Any) -> Any:
    """``node.create_subscription`` that passes on only messages that verify (module docstring).

    ``write_times``: also refuse a recording published again (:data:`security.REPUBLISHED`), from
    the DDS source timestamp rclpy delivers with each sample (``False``: the check without it, for
    tests that show what it adds).
    """
    from rclpy.qos import DurabilityPolicy

    sec = node_security(node)
    resolved = node.resolve_topic_name(topic)
    late = getattr(qos, "durability", None) == DurabilityPolicy.TRANSIENT_LOCAL
    age = max_age_s if max_age_s is not None else (LATE_JOINER_MAX_AGE_S if late else 30.0)
    verifier = sec.verifiers.get(resolved)
    if verifier is None:
        verifier = sec.verifiers[resolved] = security.Verifier(key_ring(), max_age_s=age)
    typename = security.typename_of(msg_type())
    security.prepare(typename, resolved)  # at start-up, not on the first message
    log = node.get_logger()
    check, receiver_time = verifier.check, sec.receiver_time
    next_log = [0.0]  # throttled here: rclpy's own throttling inspects the caller's frame on every call

    def on_message(msg: Any, written_ns: int | None = None) -> None:
        now, rate = receiver_time()
        reason = check(msg, resolved, now, scale=rate, typename=typename, written_ns=written_ns)
        if reason is None:
            if written_ns is not None:
                waited = (time.time_ns() - written_ns) * 1e-9
                if waited > sec.input_delay_max_s:
                    sec.input_delay_max_s = waited
            callback(msg)
            return
        t = time.monotonic()
        if t >= next_log[0]:
            next_log[0] = t + 5.0
            log.warning(f"{resolved}: rejected a message ({reason}) claiming source {msg.auth.source_id!r}; "
                        f"rejected so far: {dict(verifier.rejected)}")

    if not write_times:
        return node.create_subscription(msg_type, topic, on_message, qos, **kw)
    return node.create_subscription(msg_type, topic, _with_message_info(on_message), qos, **kw)


def _with_message_info(on_message: Callable[[Any, int | None], None]) -> Callable[..., None]:
    """A subscription callback that rclpy hands its message info (the DDS source timestamp).

    rclpy passes the info to a callback that takes two arguments. Its executors then call it
    differently: the SingleThreadedExecutor as ``cb(msg, info)``, the EventsExecutor of these
    wheels as ``cb((msg, info))`` (one tuple: a plain two-argument function fails there, measured),
    so this callback takes both forms (and the message alone, without the check), and declares two
    arguments for rclpy's signature test.
    """

    def on_sample(*args: Any) -> None:
        if len(args) == 2:
            msg, info = args
        elif isinstance(args[0], tuple) and len(args[0]) == 2:
            msg, info = args[0]
        else:  # called with the message alone (a caller outside rclpy): no write time to check
            msg, info = args[0], None
        written = info.get("source_timestamp") if isinstance(info, dict) else None
        on_message(msg, written if isinstance(written, int) and written > 0 else None)

    p = inspect.Parameter
    on_sample.__signature__ = inspect.Signature(  # type: ignore[attr-defined]  # read by rclpy's callback-type test
        [p("msg", p.POSITIONAL_ONLY), p("info", p.POSITIONAL_ONLY)])
    return on_sample


def verifier_counts(node: Node) -> dict[str, dict[str, int]]:
    """Accepted and rejected counts per subscribed topic of ``node`` (tests, diagnostics)."""
    return {t: v.counts() for t, v in node_security(node).verifiers.items()}
