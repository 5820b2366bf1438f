"""Wayside node process: ingest, gust and predictor in one process, handing over in memory.

The same three nodes (:class:`~railwind_ros.nodes.ingest.IngestNode`,
:class:`~railwind_ros.nodes.gust.GustNode`, :class:`~railwind_ros.nodes.predictor.PredictorNode`,
with their own names, parameters and diagnostics) on one executor, as a wayside computer runs its
sites. Every reading ingest accepts goes straight into the gust estimator, and every estimate
straight into the predictor, without the DDS hops in between (a publish, a take and a
deserialisation each: most of the cost of a reading, and about a millisecond of latency a hop on a
2-core machine, measured by ``railwind bench graph``). Both are still published, on
``/railwind/wind/readings`` and ``/<site>/wind/gust``, whenever anything subscribes there (a
recorder, a console, a node elsewhere), so the topic contract holds; predictions are published as
by the predictor node.

The three share one lock (``serial``): ingest's UDP threads hand readings over while the executor
runs the nodes' own callbacks.

Options (before ``--ros-args``): ``--no-predictor`` runs ingest and gust only (the predictor runs
elsewhere). Parameters: those of the nodes (``--ros-args`` applies to all; a params file can
address each by name, ``ingest:`` / ``gust:`` / ``predictor:``).
"""

from __future__ import annotations

import functools
import sys
import threading
from typing import TYPE_CHECKING, Any

from railwind_ros.nodes.common import run_node

if TYPE_CHECKING:
    from rclpy.node import Node


class _Handover:
    """Stands in for a publisher (ingest's readings, gust's estimates of a site): gives each message
    to the next node in this process, then publishes it too when the topic has a subscriber
    (checked once a second)."""

    def __init__(self, publisher: Any, sink: Any, clock_s: Any, lock: Any) -> None:
        self._pub = publisher
        self._sink = sink
        self._lock = lock  # ingest publishes from its UDP threads as well
        self._clock_s = clock_s
        self._next_check = 0.0
        self._listened = False

    def publish(self, msg: Any) -> None:
        with self._lock:
            self._sink(msg)
        now = self._clock_s()
        if now >= self._next_check:
            self._listened = self._pub.get_subscription_count() > 0
            self._next_check = now + 1.0
        if self._listened:
            self._pub.publish(msg)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._pub, name)


def make_nodes(*, predictor: bool = True) -> list[Node]:
    import time

    from railwind_ros.nodes.gust import GustNode
    from railwind_ros.nodes.ingest import IngestNode

    lock = threading.RLock()
    ingest = IngestNode()
    gust = GustNode(readings_in_process=True)
    gust.serial = lock
    ingest._pub = _Handover(ingest._pub, gust.on_reading, time.monotonic, lock)  # type: ignore[assignment]  # same API
    if not predictor:
        return [ingest, gust]
    from railwind_ros.nodes.predictor import PredictorNode
    from railwind_ros.nodes.secure import node_security

    pred = PredictorNode(estimates_in_process=True)
    pred.serial = lock
    pred.upstream_delay_s = node_security(ingest).take_input_delay_s  # "behind its input", as before
    for site_id, pub in gust._pubs.items():
        if site_id not in pred._sites:  # a site the predictor is not configured for: published only
            continue
        gust._pubs[site_id] = _Handover(pub, functools.partial(pred.on_gust, site_id), time.monotonic, lock)  # type: ignore[assignment]  # same API
    return [ingest, gust, pred]


def main(args: list[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)  # as rclpy.init takes them
    head = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    with_predictor = "--no-predictor" not in head
    if not with_predictor:
        argv.remove("--no-predictor")
    return run_node(functools.partial(make_nodes, predictor=with_predictor), argv)


if __name__ == "__main__":
    sys.exit(main())
