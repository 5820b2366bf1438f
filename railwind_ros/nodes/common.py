"""What every railwind node shares: time conversion, QoS profiles, and a standard main()."""

from __future__ import annotations

import gc
import sys
import threading
from typing import TYPE_CHECKING, Any, cast

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from railwind_ros.monitoring.stamps import split_ns, stamp_ns

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from builtin_interfaces.msg import Time
    from rclpy.node import Node

#: Anemometer readings, as *published* (sensor drivers, ``bag play``, ingest): reliable, keep last
#: 10 000. railwind never drops a wind sample on purpose (a lost strong-wind sample could lower a
#: warning); the writer's history is the margin a slow reader can fall behind before the oldest
#: unacknowledged sample is overwritten: 3.3 s of 100 sites x 3 anemometers x 10 Hz (3 000/s),
#: 8 s of the field-test bag replayed at 200x (1 200/s). A KEEP_LAST writer never blocks, so a dead
#: or stalled reader cannot stall ingest (a KEEP_ALL writer blocks 100 ms per sample once its
#: history is full, measured).
READINGS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10_000, reliability=ReliabilityPolicy.RELIABLE)
#: Anemometer readings, as *subscribed* by ingest and gust: reliable, KEEP_ALL. A keep-last reader
#: that falls behind overwrites its oldest samples silently (measured: 17 000 of 20 000 gone, 4 600
#: reported); a keep-all reader never drops what it has received, so the only loss left is the
#: writer overwriting samples the reader had not acknowledged, which DDS reports to the reader as
#: "message lost", and :class:`DiagnosticsPublisher` counts on ``/diagnostics`` (measured exact:
#: 14 048 reported lost + 5 952 received = 20 000 sent).
READINGS_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE)
#: Any reader that must see every message of a volatile topic (a summary, a test): reliable, keep-all.
LOSSLESS_SUB_QOS = READINGS_SUB_QOS
#: Gust estimates and predictions: reliable, keep last 500 (250 s of one site's 2 estimates/s).
ESTIMATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=500, reliability=ReliabilityPolicy.RELIABLE)
#: Operator alerts: reliable + transient-local, so a late-joining console gets the current state.
ALERT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def stamp_to_s(stamp: Time) -> float:
    """ROS time stamp -> float seconds (``sec`` read unsigned: correct past 2038, railwind_ros.monitoring.stamps)."""
    return stamp_ns(stamp.sec, stamp.nanosec) * 1e-9


def s_to_stamp(t_s: float, out: Time) -> Time:
    """Float seconds -> ROS time stamp (written into ``out``, which is returned); 1970-2106."""
    out.sec, out.nanosec = split_ns(round(t_s * 1e9))
    return out


def run_node(factory: Callable[[], Node | Sequence[Node]], args: Sequence[str] | None = None) -> int:
    """Initialise rclpy, spin the node (or the nodes) made by ``factory``, shut down cleanly on
    Ctrl-C/SIGTERM.

    The node is spun by :func:`spin_until_stopped` on the executor :func:`make_executor` picks (the
    EventsExecutor unless ``RAILWIND_EXECUTOR=single``).
    """
    import rclpy
    from rclpy.exceptions import (
        InvalidParameterTypeException,
        InvalidParameterValueException,
        ParameterException,
    )
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    from railwind_ros import dds
    from railwind_ros.errors import RailwindError

    dds.apply()  # loopback-only DDS unless RAILWIND_NETWORK=open
    from railwind_ros.nodes.clock import guard_sim_clock

    guard_sim_clock()  # a negative /clock would end a use_sim_time node inside rclpy
    # Our own SIGINT/SIGTERM handling (below): rclpy's would not stop an EventsExecutor.
    rclpy.init(args=list(args) if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    restore = _install_stop_signals(stop)
    nodes: list[Node] = []
    executor = None
    try:
        made = factory()
        nodes = list(made) if isinstance(made, (list, tuple)) else [cast("Node", made)]
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        # What start-up made (modules, tables, about 62,000 objects in a wayside process) is kept for
        # good: out of the cyclic collector's reach, a full collection takes ~0 ms instead of 29-31 ms
        # (measured), an executor stall a message would wait out
        gc.collect()
        gc.freeze()
        spin_until_stopped(executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RailwindError as exc:
        print(f"[railwind] error: {exc}", file=sys.stderr)
        return 2
    except (ParameterException, InvalidParameterTypeException, InvalidParameterValueException) as exc:
        print(f"[railwind] error: bad parameter: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        # rclpy can raise from a take in flight while Ctrl-C/SIGTERM shuts the context down:
        # that is a normal shutdown; anything while the context is still up is a real error.
        if rclpy.ok() and not stop.is_set():
            raise
        print(f"[railwind] shutdown: {type(exc).__name__} in flight ignored", file=sys.stderr)
    finally:
        # Tearing down a DDS participant can hang now and then; a node asked to stop must stop.
        guard = threading.Timer(SHUTDOWN_TIMEOUT_S, _forced_exit)
        guard.daemon = True
        guard.start()
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        for node in nodes:
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
        guard.cancel()
        restore()
    return 0


#: Executor the nodes spin on: ``events`` (rclpy.experimental.EventsExecutor, through a
#: ``spin_once`` loop: its ``spin()`` delivers nothing in these wheels, ../shared/ROS2_ON_PIP.md) or
#: ``single`` (rclpy's SingleThreadedExecutor). Environment variable ``RAILWIND_EXECUTOR``.
EXECUTOR_ENV = "RAILWIND_EXECUTOR"
#: Longest one ``spin_once`` waits, so a stop request is seen within this time [s].
SPIN_SLICE_S = 0.1


def make_executor(kind: str | None = None) -> Any:
    """The executor of ``kind`` (default: ``$RAILWIND_EXECUTOR``, else ``events``); the
    SingleThreadedExecutor when the EventsExecutor is not in this rclpy."""
    import os

    from rclpy.executors import SingleThreadedExecutor

    kind = (kind or os.environ.get(EXECUTOR_ENV) or "events").strip().lower()
    if kind not in ("events", "single"):
        from railwind_ros.errors import RailwindError

        raise RailwindError(f"{EXECUTOR_ENV}={kind!r}: must be 'events' or 'single'")
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            print("[railwind] EventsExecutor not available: using the SingleThreadedExecutor", file=sys.stderr)
        else:
            return EventsExecutor()
    return SingleThreadedExecutor()


def spin_until_stopped(executor: Any, stop: threading.Event, slice_s: float = SPIN_SLICE_S) -> None:
    """Spin ``executor`` one callback (or ``slice_s``) at a time until ``stop`` is set or the
    context shuts down. Works for the EventsExecutor, whose ``spin()`` does not."""
    import time

    import rclpy

    # The context is checked once per slice, not per callback (3 000 callbacks/s at 100 sites).
    next_check = 0.0
    while not stop.is_set():
        now = time.monotonic()
        if now >= next_check:
            if not rclpy.ok():
                return
            next_check = now + slice_s
        executor.spin_once(timeout_sec=slice_s)


def _install_stop_signals(stop: threading.Event) -> Callable[[], None]:
    """SIGINT and SIGTERM set ``stop``; returns a function restoring the previous handlers. Only
    the main thread can install handlers; elsewhere nothing is installed."""
    import signal

    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = {}

    def handler(_signum: int, _frame: Any) -> None:
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, handler)

    def restore() -> None:
        for sig, h in previous.items():
            signal.signal(sig, h)

    return restore


#: Longest a node may take to shut down before it is ended anyway [s].
SHUTDOWN_TIMEOUT_S = 5.0


def _forced_exit() -> None:
    import os

    print(f"[railwind] shutdown took over {SHUTDOWN_TIMEOUT_S:.0f} s: exiting", file=sys.stderr, flush=True)
    os._exit(0)


def diagnostic_status(name: str, hardware_id: str, level: int, message: str, values: dict[str, Any]) -> Any:
    """A ``diagnostic_msgs/DiagnosticStatus`` (level: 0 OK, 1 WARN, 2 ERROR, 3 STALE)."""
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

    st = DiagnosticStatus()
    st.level = bytes([level])
    st.name = name
    st.hardware_id = hardware_id
    st.message = message
    st.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    return st


class LossCounter:
    """Messages the DDS layer lost before they reached a node's subscriptions.

    Polls the rmw "message lost" status of every subscription of ``node`` (created on first sight,
    so subscriptions made later are covered too). The status is polled, not dispatched: the
    EventsExecutor the nodes spin on does not deliver QoS event callbacks (measured). For a
    keep-all reader (:data:`READINGS_SUB_QOS`) this is every sample it will never get; a keep-last
    reader's own overwrites are not counted by DDS, which is why readings are subscribed keep-all.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self._handles: dict[int, tuple[str, Any]] = {}

    def _attach(self) -> None:
        from rclpy.event_handler import QoSSubscriptionEventType
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        for sub in list(self._node.subscriptions):
            if id(sub) in self._handles:
                continue
            try:
                with sub.handle:
                    h = _rclpy.EventHandle(sub.handle, QoSSubscriptionEventType.RCL_SUBSCRIPTION_MESSAGE_LOST)
            except Exception:  # the rmw does not support the event, or the subscription is going away
                h = None
            self._handles[id(sub)] = (sub.topic_name, h)

    def lost(self) -> dict[str, int]:
        """Messages lost so far, per topic (topics with none lost included, as 0)."""
        self._attach()
        out: dict[str, int] = {}
        for topic, h in self._handles.values():
            if h is None:
                continue
            try:
                with h:
                    n = int(h.take_event().total_count)
            except Exception:  # destroyed with its subscription
                continue
            out[topic] = out.get(topic, 0) + n
        return out


class DiagnosticsPublisher:
    """Publishes ``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics`` once a second from a
    ``collect() -> list[DiagnosticStatus]`` callback of the node, plus one status
    ``"railwind <node>: transport"`` with the messages DDS lost per subscribed topic
    (:class:`LossCounter`; WARN when any was lost)."""

    def __init__(self, node: Node, collect: Callable[[], list[object]], period_s: float = 1.0) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        self._node = node
        self._collect = collect
        self._array_t = DiagnosticArray
        self.losses = LossCounter(node)
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._timer = node.create_timer(period_s, self.publish)

    def transport_status(self) -> Any:
        lost = self.losses.lost()
        total = sum(lost.values())
        name = self._node.get_name()
        return diagnostic_status(f"railwind {name}: transport", name, 1 if total else 0,
                                 f"{total} messages lost in transport" if total else "no message lost",
                                 {"lost_total": total, **{f"lost {t}": n for t, n in sorted(lost.items())}})

    def publish(self) -> None:
        arr = self._array_t()
        arr.header.stamp = self._node.get_clock().now().to_msg()
        arr.status = [*self._collect(), self.transport_status()]
        self._pub.publish(arr)


def require(cond: bool, name: str, problem: str) -> None:
    """Fail start-up with a message naming the parameter ``name`` when ``cond`` is false."""
    if not cond:
        from railwind_ros.errors import RailwindError

        raise RailwindError(f"parameter {name!r}: {problem}")
