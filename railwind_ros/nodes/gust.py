"""Gust node: anemometer readings of each site in, ``GustEstimate`` out (Eqs. B1, B2).

Subscribes ``/railwind/wind/readings`` (``railwind_msgs/AnemometerReading``, validated samples of
all sites, from the ingest node) and publishes ``/<site>/wind/gust`` (``railwind_msgs/GustEstimate``) for every
site file in the ``site_files`` parameter. All computation is :class:`railwind_ros.physics.site_gust.SiteGustEstimator`.

Estimates are driven by sample times (see the core). A watchdog on the steady clock (it runs on
when ``/clock`` or the bag stops: :mod:`railwind_ros.nodes.clock`) publishes an INVALID estimate
every ``period_s`` while no reading of the site has arrived for longer than the site's
``sensor_timeout``: all sensors silent, so that downstream the warning goes fail-safe. It is
stamped with the site's latest estimate time (data time, never the wall clock); before the first
sample there is nothing to stamp it with, and the warning node's own watchdog covers the trains. Arrivals are
noted per watchdog tick (the per-reading path reads no clock), so the silence is measured to within one ``period_s``.

Parameters:
    site_files (string[]): site YAML names or paths (default: ``["field-test"]``).
    window_s (double): gust averaging window [s] (3.0, Eq. B2).
    period_s (double): spacing of the estimates in sample time [s] (0.5).
"""

from __future__ import annotations

import math
import sys
import threading

from railwind_msgs.msg import AnemometerReading, GustEstimate
from rclpy.node import Node

from railwind_ros.monitoring.forecast import site_wind_stats
from railwind_ros.monitoring.site import READINGS_TOPIC, load_site
from railwind_ros.nodes import diagnostics as diag
from railwind_ros.nodes.clock import StallGuard, steady_s, steady_timer
from railwind_ros.nodes.common import (
    ESTIMATE_QOS,
    READINGS_SUB_QOS,
    DiagnosticsPublisher,
    require,
    run_node,
    s_to_stamp,
)
from railwind_ros.nodes.params import check_site, declare
from railwind_ros.nodes.secure import secure_publisher, secure_subscription
from railwind_ros.physics.site_gust import QUALITY_INVALID, QUALITY_OK, SiteGust, SiteGustEstimator
from railwind_ros.physics.wind_stats import SiteWindStats


class GustNode(Node):
    """See the module docstring."""

    def __init__(self, *, readings_in_process: bool = False) -> None:
        """``readings_in_process``: readings come from :meth:`on_reading` calls in this process
        (:mod:`railwind_ros.nodes.wayside`), not from the readings topic."""
        super().__init__("gust")
        #: held by the watchdog's estimates; a wayside process shares one with ingest's handover (its
        #: UDP threads hand readings over) and the predictor
        self.serial: threading.RLock = threading.RLock()
        params = declare(self, "gust")
        files, window, period = params["site_files"], params["window_s"], params["period_s"]
        require(period <= window, "period_s", f"must be at most window_s ({window} s), got {period!r}")
        self._estimators: dict[str, SiteGustEstimator] = {}
        self._stats: dict[str, SiteWindStats] = {}
        self._last_arrival: dict[str, float] = {}
        self._heard: dict[str, bool] = {}  # a reading arrived since the last watchdog tick
        self._last_data: dict[str, float] = {}  # latest estimate time from samples per site (data time)
        self._last: dict[str, SiteGust] = {}
        self._published: dict[str, int] = {}
        self._pubs = {}
        self.readings_received = 0  # readings of served sites (losses: the transport status)
        for f in files:
            site = load_site(f)
            check_site(site)
            self._estimators[site.site_id] = SiteGustEstimator(site, window_s=window, period_s=period)
            self._stats[site.site_id] = site_wind_stats(site)  # forecast statistics (monitoring/forecast.py)
            self._pubs[site.site_id] = secure_publisher(self, GustEstimate, site.gust_topic, ESTIMATE_QOS)
            self._last_arrival[site.site_id] = self._now_s()
            self._heard[site.site_id] = False
            self._published[site.site_id] = 0
            self.get_logger().info(f"site {site.site_id}: {READINGS_TOPIC} -> {site.gust_topic}")
        if not readings_in_process:
            secure_subscription(self, AnemometerReading, READINGS_TOPIC, self._on_any_reading, READINGS_SUB_QOS)
        self._guard = StallGuard(period)
        steady_timer(self, period, self._watchdog)
        self._rates = diag.WindowRates(10.0)
        self._diag = DiagnosticsPublisher(self, self._diagnostics)

    def _now_s(self) -> float:
        return steady_s()

    def on_reading(self, msg: AnemometerReading) -> None:
        """Take one validated reading (any site; other sites' are ignored)."""
        self._on_any_reading(msg)

    def _on_any_reading(self, msg: AnemometerReading) -> None:
        # The per-reading path (3 000 readings/s at 100 sites): no clock read here; the watchdog
        # turns ``_heard`` into an arrival time once per period.
        est = self._estimators.get(msg.site_id)
        if est is None:
            return
        self._heard[msg.site_id] = True
        self.readings_received += 1
        stamp = msg.header.stamp
        t_s = stamp.sec + stamp.nanosec * 1e-9
        self._stats[msg.site_id].add_reading(msg.sensor_id, t_s, msg.speed_mps, msg.status)
        for g in est.add(msg.sensor_id, t_s, msg.speed_mps,
                         msg.direction_from_north_cw_rad, msg.status):
            self._publish(msg.site_id, g)

    def _publish(self, site_id: str, g: SiteGust) -> None:
        self._last[site_id] = g
        if g.samples_used > 0 and g.t_s > self._last_data.get(site_id, 0.0):
            self._last_data[site_id] = g.t_s  # data time: the latest estimate from accepted samples
        self._published[site_id] += 1
        m = to_msg(g)
        # the statistics fields for the forecast (none, NaN, on the watchdog's INVALID estimates)
        st = self._stats[site_id].add_gust(g.t_s, g.gust_3s_mps) if g.samples_used > 0 else None
        m.stats_window_s = st.window_s if st else 0.0
        m.mean_speed_mps = st.mean_speed_mps if st else float("nan")
        m.std_speed_mps = st.std_speed_mps if st else float("nan")
        m.max_gust_3s_window_mps = st.max_gust_3s_mps if st else float("nan")
        self._pubs[site_id].publish(m)

    def _watchdog(self) -> None:
        with self.serial:
            self._check_silence()

    def _check_silence(self) -> None:
        now = self._now_s()
        if not self._guard.ok(now):  # this process was stalled: take the queued readings first
            return
        for site_id, est in self._estimators.items():
            if self._heard[site_id]:
                self._heard[site_id] = False
                self._last_arrival[site_id] = now
            silent_s = now - self._last_arrival[site_id]
            if silent_s > est.site.sensor_timeout_s and site_id in self._last_data:
                n = len(est.site.anemometers)
                self._publish(site_id, SiteGust(
                    site_id, self._last_data[site_id], float("nan"), float("nan"), float("nan"), float("nan"),
                    float("nan"), float("nan"), est.window_s, 0, n, 0, QUALITY_INVALID,
                    f"all sensors silent for {silent_s:.1f} s"))

    def _diagnostics(self) -> list[object]:
        # level = the site's wind data now (railwind_ros/nodes/diagnostics.py): a silent or bad sensor is the
        # world's problem (WARN), not railwind's
        out = []
        now = self._now_s()
        for site_id, est in self._estimators.items():
            last = self._last.get(site_id)
            rej = est.rejections()
            r = self._rates.update(site_id, {"estimates": self._published[site_id], **rej})
            if last is None:
                level, msg = diag.STALE, "no estimate yet"
            elif last.quality == QUALITY_OK:
                level, msg = diag.OK, f"3-s gust {last.gust_3s_mps:.1f} m/s"
            else:
                level = diag.WARN
                msg = ("INVALID: " if last.quality == QUALITY_INVALID else "DEGRADED: ") + (last.quality_detail or "?")
            values = {"quality": {0: "OK", 1: "DEGRADED", 2: "INVALID"}.get(last.quality, "?") if last else "none",
                      "gust_3s_mps": last.gust_3s_mps if last else math.nan,
                      "crosswind_mps": last.crosswind_mps if last else math.nan,
                      "sensors_reporting_count": last.sensors_reporting if last else 0,
                      "sensors_total_count": len(est.site.anemometers),
                      "last_reading_age_s": now - self._last_arrival[site_id],
                      "estimates_per_s": r["estimates"],
                      **{f"rejected_{k}_per_s": r[k] for k in rej},
                      "estimates_count": self._published[site_id],
                      **{f"rejected_{k}_count": n for k, n in rej.items()}}
            out.append(diag.status(f"railwind gust: {site_id}", site_id, level, msg, values))
        out.append(diag.status("railwind gust: readings", "", diag.OK, f"{self.readings_received} readings received",
                               {"received_count": self.readings_received}))
        return out


def to_msg(g: SiteGust) -> GustEstimate:
    """Core estimate -> message."""
    m = GustEstimate()
    s_to_stamp(g.t_s, m.header.stamp)
    m.header.frame_id = g.site_id
    m.site_id = g.site_id
    m.gust_3s_mps = g.gust_3s_mps
    m.spatial_average_mps = g.spatial_average_mps
    m.instantaneous_max_mps = g.instantaneous_max_mps
    m.direction_from_north_cw_rad = g.direction_from_north_cw_rad
    m.crosswind_mps = g.crosswind_mps
    m.beta_w_rad = g.beta_w_rad
    m.window_s = g.window_s
    m.samples_used = g.samples_used
    m.sensors_total = g.sensors_total
    m.sensors_reporting = g.sensors_reporting
    m.quality = g.quality
    m.quality_detail = g.quality_detail
    return m


def main(args: list[str] | None = None) -> int:
    return run_node(GustNode, args)


if __name__ == "__main__":
    sys.exit(main())
