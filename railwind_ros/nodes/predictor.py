"""Predictor node: gust estimates and approaching trains in, ``WheelUnloadingPrediction`` out.

For every site in ``site_files`` it subscribes ``/<site>/wind/gust`` and ``/<site>/trains`` and,
for each gust estimate, publishes on ``/<site>/predictions`` one prediction per approaching train
(:class:`railwind_ros.monitoring.prediction.Predictor`: quasi-static ratio at the train's speed, the DAF of
Eq. (35) at tunnel-exit sites, and the highest safe speed). A new train gets a prediction at once
from the latest estimate. An INVALID estimate yields predictions with NaN ratios and the quality
passed on, so the warning node goes fail-safe; nothing is silently skipped.

At sites whose file says ``multibody: true`` (tunnel exits), each approaching train also gets a
reduced multibody run of the tunnel-exit scenario at its speed and the current gust
(:func:`railwind_ros.monitoring.prediction.multibody_tunnel_exit_ratio`), in a worker process (``spawn``
start method: forking after ``rclpy.init()`` is unsafe), so the executor is never blocked. The run
is repeated when the gust rises more than 1 m/s above the one it used. Its maximum ratio is
published as ``d_multibody`` (method MULTIBODY) and the warning uses the larger of the two.

Trains follow :mod:`railwind_ros.monitoring.lifecycle` in data time (the estimates' stamps): a train is
predicted from the first estimate at or after its report until its ``passed`` report, or until its
expected passage is over by ``clear_margin_s`` plus a minute (the warning node clears it first);
a re-sent report of a passed train (a restarted trains node) is ignored and counted. A report
stamped more than ``SKEW_AHEAD_S`` ahead of the wind data's clock is a clock skew: the train is
predicted from the next estimate, and the skew is named in ``/diagnostics``. So is falling behind:
``input_delay_max_s`` is the longest an estimate waited from its signing to its handling since the
last report (WARN beyond ``DELAY_WARN_S``); in a wayside process, where estimates come in memory,
the longest a raw reading waited from its DDS write to ingest.

Parameters:
    site_files (string[]): sites served.
    clear_margin_s (double): as the warning node's (120 s).
    limit (double): the ratio limit the safe speed is computed for (0.9, as the policy's).
    multibody_workers (int): worker processes for multibody runs (1; 0 disables them).
"""

from __future__ import annotations

import functools
import math
import multiprocessing
import sys
import threading
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor

from railwind_msgs.msg import GustEstimate, TrainApproach, WheelUnloadingPrediction
from rclpy.node import Node

from railwind_ros.errors import RailwindError
from railwind_ros.monitoring.forecast import (
    ForecastParams,
    GustForecast,
    forecast_max_gust,
    horizon_s,
    load_forecast_params,
)
from railwind_ros.monitoring.lifecycle import Life, Lifecycle, section_length_m, train_length_m
from railwind_ros.monitoring.prediction import METHOD_MULTIBODY, Predictor, multibody_tunnel_exit_ratio
from railwind_ros.monitoring.site import Site, load_site
from railwind_ros.monitoring.trains import Train
from railwind_ros.nodes import diagnostics as diag
from railwind_ros.nodes.clock import StallGuard, deep, steady_s, steady_timer
from railwind_ros.nodes.common import (
    ESTIMATE_QOS,
    DiagnosticsPublisher,
    run_node,
    stamp_to_s,
)
from railwind_ros.nodes.params import declare
from railwind_ros.nodes.secure import node_security, secure_publisher, secure_subscription
from railwind_ros.nodes.trains import TRAINS_QOS, train_from_msg

#: Sample time of gust estimates kept for trains whose report arrives after them [s].
HISTORY_S = 30.0
#: A report stamped this far ahead of the wind data is a clock skew [s]. Large because in a fast
#: replay the train reports run ahead of the estimates by the graph's lag: at 100x on a loaded
#: 2-core machine the predictor was seen 3000 s of data behind the reports (limitation: a lag beyond
#: this is taken for a skew).
SKEW_AHEAD_S = 3600.0
#: Estimates that waited longer than this (signing to handling, wall time) make /diagnostics WARN:
#: the predictor is falling behind its input, and the warning node's fail-safe (3 s) is near [s].
DELAY_WARN_S = 2.0
#: The predictor keeps a train this much longer than the warning node, which clears it [s].
EXTRA_MARGIN_S = 60.0


class PredictorNode(Node):
    """See the module docstring."""

    def __init__(self, *, estimates_in_process: bool = False) -> None:
        """``estimates_in_process``: estimates come from :meth:`on_gust` calls in this process
        (:mod:`railwind_ros.nodes.wayside`), not from the sites' gust topics."""
        super().__init__("predictor")
        #: held by every callback that changes the trains or predicts: the executor's, the multibody
        #: pool's, and (in a wayside process, which shares it with ingest and gust) ingest's UDP threads
        self.serial: threading.RLock = threading.RLock()
        params = declare(self, "predictor")
        self._margin = params["clear_margin_s"] + EXTRA_MARGIN_S
        self._lives: dict[str, Lifecycle] = {}  # per site: each site's data clock (its estimates)
        self._sections: dict[str, float] = {}
        self.skews: list[str] = []  # the last few clock-skew findings, for diagnostics
        self.skew_count = 0
        limit, workers = params["limit"], params["multibody_workers"]
        self._pool: ProcessPoolExecutor | None = None
        self._mbs_lock = threading.Lock()
        self._mbs: dict[tuple[str, str], tuple[float, float | None]] = {}  # (site, train) -> (gust used, ratio)
        self.mbs_runs = 0
        self._sites: dict[str, Site] = {}
        self._predictors: dict[str, Predictor] = {}
        self._forecast: dict[str, ForecastParams | None] = {}
        self._trains: dict[str, dict[str, Train]] = {}
        self._recent: dict[str, deque[tuple[float, float, float]]] = {}
        self._history: dict[str, deque[GustEstimate]] = {}
        self._from: dict[tuple[str, str], float] = {}
        self._last: dict[str, GustEstimate] = {}
        self._pubs = {}
        self.errors = 0
        self.published = 0
        self._delay_max_s = 0.0  # the longest an estimate waited since the last diagnostics
        #: in a wayside process, the longest a raw reading waited for ingest since the last report
        #: (the estimates come in memory, with no wait of their own): set by nodes/wayside.py
        self.upstream_delay_s: Callable[[], float] = lambda: 0.0
        self._sec = node_security(self)
        for f in params["site_files"]:
            site = load_site(f)
            sid = site.site_id
            self._sites[sid] = site
            self._predictors[sid] = Predictor(site, limit=limit)
            self._forecast[sid] = load_forecast_params(site)
            self._trains[sid] = {}
            self._lives[sid] = Lifecycle(margin_s=self._margin, skew_ahead_s=SKEW_AHEAD_S)
            self._sections[sid] = section_length_m([a.position_m for a in site.anemometers])
            self._recent[sid] = deque()
            self._history[sid] = deque()
            self._pubs[sid] = secure_publisher(self, WheelUnloadingPrediction, site.predictions_topic, ESTIMATE_QOS)
            if not estimates_in_process:
                secure_subscription(self, GustEstimate, site.gust_topic, functools.partial(self._on_gust, sid),
                                    deep(ESTIMATE_QOS))
            secure_subscription(
                self, TrainApproach, site.trains_topic, functools.partial(self._on_train, sid), TRAINS_QOS
            )
        if workers and any(site.multibody for site in self._sites.values()):
            self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
        self._guard = StallGuard(1.0)
        steady_timer(self, 1.0, self._expire)
        self._diag = DiagnosticsPublisher(self, self._diagnostics)

    def destroy_node(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
        super().destroy_node()

    def _maybe_multibody(self, site_id: str, t: Train, wind: float, g: GustEstimate) -> None:
        site = self._sites[site_id]
        if self._pool is None or not site.multibody or site.kind != "tunnel_exit" or not math.isfinite(wind):
            return
        key = (site_id, t.train_id)
        with self._mbs_lock:
            prev = self._mbs.get(key)
            if prev is not None and wind <= prev[0] + 1.0:
                return
            self._mbs[key] = (wind, prev[1] if prev else None)
        fut = self._pool.submit(multibody_tunnel_exit_ratio, t.vehicle_type, site.ground, site.gust_duration_m,
                                wind, t.speed_mps)
        fut.add_done_callback(functools.partial(self._on_multibody, key, wind, g))

    def _on_multibody(self, key: tuple[str, str], wind: float, g: GustEstimate, fut: Future) -> None:
        try:
            d = float(fut.result())
        except Exception as exc:  # a failed run must not take the node down; it is reported
            self.errors += 1
            self.get_logger().error(f"multibody run for {key[0]}/{key[1]} failed: {exc}")
            return
        with self._mbs_lock:
            self._mbs[key] = (wind, d)
            self.mbs_runs += 1
        with self.serial:
            t = self._trains[key[0]].get(key[1])
            if t is not None:
                self._predict(key[0], self._last.get(key[0], g), [t])

    def _drop(self, site_id: str, train_id: str) -> None:
        self._trains[site_id].pop(train_id, None)
        self._from.pop((site_id, train_id), None)
        with self._mbs_lock:
            self._mbs.pop((site_id, train_id), None)

    def _expire(self) -> None:
        now = steady_s()
        if not self._guard.ok(now):  # this process was stalled: take the queued estimates first
            return
        with self.serial:
            for lc in self._lives.values():
                for life in lc.expire(now):
                    self._drop(life.site_id, life.train_id)

    def _on_train(self, site_id: str, m: TrainApproach) -> None:
        with self.serial:
            self._take_train(site_id, m)

    def _take_train(self, site_id: str, m: TrainApproach) -> None:
        key = (site_id, m.train_id)
        lc = self._lives[site_id]
        if m.passed:
            # predicted on until the estimates are past the report's stamp: the wind data of the
            # passage comes through the gust node, later than the report (lifecycle.py)
            if lc.passed(key, train_from_msg(m).reported_s, steady_s=steady_s()) is not None:
                self._drop(site_id, m.train_id)
            return
        t = train_from_msg(m)
        status, _ = lc.report(Life(site_id, t.train_id, t.source, t.reported_s, t.eta_s, t.speed_mps, t.direction,
                                   train_length_m(t.length_m), self._sections[site_id], self._margin, steady_s()))
        if status == "ignored":  # a re-sent report of a passed train: it must not come back
            return
        known = t.train_id in self._trains[site_id]
        self._trains[site_id][t.train_id] = t
        if known:
            return
        # A new train is predicted from the first estimate at or after its report, whether that
        # estimate arrived before the report or comes after it: the two topics race, and this keeps
        # the predictions (and the warnings) the same on every replay of a bag.
        hist = self._history[site_id]
        latest = stamp_to_s(hist[-1].header.stamp) if hist else math.inf
        start = t.reported_s if t.reported_s > 0 else latest
        if hist and start > latest + SKEW_AHEAD_S:  # a report stamped far ahead of the wind data: clock skew
            self._skew(site_id, t.train_id, start - latest)
            start = latest
        self._from[(site_id, t.train_id)] = start
        for g in [g for g in hist if stamp_to_s(g.header.stamp) >= start]:
            self._predict(site_id, g, [t])
        if not hist and site_id in self._last:
            self._predict(site_id, self._last[site_id], [t])

    def _skew(self, site_id: str, train_id: str, ahead_s: float) -> None:
        what = (f"clock skew: {site_id}/{train_id} reported {ahead_s:.0f} s ahead of the wind data; "
                "predicted from the next estimate")
        self.get_logger().warning(what)
        self.skew_count += 1
        self.skews = [*self.skews[-4:], what]

    def _on_gust(self, site_id: str, g: GustEstimate) -> None:
        now_ns, rate = self._sec.receiver_time()
        if now_ns is not None:  # how long it waited (its MAC verified, so signed_at is the gust node's)
            signed = g.auth.signed_at.sec * 1_000_000_000 + g.auth.signed_at.nanosec
            self._delay_max_s = max(self._delay_max_s, (now_ns - signed) / 1e9 / rate)
        self.on_gust(site_id, g)

    def on_gust(self, site_id: str, g: GustEstimate) -> None:
        """Take one gust estimate of ``site_id`` (verified, or handed over in this process)."""
        with self.serial:
            self._take_gust(site_id, g)

    def _take_gust(self, site_id: str, g: GustEstimate) -> None:
        self._last[site_id] = g
        t_g = stamp_to_s(g.header.stamp)
        if g.samples_used > 0:  # estimates from data (not the silence watchdog's) are kept for new trains
            hist = self._history[site_id]
            hist.append(g)
            while hist and stamp_to_s(hist[0].header.stamp) < t_g - HISTORY_S:
                hist.popleft()
            now = steady_s()
            lc = self._lives[site_id]
            lc.observe(t_g, now)
            for life in lc.expire(now):
                self._drop(life.site_id, life.train_id)
            # a train reported before any estimate, stamped far ahead of this one: clock skew, start now
            for tid in list(self._trains[site_id]):
                start = self._from.get((site_id, tid), -math.inf)
                if start > t_g + SKEW_AHEAD_S:
                    self._skew(site_id, tid, start - t_g)
                    self._from[(site_id, tid)] = t_g
        trains = [t for t in self._trains[site_id].values()
                  if g.samples_used == 0 or self._from.get((site_id, t.train_id), -math.inf) <= t_g]
        self._predict(site_id, g, trains)

    def _wind(self, site_id: str, g: GustEstimate, t: Train) -> tuple[float, float, GustForecast | None]:
        """The gust to decide on for train ``t``: the forecast largest 3-s gust until its tail has left
        the site plus the alert margin (railwind_ros/monitoring/forecast.py), never below the current gust nor,
        with the site's ``exposure_s``, below the largest gust of the last ``exposure_s``."""
        site = self._sites[site_id]
        gust, beta = g.gust_3s_mps, g.beta_w_rad
        if not math.isfinite(g.gust_3s_mps):
            return gust, beta, None
        t_g = stamp_to_s(g.header.stamp)
        if site.exposure_s > 0:
            q = self._recent[site_id]
            if not q or q[-1][0] < t_g:
                q.append((t_g, g.gust_3s_mps, g.beta_w_rad))
            while q and q[0][0] < t_g - site.exposure_s:
                q.popleft()
            _, gust, beta = max(q, key=lambda e: e[1])
        params = self._forecast.get(site_id)
        if params is None:
            return gust, beta, None
        eta = t.reported_s + t.eta_s - t_g if t.reported_s > 0 else t.eta_s
        fc = forecast_max_gust(params, gust_now_mps=g.gust_3s_mps, stats_window_s=g.stats_window_s,
                               mean_speed_mps=g.mean_speed_mps, std_speed_mps=g.std_speed_mps,
                               max_gust_window_mps=g.max_gust_3s_window_mps,
                               horizon=horizon_s(params, eta, t.speed_mps, getattr(t, "length_m", math.nan)))
        return max(gust, fc.gust_mps), beta, fc

    def _predict(self, site_id: str, g: GustEstimate, trains: list[Train]) -> None:
        pred = self._predictors[site_id]
        for t in trains:
            wind, beta_w, fc = self._wind(site_id, g, t)
            m = WheelUnloadingPrediction()
            m.header.stamp = g.header.stamp
            m.header.frame_id = site_id
            m.train_id, m.site_id, m.vehicle_type = t.train_id, site_id, t.vehicle_type
            m.train_speed_mps = t.speed_mps
            m.gust_quality = g.quality
            m.limit_ratio = pred.limit
            m.d_multibody = math.nan
            nan = math.nan
            m.gust_now_mps = g.gust_3s_mps
            m.forecast_gust_mps = fc.forecast_gust_mps if fc else nan
            m.forecast_horizon_s = fc.horizon_s if fc else 0.0
            m.exceedance_probability = fc.exceedance_probability if fc else nan
            if g.quality == GustEstimate.QUALITY_INVALID or not math.isfinite(wind):
                m.wind_speed_mps, m.beta_w_rad = nan, nan
                m.d_static = m.daf = m.steady_factor = m.d_dynamic = m.safe_speed_mps = nan
            else:
                try:
                    p = pred.predict(t.vehicle_type, t.speed_mps, t.direction, wind, beta_w)
                except RailwindError as exc:
                    self.errors += 1
                    self.get_logger().error(f"{site_id}/{t.train_id}: {exc}")
                    m.wind_speed_mps, m.beta_w_rad = wind, beta_w
                    m.d_static = m.daf = m.steady_factor = m.d_dynamic = m.safe_speed_mps = nan
                    m.gust_quality = GustEstimate.QUALITY_INVALID  # no prediction: fail-safe downstream
                else:
                    m.wind_speed_mps, m.beta_w_rad = wind, p.beta_rad
                    m.d_static, m.daf, m.steady_factor, m.d_dynamic = p.d_static, p.daf, p.steady_factor, p.d_dynamic
                    m.safe_speed_mps, m.method = p.safe_speed_mps, p.method
                    with self._mbs_lock:
                        run = self._mbs.get((site_id, t.train_id))
                    if run is not None and run[1] is not None:
                        m.d_multibody, m.method = run[1], METHOD_MULTIBODY
                    self._maybe_multibody(site_id, t, wind, g)
            self._pubs[site_id].publish(m)
            self.published += 1

    def _diagnostics(self) -> list[object]:
        with self.serial:
            return self._status()

    def _status(self) -> list[object]:
        n = sum(len(v) for v in self._trains.values())
        msg = f"{n} trains, {self.published} predictions, {self.errors} errors"
        delay, self._delay_max_s = max(self._delay_max_s, self.upstream_delay_s()), 0.0
        behind = delay > DELAY_WARN_S
        if behind:
            msg += f"; behind its input: estimates waited up to {delay:.1f} s"
        if self.skews:
            msg += f"; {self.skews[-1]}"
        # ERROR only for railwind's own fault (a failed prediction or multibody run); a clock skew of
        # the train reports is the world's (WARN), falling behind is the machine's (WARN)
        level = diag.ERROR if self.errors else (diag.WARN if self.skews or behind else diag.OK)
        return [diag.status("railwind predictor", "", level, msg,
                            {"trains_count": n, "predictions_count": self.published, "errors_count": self.errors,
                             "multibody_runs_count": self.mbs_runs, "clock_skews_count": self.skew_count,
                             "late_ignored_count": sum(sum(lc.ignored.values()) for lc in self._lives.values()),
                             "input_delay_max_s": delay})]


def main(args: list[str] | None = None) -> int:
    return run_node(PredictorNode, args)


if __name__ == "__main__":
    sys.exit(main())
