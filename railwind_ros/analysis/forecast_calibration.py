"""Calibration of the gust forecast (:mod:`railwind_ros.monitoring.forecast`) on real anemometer records.

For every record channel (a height of the Iowa tall tower, ``/work/shared/realdata``), the record
is cut into consecutive, non-overlapping horizons of ``horizon_s`` seconds starting once
``min_stats_window_s`` of data exists. At the start ``t0`` of each horizon the statistics of
everything before ``t0`` (at most the stats window) give a forecast, exactly as the gust node and
predictor do: :class:`~railwind_ros.physics.wind_stats.WindStats` over the samples, the 3-s gust
(trailing mean, as Eq. B2) on the 0.5-s grid; the observed outcome is the largest 3-s gust in
``(t0, t0 + H]``. The forecast *fails* a horizon when the outcome exceeds it.

With a calibrated forecast the number of failures ``k`` among ``n`` horizons is binomial with the
nominal exceedance probability ``p``; the forecast passes when ``p`` lies inside the two-sided
Clopper-Pearson confidence interval of ``k / n`` at ``confidence`` (99 %). The horizons of one
channel do not overlap (their stats windows do, which is how the forecast is used); channels at
different heights see the same weather, so they are not fully independent and the interval is,
if anything, too narrow: the test is strict, not lenient.

The Kaimal length scale of each channel follows its height, and its sampling rate bounds the band
of the spectrum its statistics see, (IEC 61400-1 ed. 3: ``L_k = 8.1 Lambda``,
``Lambda = 0.7 z`` up to 60 m, 42 m above); nothing is fitted to the records.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import binomtest

from railwind_ros.monitoring.forecast import ForecastParams, forecast_max_gust
from railwind_ros.physics.wind_stats import WindStats

REALDATA = Path("/work/shared/realdata/iowa-talltower-story")
SONIC = "story_2016-08-22_20Hz_sonic.csv"
CUPS = "story_2016-08-22_1Hz_cup_vane.csv"


@dataclass(frozen=True)
class Channel:
    """One speed record: name, height [m], sample times [s] and horizontal speeds [m/s]."""

    name: str
    height_m: float
    t_s: np.ndarray
    speed_mps: np.ndarray
    rate_hz: float = 2.0


@dataclass(frozen=True)
class CalibrationRow:
    """The outcome at one nominal exceedance probability."""

    p: float
    n: int
    exceeded: int
    ci_low: float
    ci_high: float

    @property
    def fraction(self) -> float:
        return self.exceeded / self.n if self.n else math.nan

    @property
    def ok(self) -> bool:
        return self.n > 0 and self.ci_low <= self.p <= self.ci_high


def kaimal_length_scale_m(height_m: float) -> float:
    """IEC 61400-1 ed. 3: ``L_k = 8.1 Lambda``, ``Lambda = 0.7 min(z, 60 m)``."""
    return 8.1 * 0.7 * min(height_m, 60.0)


def _read(path: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    t = np.array([np.datetime64(r[0]).astype("datetime64[ms]").astype(np.int64) for r in body], dtype=float) / 1e3
    vals = np.array([[float(x) if x not in ("", "NAN", "nan") else math.nan for x in r[1:]] for r in body])
    return head[1:], t - t[0], vals


def load_iowa(root: Path = REALDATA, *, every_cup: bool = False) -> list[Channel]:
    """Sonic horizontal speeds at 5, 10, 20, 40, 80 m (20 Hz) and the 120 m cup (1 Hz, NW boom):
    one instrument per height, the set the calibration test judges.

    ``every_cup``: all 12 cups as well (both booms at 120, 80, 40, 20, 10 and 5 m), 17 channels. Two
    or three instruments at one height see the same gusts, so their horizons are far from
    independent and the binomial interval is too narrow for them; reported beside the test's set
    (``railwind bench policies``), not judged by the test.
    """
    out = []
    names, t, v = _read(root / SONIC)
    for h in (5, 10, 20, 40, 80):
        ux, uy = v[:, names.index(f"Ux_{h}m")], v[:, names.index(f"Uy_{h}m")]
        out.append(Channel(f"sonic {h} m", float(h), t, np.hypot(ux, uy), 20.0))
    names, t, v = _read(root / CUPS)
    out.append(Channel("cup 120 m", 120.0, t, v[:, names.index("WS_120m_NWht")], 1.0))
    if every_cup:
        for name in names:
            if name.startswith("WS_") and name != "WS_120m_NWht":
                _, height, boom = name.split("_")
                out.append(Channel(f"cup {height[:-1]} m {boom}", float(height[:-1]), t, v[:, names.index(name)], 1.0))
    return out


def bag_channel(bag: str | Path) -> Channel:
    """The reference anemometer of a bundled bag's site (speeds after its height factor)."""
    from railwind_ros.analysis.policy_compare import site_for
    from railwind_ros.bag.player import open_reader
    from railwind_ros.typestore import typestore

    store = typestore()
    reader = open_reader(bag)
    t: list[float] = []
    u: list[float] = []
    site = None
    try:
        for conn, _, raw in reader.messages():
            if not conn.msgtype.endswith("/AnemometerReading"):
                continue
            m: Any = store.deserialize_cdr(raw, conn.msgtype)
            site = site or site_for(m.site_id)
            if m.sensor_id == site.reference_sensor and m.status in (0, 1):
                t.append(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
                u.append(m.speed_mps * site.correction.height_factor)
    finally:
        reader.close()
    height = next(a.height_m for a in site.anemometers if a.sensor_id == site.reference_sensor) if site else 5.0
    tt = np.asarray(t)
    return Channel(str(bag), height, tt - tt[0], np.asarray(u), 2.0)


def gust_3s(t: np.ndarray, u: np.ndarray, grid: np.ndarray, window_s: float = 3.0) -> np.ndarray:
    """Trailing ``window_s`` mean of ``u`` at the ``grid`` times (samples in ``(T - window, T]``)."""
    c = np.concatenate([[0.0], np.cumsum(u)])
    hi = np.searchsorted(t, grid, side="right")
    lo = np.searchsorted(t, grid - window_s, side="right")
    n = hi - lo
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, (c[hi] - c[lo]) / np.maximum(n, 1), np.nan)


def horizons(ch: Channel, params: ForecastParams, horizon: float) -> list[tuple[float, float]]:
    """``(forecast, observed max)`` for every horizon of one channel (see the module docstring)."""
    ok = np.isfinite(ch.speed_mps)
    t, u = ch.t_s[ok], ch.speed_mps[ok]
    grid = np.arange(math.ceil(t[0] / 0.5) * 0.5 + 3.0, t[-1] + 1e-9, 0.5)
    g = gust_3s(t, u, grid)
    stats = WindStats(params.stats_window_s)
    out = []
    i = j = 0
    t0 = t[0] + params.min_stats_window_s
    while t0 + horizon <= t[-1] + 1e-9:
        while i < t.size and t[i] <= t0:
            stats.add_sample(t[i], u[i])
            i += 1
        while j < grid.size and grid[j] <= t0:
            stats.add_gust(grid[j], g[j])
            j += 1
        s = stats.snapshot(t0)
        # the forecast proper (gust_now NaN: no current-gust floor, so the model itself is judged)
        fc = forecast_max_gust(
            params,
            gust_now_mps=math.nan,
            stats_window_s=s.window_s,
            mean_speed_mps=s.mean_speed_mps,
            std_speed_mps=s.std_speed_mps,
            max_gust_window_mps=s.max_gust_3s_mps,
            horizon=horizon,
        )
        sel = (grid > t0) & (grid <= t0 + horizon)
        out.append((fc.forecast_gust_mps, float(np.nanmax(g[sel]))))
        t0 += horizon
    return out


def calibrate(
    channels: list[Channel],
    *,
    horizon: float = 30.0,
    probabilities: tuple[float, ...] = (0.5, 0.2, 0.1, 0.05, 0.01),
    confidence: float = 0.99,
    params: ForecastParams | None = None,
) -> list[CalibrationRow]:
    """The calibration table (see the module docstring): one row per nominal probability."""
    base = params or ForecastParams()
    rows = []
    for p in probabilities:
        k = n = 0
        for ch in channels:
            pr = replace(base, exceedance_probability=p, length_scale_m=kaimal_length_scale_m(ch.height_m),
                         sample_rate_hz=ch.rate_hz)
            for fc, obs in horizons(ch, pr, horizon):
                n += 1
                k += int(obs > fc)
        ci = binomtest(k, n, p).proportion_ci(confidence_level=confidence, method="exact") if n else None
        rows.append(CalibrationRow(p, n, k, ci.low if ci else math.nan, ci.high if ci else math.nan))
    return rows


__all__ = [
    "CalibrationRow",
    "Channel",
    "bag_channel",
    "calibrate",
    "gust_3s",
    "horizons",
    "kaimal_length_scale_m",
    "load_iowa",
]
