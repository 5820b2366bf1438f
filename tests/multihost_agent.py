"""Stand-ins for the world around the node graph in the multi-host test (tests/test_multihost.py):
run as ``python tests/multihost_agent.py ROLE ...`` inside a network namespace.

- ``wind SITE RATE_HZ SPEED_MPS``: a sensor driver, three anemometers a1-a3 on ``/SITE/wind/raw``
  at RATE_HZ, stamped with the wall clock, a steady wind from the north;
- ``trains SITE=TRAIN ...``: a signalling interface, one ``TrainApproach`` per pair on
  ``/trains/approach`` (repeated every 2 s, as a signalling feed refreshes its reports);
- ``console SITE ...``: the operator console's view, one JSON line on stdout per gust estimate of
  the sites and per alert on ``/railwind/alerts``.

Each stops cleanly on SIGINT/SIGTERM (``run_node``).
"""

from __future__ import annotations

import json
import math
import sys
import time

from railwind_msgs.msg import AnemometerReading, GustEstimate, TrainApproach, WheelUnloadingWarning
from rclpy.node import Node

from railwind_ros.nodes.common import ALERT_QOS, ESTIMATE_QOS, READINGS_QOS, run_node, s_to_stamp
from railwind_ros.nodes.secure import secure_publisher
from railwind_ros.nodes.trains import APPROACH_TOPIC, TRAINS_QOS


class Wind(Node):
    def __init__(self, site: str, rate_hz: float, speed_mps: float) -> None:
        super().__init__(f"wind_{site}")
        self._site, self._speed = site, speed_mps
        self._pub = secure_publisher(self, AnemometerReading, f"/{site}/wind/raw", READINGS_QOS)
        self._k, self._rate, self._t0 = 0, rate_hz, time.time()
        self.create_timer(1.0 / rate_hz, self._tick)

    def _tick(self) -> None:
        # samples on the sensors' own schedule, t0 + k / rate, as a real driver stamps them: a tick that
        # comes late on a busy machine publishes every sample due since the last one (it once left
        # whole 3-s windows short, honestly DEGRADED, and a site fail-safe for the whole test)
        due = int((time.time() - self._t0) * self._rate)
        while self._k < due:
            self._k += 1
            t = self._t0 + self._k / self._rate
            for j, sensor in enumerate(("a1", "a2", "a3")):
                m = AnemometerReading(site_id=self._site, sensor_id=sensor, height_m=5.0,
                                      speed_mps=self._speed + 0.3 * math.sin(0.7 * self._k + j),
                                      direction_from_north_cw_rad=0.0)
                s_to_stamp(t, m.header.stamp)
                m.header.frame_id = sensor
                self._pub.publish(m)


class Trains(Node):
    def __init__(self, pairs: list[str]) -> None:
        super().__init__("signalling")
        self._pairs = [p.split("=", 1) for p in pairs]
        self._pub = secure_publisher(self, TrainApproach, APPROACH_TOPIC, TRAINS_QOS)
        self._t0 = time.time()
        self.create_timer(2.0, self._tick)

    def _tick(self) -> None:
        for site, train in self._pairs:
            m = TrainApproach(train_id=train, vehicle_type="e233", site_id=site, speed_mps=25.0, direction=1,
                              eta_s=max(60.0, 900.0 - (time.time() - self._t0)))
            s_to_stamp(time.time(), m.header.stamp)
            self._pub.publish(m)


class Console(Node):
    def __init__(self, sites: list[str]) -> None:
        super().__init__("console")
        for s in sites:
            self.create_subscription(GustEstimate, f"/{s}/wind/gust", self._on_gust, ESTIMATE_QOS)
        self.create_subscription(WheelUnloadingWarning, "/railwind/alerts", self._on_alert, ALERT_QOS)

    @staticmethod
    def _emit(d: dict[str, object]) -> None:
        d["t"] = time.time()
        print(json.dumps(d), flush=True)

    def _on_gust(self, g: GustEstimate) -> None:
        self._emit(
            {
                "kind": "gust",
                "site": g.site_id,
                "gust_mps": g.gust_3s_mps if math.isfinite(g.gust_3s_mps) else None,
                "quality": g.quality,
                "detail": g.quality_detail,  # why DEGRADED or INVALID, for a failing test's message
                "reporting": g.sensors_reporting,
                "samples": g.samples_used,
            }
        )

    def _on_alert(self, w: WheelUnloadingWarning) -> None:
        self._emit({"kind": "alert", "site": w.site_id, "train": w.train_id, "level": w.level,
                    "fail_safe": w.fail_safe, "reason": w.reason})


def main(argv: list[str]) -> int:
    role, rest = argv[0], argv[1:]
    if role == "wind":
        return run_node(lambda: Wind(rest[0], float(rest[1]), float(rest[2])), ["agent"])
    if role == "trains":
        return run_node(lambda: Trains(rest), ["agent"])
    if role == "console":
        return run_node(lambda: Console(rest), ["agent"])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
