"""The wind at a site from its anemometers, sample by sample: what the gust node computes.

For each anemometer a :class:`~railwind_ros.physics.anemometer.StreamingGust3s` keeps the 3-s
trailing window of Eq. (B2). Estimates are made on a fixed grid of sample times (every
``period_s``, 0.5 s by default, the paper's 2 Hz): the estimate for grid time ``T`` is issued as
soon as every live anemometer has reported a sample at or after ``T`` (so all samples of the
instant are in), and it uses the samples with times in ``(T - 3 s, T]``. Being driven by sample
times, not by the clock of the machine, the output is the same whatever the replay speed.

Per estimate:

- ``gust_3s_mps``: Eq. (B2) on the site's reference anemometer (No. 2 in the paper) after the
  height factor, raised to the 2-out-of-N vote of all anemometers (cross-check below); if the
  reference is silent, the largest 3-s gust of the others (safe side) and the estimate is DEGRADED;
- ``spatial_average_mps``: Eq. (B1) over the latest sample of every live anemometer;
- ``instantaneous_max_mps``: largest sample in the window over all anemometers;
- direction: the speed-weighted vector mean of the latest directions; ``crosswind_mps`` and
  ``beta_w_rad`` relative to the track's UP direction.

Cross-check and voting (issue 13; ``site.cross_check``, on by default): the anemometers of a site
see the same wind, so each one's 3-s gust is compared with its neighbours' (the median of the
others). A sensor more than ``low_ratio`` below and more than ``low_margin_mps`` under them is
*far below* — diluted by forged datagrams, iced, or failing low — when that lasts ``low_persist_s``
(one window; gusts differ for a moment between anemometers 20 m apart): the estimate is DEGRADED,
names it, and leaves it out of the spatial average and the direction. The site's gust is never below the
2-out-of-N vote (:func:`vote_gust`: the highest gust at least two sensors reach, the larger of two
sensors, the only one of one), so one diluted or failing-low sensor, the reference included, can
never lower it; Eq. (B2) on the reference is used whenever it is as high.

An anemometer is *live* if it reported within ``site.sensor_timeout_s`` (in sample time) of the
site's time, the median of its anemometers' latest samples, so one sensor whose clock jumps ahead
cannot make the others look silent. A sensor whose samples keep going back in time
(``resync_after`` in a row: its clock was reset) is restarted on its new time base (``resyncs``).
A silent anemometer or a window with too few samples makes the estimate
DEGRADED; no usable anemometer makes it INVALID.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

from railwind_ros.physics.anemometer import StreamingGust3s, crosswind_of, spatial_average_of

if TYPE_CHECKING:
    from collections.abc import Sequence

    from railwind_ros.physics.anemometer import SiteCorrection


class _Anemometer(Protocol):
    @property
    def sensor_id(self) -> str: ...


class Site(Protocol):
    """What the estimator reads of a site (:class:`railwind_ros.monitoring.site.Site` has it): the
    physics layer names only the fields, so it does not import the monitoring core above it."""

    @property
    def site_id(self) -> str: ...
    @property
    def anemometers(self) -> Sequence[_Anemometer]: ...
    @property
    def reference_sensor(self) -> str: ...
    @property
    def sensor_timeout_s(self) -> float: ...
    @property
    def track_bearing_rad(self) -> float: ...
    @property
    def correction(self) -> SiteCorrection: ...
    @property
    def cross_check(self) -> bool: ...

QUALITY_OK = 0
QUALITY_DEGRADED = 1
QUALITY_INVALID = 2

STATUS_OK = 0
STATUS_SUSPECT = 1
STATUS_FAILED = 2
STATUS_REJECTED = 3


@dataclass(frozen=True)
class SiteGust:
    """One gust estimate of a site (the fields of ``railwind_msgs/GustEstimate``)."""

    site_id: str
    t_s: float
    gust_3s_mps: float
    spatial_average_mps: float
    instantaneous_max_mps: float
    direction_from_north_cw_rad: float
    crosswind_mps: float
    beta_w_rad: float
    window_s: float
    samples_used: int
    sensors_total: int
    sensors_reporting: int
    quality: int
    quality_detail: str


def vote_gust(
    gusts: dict[str, float], *, low_ratio: float = 1.0 / 3.0, low_margin_mps: float = 5.0
) -> tuple[float, list[str]]:
    """2-out-of-N vote over the sensors' 3-s gusts, and the sensors far below their neighbours.

    Returns:
        ``(voted, low)``: ``voted`` is the second highest gust with three or more sensors (the
        highest value at least two sensors reach, as 2-out-of-3 voting for a high-wind trip does),
        the higher of two, the only one of one (NaN for none); ``low`` lists the sensors whose gust
        is below ``low_ratio`` times the median of the others and more than ``low_margin_mps`` under it.
    """
    vals = sorted(gusts.values(), reverse=True)
    if not vals:
        return math.nan, []
    voted = vals[1] if len(vals) >= 3 else vals[0]
    low = []
    if len(vals) >= 2:
        for sid, g in gusts.items():
            level = statistics.median([v for k, v in gusts.items() if k != sid])
            if g < low_ratio * level and level - g > low_margin_mps:
                low.append(sid)
    return voted, sorted(low)


@dataclass
class _Sensor:
    gust: StreamingGust3s
    rate_hz: float | None = None  # nominal rate of its windows; None: probed from its first samples
    last_t: float = -math.inf
    last_speed: float = math.nan
    last_direction: float = math.nan
    suspect_in_window: float = -math.inf  # time of the last SUSPECT sample
    dropped_status: int = 0  # FAILED / REJECTED samples not used
    backwards: int = 0  # consecutive samples refused for going back in time
    low_since: float = math.nan  # cross-check: far below the neighbours since this estimate time


@dataclass
class SiteGustEstimator:
    """Streaming site estimator (see the module docstring)."""

    site: Site
    window_s: float = 3.0
    period_s: float = 0.5
    nominal_rate_hz: float | None = None
    min_fraction: float = 0.8
    resync_after: int = 20
    low_ratio: float = 1.0 / 3.0  # cross-check: "far below" is under this fraction of the neighbours ...
    low_margin_mps: float = 5.0  # ... and more than this under them (calm wind differs freely) ...
    low_persist_s: float = 3.0  # ... for this long (one gust window): turbulence, not a fault
    _sensors: dict[str, _Sensor] = field(init=False, repr=False)
    _next_tick: float = field(init=False, default=math.nan)
    _newest_t: float = field(init=False, default=-math.inf)
    _first_t: float = field(init=False, default=math.nan)

    def __post_init__(self) -> None:
        # the window's nominal sample count comes from the sensor's declared rate where the site
        # file gives one: the rate probe of StreamingGust3s could latch on a start-up burst (ingest's
        # rate limit lets a full bucket through, then thins a fast sensor to its limit), which left a
        # site DEGRADED, and its trains fail-safe, for good
        self._sensors = {
            a.sensor_id: _Sensor(
                StreamingGust3s(
                    window_s=self.window_s, nominal_rate_hz=self._rate_of(a), min_fraction=self.min_fraction
                ),
                rate_hz=self._rate_of(a),
            )
            for a in self.site.anemometers
        }
        self.unknown_sensor = 0
        self.resyncs = 0

    # -- counters -----------------------------------------------------------------------------
    def rejections(self) -> dict[str, int]:
        """Rejected samples per reason, summed over the site's anemometers."""
        out: dict[str, int] = {"unknown_sensor": self.unknown_sensor, "sensor_status": 0, "resyncs": self.resyncs}
        for s in self._sensors.values():
            out["sensor_status"] += s.dropped_status
            for k, v in s.gust.rejected_by_reason.items():
                out[k] = out.get(k, 0) + v
        return out

    # -- input --------------------------------------------------------------------------------
    def add(
        self, sensor_id: str, t_s: float, speed_mps: float, direction_rad: float, status: int = STATUS_OK
    ) -> list[SiteGust]:
        """Take one sample; return the estimates it completes (often none, sometimes several)."""
        s = self._sensors.get(sensor_id)
        if s is None:
            self.unknown_sensor += 1
            return []
        if status in (STATUS_FAILED, STATUS_REJECTED):
            s.dropped_status += 1
            return []
        corrected = float(speed_mps) * self.site.correction.height_factor
        if not s.gust.push(t_s, corrected):
            if math.isfinite(float(t_s)) and float(t_s) <= s.last_t:
                s.backwards += 1
                if s.backwards >= self.resync_after:  # the sensor's clock was reset: new time base
                    s.gust = StreamingGust3s(window_s=self.window_s, nominal_rate_hz=s.rate_hz,
                                             min_fraction=self.min_fraction)
                    s.backwards, s.last_t = 0, -math.inf
                    self.resyncs += 1
            return []
        s.backwards = 0
        s.last_t = float(t_s)
        s.last_speed = corrected
        s.last_direction = float(direction_rad)
        if status == STATUS_SUSPECT:
            s.suspect_in_window = s.last_t
        # The site's time: the median of its anemometers' latest samples (the lower one of two), so
        # one sensor whose clock jumped ahead cannot make the others look silent.
        heard = [x.last_t for x in self._sensors.values() if x.last_t > -math.inf]
        self._newest_t = statistics.median_low(heard)
        if math.isnan(self._first_t):
            self._first_t = s.last_t
        if math.isnan(self._next_tick):
            self._next_tick = math.ceil(s.last_t / self.period_s - 1e-9) * self.period_s
        out = []
        while True:
            live = self._live()
            if not live or min(self._sensors[i].last_t for i in live) < self._next_tick - 1e-9:
                break
            out.append(self._estimate(self._next_tick, live))
            self._next_tick += self.period_s
        return out

    # -- internals ----------------------------------------------------------------------------
    def _rate_of(self, anemometer: object) -> float | None:
        """The nominal rate of a sensor's windows: this estimator's, else the sensor's declared rate."""
        if self.nominal_rate_hz is not None:
            return self.nominal_rate_hz
        rate = getattr(anemometer, "sample_rate_hz", None)
        return float(rate) if rate is not None else None

    def _live(self) -> list[str]:
        # A sensor not yet heard from counts as live (and so holds the estimate back) for one
        # timeout after the site's first sample: at start-up every sensor gets its chance.
        limit = self._newest_t - self.site.sensor_timeout_s
        starting = self._newest_t - self._first_t <= self.site.sensor_timeout_s
        return [i for i, s in self._sensors.items() if s.last_t >= limit or (starting and s.last_t == -math.inf)]

    def _estimate(self, t: float, live: list[str]) -> SiteGust:
        detail: list[str] = []
        windows = {}
        for i in live:
            s = self._sensors[i]
            # a sensor already ahead of t keeps its own latest window (a window cannot rewind)
            windows[i] = s.gust.current(max(t, s.last_t))
        silent = [i for i in self._sensors if i not in live]
        if silent:
            detail.append("silent: " + ",".join(silent))
        usable = {i: w for i, w in windows.items() if w.samples_used > 0}
        n_total = len(self._sensors)
        if not usable:
            return SiteGust(self.site.site_id, t, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan,
                            self.window_s, 0, n_total, 0, QUALITY_INVALID, "no usable anemometer")
        ref = self.site.reference_sensor
        if ref in usable:
            gust = usable[ref].gust_mps
            samples = usable[ref].samples_used
            if usable[ref].degraded:
                detail.append(f"few samples in window ({ref}: {samples})")
        else:
            worst = max(usable, key=lambda i: usable[i].gust_mps)
            gust = usable[worst].gust_mps
            samples = usable[worst].samples_used
            detail.append(f"reference {ref} unavailable, using max of others ({worst})")
        if any(self._sensors[i].suspect_in_window > t - self.window_s for i in usable):
            detail.append("suspect samples in window")
        trusted = list(usable)
        if getattr(self.site, "cross_check", True) and len(usable) >= 2:
            gusts = {i: w.gust_mps for i, w in usable.items()}
            voted, low = vote_gust(gusts, low_ratio=self.low_ratio, low_margin_mps=self.low_margin_mps)
            for i in self._sensors:
                if i not in low:
                    self._sensors[i].low_since = math.nan
                elif math.isnan(self._sensors[i].low_since):
                    self._sensors[i].low_since = t
            low = [i for i in low if t - self._sensors[i].low_since >= self.low_persist_s - 1e-9]
            for i in low:
                others = statistics.median([v for k, v in gusts.items() if k != i])
                detail.append(f"{i} far below its neighbours ({gusts[i]:.1f} vs {others:.1f} m/s "
                              f"for {t - self._sensors[i].low_since:.1f} s)")
            if voted > gust:
                if ref in low:
                    detail.append(f"gust from the 2-out-of-{len(usable)} vote ({voted:.1f} m/s), not {ref}")
                gust = voted
            trusted = [i for i in usable if i not in low]
        # plain floats: a few values per estimate, where numpy's per-call cost was most of the time
        speeds = [self._sensors[i].last_speed for i in trusted]
        u_sa = spatial_average_of(speeds)
        inst_max = max(w.instantaneous_max_mps for w in usable.values())
        vane = [(u, d) for u, d in zip(speeds, (self._sensors[i].last_direction for i in trusted), strict=True)
                if math.isfinite(d)]
        if vane:
            # vector mean of the directions, weighted by speed
            direction = math.atan2(sum(u * math.sin(d) for u, d in vane),
                                   sum(u * math.cos(d) for u, d in vane)) % (2 * math.pi)
            cw_f, beta_f = crosswind_of(gust, direction, self.site.track_bearing_rad)
        else:
            # no vane: assume the worst case, wind normal to the track (safe side)
            direction, cw_f, beta_f = math.nan, gust, math.pi / 2
            detail.append("no direction: crosswind assumed normal to the track")
        quality = (
            QUALITY_DEGRADED
            if detail and not (len(detail) == 1 and detail[0].startswith("no direction"))
            else QUALITY_OK
        )
        return SiteGust(
            site_id=self.site.site_id, t_s=t, gust_3s_mps=gust, spatial_average_mps=u_sa,
            instantaneous_max_mps=inst_max, direction_from_north_cw_rad=direction, crosswind_mps=cw_f,
            beta_w_rad=beta_f, window_s=self.window_s, samples_used=samples, sensors_total=n_total,
            sensors_reporting=len(usable), quality=quality, quality_detail="; ".join(detail),
        )


def batch_site_gust(
    samples: dict[str, tuple[np.ndarray, np.ndarray]], site: Site, *, max_speed_mps: float = 90.0
) -> tuple[np.ndarray, np.ndarray]:
    """The site's 3-s gust computed offline from whole records: what :class:`SiteGustEstimator` gives
    for sensors that report at the same instants (a bag's anemometers).

    Args:
        samples: ``sensor_id -> (t_s, speed_mps)`` per anemometer (raw speeds, time order; samples
            that are not finite, negative, above ``max_speed_mps`` (ingest's plausibility limit) or
            not later than the one before are left out).
        site: the site (reference sensor, height factor, ``cross_check``).

    Returns:
        ``(t_s, gust_mps)`` at the reference sensor's sample times: Eq. (B2) on the reference after
        the height factor, raised to the 2-out-of-N vote of the sensors' gusts at the same instant
        (each sensor's latest gust at or before it) when ``site.cross_check``.
    """
    from railwind_ros.physics.anemometer import gust_3s

    def usable(t: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # what the streaming windows accept: finite, non-negative, strictly later than the last one
        t, v = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
        ok = np.isfinite(t) & np.isfinite(v) & (v >= 0) & (v <= max_speed_mps)
        t, v = t[ok], v[ok]
        later = t > np.concatenate(([-np.inf], np.maximum.accumulate(t)[:-1]))
        return t[later], v[later]

    k = site.correction.height_factor
    t_ref, v_ref = usable(*samples[site.reference_sensor])
    g_ref = k * gust_3s(t_ref, v_ref)
    if not getattr(site, "cross_check", True):
        return t_ref, g_ref
    rows = []
    for t_raw, v_raw in samples.values():
        t, v = usable(t_raw, v_raw)
        if t.size == 0:
            continue
        g = k * gust_3s(t, v)
        i = np.searchsorted(t, t_ref + 1e-9, side="right") - 1
        rows.append(np.where(i >= 0, g[np.clip(i, 0, None)], np.nan))
    m = np.array(rows)
    n = np.sum(np.isfinite(m), axis=0)
    ordered = np.sort(np.where(np.isfinite(m), m, -np.inf), axis=0)[::-1]
    voted = np.where(n >= 3, ordered[min(1, len(rows) - 1)], ordered[0])
    return t_ref, np.maximum(g_ref, voted)
