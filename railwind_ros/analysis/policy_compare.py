"""Replay a bag through the warning policies offline and score them honestly (no ROS; what
``railwind compare-policies`` runs).

The bag's raw anemometer readings go through the same cores as the node graph: per-sensor
validation (:class:`~railwind_ros.monitoring.sensors.SampleValidator`), the site gust estimator and its wind
statistics (:mod:`railwind_ros.physics.wind_stats`), the gust forecast over each train's exposure
(:mod:`railwind_ros.monitoring.forecast`, as the predictor node), the predictor; and every policy decides for
every approaching train at every gust estimate (a rising gust raises a train's level while it is
still approaching). The decision that counts is the one in effect ``alert_margin_s`` (the site
forecast's, 30 s by default) before the train reaches the site: a warning issued later cannot reach
the driver and take effect in time, so a restriction raised in the last 30 s does not protect the
passage (and a release then does not un-slow it).

The speed a policy lets a train run at: its own speed if NORMAL or ADVISORY, the recommended limit
if RESTRICT (never above its own speed); STOP: it does not enter. A passage is *safe* under a
policy if its true ratio at that speed stays at or below the limit over its whole exposure, from
the head reaching the site until the tail has left the site's section
(``(train length + section length) / speed``); it is a *danger* if the true ratio at the train's
own speed exceeds the limit. Scores, per policy:

``restricted_time_s``
    bag time during which the policy restricted (RESTRICT or STOP) at least one approaching train;
``speed_taken_time_s``
    reported beside it, not a goal: the same time weighted by the share of speed the restriction
    takes away, ``1 - limit / own speed`` of the approaching train that loses the largest share
    (STOP: 1; a limit at or above the train's own speed: 0). A restriction from 92 to 90 km/h counts
    2 % of its time, one to 25 km/h 73 %; restricted time counts both in full;
``trains_restricted``
    passages whose decision that counts (above) was RESTRICT below the train's speed, or STOP;
``missed_dangers``
    passages that were not safe at the speed the policy let them run (a danger the policy did not
    slow enough, or did not slow at all).

The true ratio, ``danger="qsa"``: the quasi-static ratio (Eqs. 5-14, times the DAF of Eq. 35 at
tunnel exits) at every recorded 3-s gust of the exposure, the largest. ``danger="mbs"``: the
reduced multibody model (:mod:`railwind_ros.physics.mbs`) driven by the recorded 3-s gust from
``MBS_LEAD_S`` before the head reaches the site until the tail has left (at tunnel exits the wind
rises from zero over the site's gust duration as the train runs out of the portal), the largest
windward ratio over the exposure; as the paper does for its field test (Section 3.2, Appendix B).
Only passages whose quasi-static ratio with the wind *pressure doubled* (the gust times sqrt 2: a
dynamic amplification of 2 on the wind load, the step-load bound of a damped oscillator) reaches
the limit are integrated; the others cannot plausibly exceed it and keep their quasi-static ratio
(the paper finds the multibody ratio within about 1-3 % of the quasi-static one in natural wind,
Fig. 14). ``screened`` counts them; a passage whose quasi-static ratio already reaches 1 (the
windward wheel lifts) is a danger under either model and is not integrated either
(``wheel_lift``); :func:`true_ratios` reports the largest multibody /
quasi-static ratio among the integrated ones so the screen can be checked. A run that diverges
even at a 2-ms step counts as ``inf`` (a danger).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from railwind_ros.errors import RailwindError
from railwind_ros.monitoring.forecast import (
    ForecastParams,
    forecast_max_gust,
    horizon_s,
    load_forecast_params,
    site_wind_stats,
)
from railwind_ros.monitoring.policy import LEVEL_NAMES, RESTRICT, STOP, Assessment, Policy
from railwind_ros.monitoring.prediction import Predictor
from railwind_ros.monitoring.sensors import SampleValidator
from railwind_ros.monitoring.site import Site, available_sites, load_site
from railwind_ros.physics.site_gust import QUALITY_OK, SiteGust, SiteGustEstimator
from railwind_ros.physics.wind_stats import SiteWindStats

if TYPE_CHECKING:
    from collections.abc import Callable

    from railwind_ros.physics.vehicle import Vehicle

#: Multibody runs start this long before the head reaches the site [s] (from static equilibrium).
MBS_LEAD_S = 10.0
#: Train length when the report gives none and the site file has no forecast section [m].
DEFAULT_TRAIN_LENGTH_M = 200.0
#: Quasi-static ratio at which the windward wheel lifts (RTRI: D = 1, DOMAIN.md): such a passage is
#: a danger under either truth, and the multibody model (which cannot continue past the loss of
#: contact) is not run for it.
WHEEL_LIFT_RATIO = 1.0
#: Multibody runs are integrated in segments of this length [s] (runs that reach wheel lift stop).
MBS_SEGMENT_S = 10.0
#: Passages per multibody batch (one progress step each).
MBS_BATCH = 12


#: Time a warning needs to reach the driver and take effect, where a site has no forecast section [s].
ALERT_MARGIN_S = ForecastParams().alert_margin_s


class CompareError(RailwindError):
    """The bag cannot be scored (no site known for its topics, no trains)."""


@dataclass
class PassageLog:
    """One train passage seen in the bag."""

    site_id: str
    train_id: str
    vehicle_type: str
    speed_mps: float
    direction: int
    arrive_s: float
    length_m: float = DEFAULT_TRAIN_LENGTH_M
    decisions: dict[str, tuple[int, float]] = field(default_factory=dict)  # policy -> (level, speed limit) that counts
    gust_at_arrival_mps: float = math.nan  # current 3-s gust of the estimate that decided
    wind_at_arrival_mps: float = math.nan  # the wind railwind's prediction used then (forecast)
    d_true: dict[float, float] = field(default_factory=dict)  # run speed -> true ratio over the exposure
    truth_model: dict[float, str] = field(default_factory=dict)  # run speed -> "mbs", "qsa" or "qsa (screened)"

    def run_speed(self, policy: str) -> float | None:
        """The speed ``policy`` lets the train run at; None: STOP, it does not enter."""
        level, limit = self.decisions.get(policy, (0, math.inf))
        if level >= STOP:
            return None
        if level >= RESTRICT:
            return min(self.speed_mps, max(float(limit), 0.0))
        return self.speed_mps

    def ratio_at(self, speed: float | None) -> float:
        """True ratio at ``speed`` (0 for a stopped train; NaN if not computed)."""
        if speed is None:
            return 0.0
        return self.d_true.get(round(speed, 6), math.nan)

    @property
    def d_own(self) -> float:
        return self.ratio_at(self.speed_mps)


@dataclass
class SiteLog:
    """Gust estimates of one site: times, gusts, angles, qualities."""

    site: Site
    t_s: list[float] = field(default_factory=list)
    gust_mps: list[float] = field(default_factory=list)
    beta_w_rad: list[float] = field(default_factory=list)
    quality: list[int] = field(default_factory=list)
    restricted: dict[str, list[bool]] = field(default_factory=dict)  # policy -> restricting at each estimate
    speed_taken: dict[str, list[float]] = field(default_factory=dict)  # policy -> largest share of speed taken
    period_s: float = math.nan  # time between gust estimates (what each estimate's flags count for)


def site_for(site_id: str, extra: list[str] | None = None) -> Site:
    """Find the site file whose ``site_id`` is ``site_id`` among ``extra`` files and the bundled ones."""
    for name in [*(extra or []), *available_sites()]:
        s = load_site(name)
        if s.site_id == site_id:
            return s
    raise CompareError(f"no site file with site_id {site_id!r} (give one with --site)")


@dataclass
class _SiteState:
    site: Site
    est: SiteGustEstimator
    stats: SiteWindStats
    pred: Predictor
    forecast: ForecastParams | None
    recent: deque[tuple[float, float, float]] = field(default_factory=deque)


def replay(
    bag: str | Path,
    policies: dict[str, Policy],
    *,
    site_files: list[str] | None = None,
    progress: Callable[[float], None] | None = None,
    forecast: bool = True,
) -> tuple[dict[str, SiteLog], list[PassageLog], dict[str, float]]:
    """Replay ``bag`` through the cores and the ``policies`` (``forecast=False``: decide on the
    current gust, as before the forecast; for comparison).

    Returns:
        ``(sites, passages, restricted_time_s)``: per-site gust logs, every passage with each
        policy's decision at arrival, and each policy's restricted time.
    """
    from railwind_ros.bag.player import open_reader
    from railwind_ros.typestore import typestore

    store = typestore()
    reader = open_reader(bag)
    sites: dict[str, SiteLog] = {}
    state: dict[str, _SiteState] = {}
    validators: dict[tuple[str, str], SampleValidator] = {}
    approaching: dict[tuple[str, str], PassageLog] = {}
    passages: list[PassageLog] = []
    restricted = dict.fromkeys(policies, 0.0)
    start, end = reader.start_time, reader.end_time
    limit = min(p.limit for p in policies.values())
    try:
        for n, (conn, t_ns, raw) in enumerate(reader.messages()):
            if progress and n % 5000 == 0:
                progress((t_ns - start) / max(1, end - start))
            if conn.msgtype.endswith("/AnemometerReading"):
                m: Any = store.deserialize_cdr(raw, conn.msgtype)
                if m.site_id not in state:
                    s = site_for(m.site_id, site_files)
                    fp = load_forecast_params(s) if forecast else None
                    est = SiteGustEstimator(s)
                    sites[m.site_id] = SiteLog(s, restricted={k: [] for k in policies},
                                               speed_taken={k: [] for k in policies}, period_s=est.period_s)
                    state[m.site_id] = _SiteState(s, est, site_wind_stats(s),
                                                  # safe speeds only at or above the limit: the
                                                  # policies use no other (same decisions, faster)
                                                  Predictor(s, limit=limit, safe_speed_from=1.0), fp)
                    for a in s.anemometers:
                        validators[(m.site_id, a.sensor_id)] = SampleValidator()
                st = state[m.site_id]
                v = validators.get((m.site_id, m.sensor_id))
                t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                if v is None or v.check(t, m.speed_mps, m.direction_from_north_cw_rad, valid=m.status in (0, 1)):
                    continue
                st.stats.add_reading(m.sensor_id, t, m.speed_mps, m.status)
                for g in st.est.add(m.sensor_id, t, m.speed_mps, m.direction_from_north_cw_rad, m.status):
                    _on_estimate(st, sites[m.site_id], g, approaching, policies, restricted)
            elif conn.msgtype.endswith("/TrainApproach"):
                m = store.deserialize_cdr(raw, conn.msgtype)
                key = (m.site_id, m.train_id)
                if m.passed:
                    approaching.pop(key, None)
                elif key not in approaching:
                    t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                    length = float(m.length_m) if math.isfinite(m.length_m) and m.length_m > 0 else math.nan
                    p = PassageLog(m.site_id, m.train_id, m.vehicle_type, m.speed_mps, m.direction, t + m.eta_s,
                                   length if math.isfinite(length) else DEFAULT_TRAIN_LENGTH_M)
                    approaching[key] = p
                    passages.append(p)
    finally:
        reader.close()
    for p in passages:  # the length the forecast assumed, when the report gave none
        st_p = state.get(p.site_id)
        if st_p is not None and st_p.forecast is not None and p.length_m == DEFAULT_TRAIN_LENGTH_M:
            p.length_m = st_p.forecast.train_length_m
    if progress:
        progress(1.0)
    return sites, passages, restricted


def _on_estimate(st: _SiteState, log: SiteLog, g: SiteGust, approaching: dict[tuple[str, str], PassageLog],
                 policies: dict[str, Policy], restricted: dict[str, float]) -> None:
    """One gust estimate: log it, re-evaluate every approaching train of the site with every policy."""
    log.t_s.append(g.t_s)
    log.gust_mps.append(g.gust_3s_mps)
    log.beta_w_rad.append(g.beta_w_rad)
    log.quality.append(g.quality)
    ws = st.stats.add_gust(g.t_s, g.gust_3s_mps)
    ok = g.quality != 2 and math.isfinite(g.gust_3s_mps)
    base, beta = g.gust_3s_mps, g.beta_w_rad
    if ok and st.site.exposure_s > 0:  # as the predictor node: the largest gust of the last exposure_s
        st.recent.append((g.t_s, g.gust_3s_mps, g.beta_w_rad))
        while st.recent and st.recent[0][0] < g.t_s - st.site.exposure_s:
            st.recent.popleft()
        _, base, beta = max(st.recent, key=lambda e: e[1])
    any_restricted = dict.fromkeys(policies, False)
    taken = dict.fromkeys(policies, 0.0)
    for key, p in list(approaching.items()):
        if key[0] != st.site.site_id:
            continue
        wind = base
        if ok and st.forecast is not None:
            fc = forecast_max_gust(st.forecast, gust_now_mps=g.gust_3s_mps, stats_window_s=ws.window_s,
                                   mean_speed_mps=ws.mean_speed_mps, std_speed_mps=ws.std_speed_mps,
                                   max_gust_window_mps=ws.max_gust_3s_mps,
                                   horizon=horizon_s(st.forecast, p.arrive_s - g.t_s, p.speed_mps, p.length_m))
            wind = max(base, fc.gust_mps)
        pr = st.pred.predict(p.vehicle_type, p.speed_mps, p.direction, wind, beta) if ok else None
        a = Assessment(g.t_s, st.site.site_id, p.train_id, g.gust_3s_mps, g.quality,
                       pr.d_dynamic if pr else math.nan, pr.safe_speed_mps if pr else math.nan, p.speed_mps)
        margin = st.forecast.alert_margin_s if st.forecast is not None else ALERT_MARGIN_S
        for name, pol in policies.items():
            d = pol.decide(a)
            if g.t_s <= p.arrive_s - margin:
                p.decisions[name] = (d.level, d.recommended_speed_limit_mps)
                p.gust_at_arrival_mps, p.wind_at_arrival_mps = g.gust_3s_mps, wind
            if d.level >= RESTRICT:
                any_restricted[name] = True
                taken[name] = max(taken[name], _speed_taken(d.level, d.recommended_speed_limit_mps, p.speed_mps))
    for name, flag in any_restricted.items():
        log.restricted[name].append(flag)
        log.speed_taken[name].append(taken[name])
        if flag:
            restricted[name] += st.est.period_s


def _speed_taken(level: int, limit_mps: float, own_mps: float) -> float:
    """Share of its own speed a decision takes from a train: 1 for STOP, ``1 - limit / own`` for a
    RESTRICT below its own speed, 0 otherwise (and for a train of unknown or zero speed: 1, since
    nothing says the restriction costs less)."""
    if level >= STOP:
        return 1.0
    if level < RESTRICT:
        return 0.0
    if not (math.isfinite(own_mps) and own_mps > 0):
        return 1.0
    return min(1.0, max(0.0, 1.0 - max(float(limit_mps), 0.0) / own_mps))


def _exposure_s(site: Site, p: PassageLog, speed: float) -> float:
    section = max(a.position_m for a in site.anemometers) - min(a.position_m for a in site.anemometers)
    return (p.length_m + section) / max(speed, 0.1)


@dataclass
class TruthSummary:
    """What :func:`true_ratios` did."""

    pairs: int = 0  # (passage, run speed) pairs judged
    integrated: int = 0  # of which by the multibody model
    screened: int = 0  # of which kept their quasi-static ratio (screen)
    no_wind: int = 0  # passages without wind data around them (not judged)
    max_mbs_over_qsa: float = math.nan  # largest multibody / quasi-static ratio among the integrated
    diverged: int = 0
    wheel_lift: int = 0  # kept their quasi-static ratio >= 1 (windward wheel lifts): not integrated
    fp_events: int = 0  # numpy floating-point events (overflow) inside the multibody model


def true_ratios(sites: dict[str, SiteLog], passages: list[PassageLog], *, danger: str = "mbs", limit: float = 0.9,
                policies: list[str] | None = None, progress: Callable[[int, int], None] | None = None) -> TruthSummary:
    """Fill ``d_true`` of every passage at its own speed and at every policy's run speed (see the
    module docstring). ``progress(done, total)`` is called per multibody batch."""
    from railwind_ros.physics.vehicle import load_vehicle

    summary = TruthSummary()
    jobs: list[tuple[PassageLog, float, np.ndarray, np.ndarray, np.ndarray]] = []
    for p in passages:
        log = sites.get(p.site_id)
        if log is None:
            continue
        speeds = {round(p.speed_mps, 6)}
        for name in policies or list(p.decisions):
            v = p.run_speed(name)
            if v is not None:
                speeds.add(round(v, 6))
        t = np.asarray(log.t_s)
        g = np.asarray(log.gust_mps)
        b = np.asarray(log.beta_w_rad)
        for v in sorted(speeds):
            exp = _exposure_s(log.site, p, v)
            sel = (t >= p.arrive_s - MBS_LEAD_S) & (t <= p.arrive_s + exp) & np.isfinite(g)
            if (sel & (t >= p.arrive_s)).sum() < 2:
                p.d_true[v] = math.nan
                continue
            jobs.append((p, v, t[sel] - p.arrive_s, g[sel], b[sel]))
    summary.pairs = len(jobs)
    by_vehicle: dict[str, list[Any]] = {}
    for job in jobs:
        by_vehicle.setdefault(job[0].vehicle_type, []).append(job)
    mbs_jobs: list[tuple[str, list[Any]]] = []
    for vtype, vjobs in by_vehicle.items():
        vehicle = load_vehicle(vtype)
        need = []
        for job in vjobs:
            p, v, tt, g, b = job
            site = sites[p.site_id].site
            on = tt >= 0
            d_q = _qsa(vehicle, vtype, site, p, v, g[on], b[on])
            p.d_true[v] = d_q
            p.truth_model[v] = "qsa"
            if danger == "mbs":
                bound = _qsa(vehicle, vtype, site, p, v, g[on] * math.sqrt(2.0), b[on])
                if d_q >= WHEEL_LIFT_RATIO:  # early exit: the model cannot run past wheel lift; a danger anyway
                    p.truth_model[v] = "qsa (wheel lift)"
                    summary.wheel_lift += 1
                elif bound >= limit:
                    need.append(job)
                else:
                    p.truth_model[v] = "qsa (screened)"
                    summary.screened += 1
        if need:
            mbs_jobs.append((vtype, need))
    total = sum(math.ceil(len(n) / MBS_BATCH) for _, n in mbs_jobs)
    done = 0
    if progress and total:
        progress(0, total)
    for vtype, need in mbs_jobs:
        for k in range(0, len(need), MBS_BATCH):
            chunk = need[k:k + MBS_BATCH]
            d = _mbs_batch(vtype, sites, chunk, summary)
            for (p, v, *_rest), dm in zip(chunk, d, strict=True):
                q = p.d_true[v]
                if math.isfinite(dm) and q > 0.05:
                    summary.max_mbs_over_qsa = (
                        max(summary.max_mbs_over_qsa, dm / q) if math.isfinite(summary.max_mbs_over_qsa) else dm / q
                    )
                p.d_true[v] = float(dm)
                p.truth_model[v] = "mbs"
                summary.integrated += 1
            done += 1
            if progress:
                progress(done, total)
    summary.no_wind = sum(1 for p in passages if math.isnan(p.d_own))
    return summary


def _beta(b: np.ndarray, direction: int) -> np.ndarray:
    return np.abs(np.mod(b + (math.pi if direction < 0 else 0) + math.pi, 2 * math.pi) - math.pi)


def _daf(vtype: str, site: Site, vehicle: Vehicle, v: float) -> float:
    if site.kind != "tunnel_exit" or v <= 0:
        return 1.0
    from railwind_ros.monitoring.prediction import vehicle_dynamics
    from railwind_ros.physics.daf import predicted_daf

    f_n, zeta = vehicle_dynamics(vtype)
    return max(1.0, float(np.asarray(predicted_daf(f_n_hz=f_n, zeta=zeta, gust_length_m=site.gust_duration_m,
                                                   body_length_m=vehicle.body_length_m, speed_mps=np.array([v])))[0]))


def _qsa(vehicle: Vehicle, vtype: str, site: Site, p: PassageLog, v: float, g: np.ndarray, b: np.ndarray) -> float:
    """Largest quasi-static ratio (times the DAF at tunnel exits) over the exposure's gusts."""
    from railwind_ros.physics.qsa import wheel_unloading_in_wind

    d = wheel_unloading_in_wind(vehicle, g, np.full_like(g, v), yaw_rad=_beta(b, p.direction), ground=site.ground,
                                curve_radius_m=site.curve_radius_m, cant_m=site.cant_m,
                                coefficient_factor=site.correction.coefficient_factor(b)).d_static
    return float(np.max(np.asarray(d, dtype=float)) * _daf(vtype, site, vehicle, v))


def _mbs_batch(vtype: str, sites: dict[str, SiteLog], chunk: list[Any], summary: TruthSummary) -> np.ndarray:
    """Multibody runs of a chunk of (passage, speed) pairs on a common grid; max ratio over each exposure."""
    from railwind_ros.physics.mbs.integrate import LoadSeries, simulate
    from railwind_ros.physics.mbs.model import VehicleModel
    from railwind_ros.physics.mbs.params import MbsError, load_mbs_params
    from railwind_ros.physics.qsa import aerodynamic_forces, excess_centrifugal_acceleration_mps2
    from railwind_ros.physics.vehicle import load_vehicle

    vehicle = load_vehicle(vtype)
    ends = [_exposure_s(sites[p.site_id].site, p, v) for p, v, *_ in chunk]
    duration = MBS_LEAD_S + max(ends)
    grid = np.arange(0.0, duration + 1e-9, 0.5)
    values = np.zeros((len(chunk), grid.size, 4))
    speeds = np.zeros(len(chunk))
    accel = np.zeros(len(chunk))
    for k, (p, v, tt, g, b) in enumerate(chunk):
        site = sites[p.site_id].site
        x = tt + MBS_LEAD_S
        gi = np.interp(grid, x, g)
        bi = np.interp(grid, x, b)
        if site.kind == "tunnel_exit":  # inside the tunnel until the head reaches the site; then the wind rises over L
            run = np.clip((grid - MBS_LEAD_S) * v / site.gust_duration_m, 0.0, 1.0)
            gi = gi * 0.5 * (1 - np.cos(np.pi * run))
        fs, fl, mr = aerodynamic_forces(vehicle, gi, np.full_like(gi, max(v, 0.1)), yaw_rad=_beta(bi, p.direction),
                                        ground=site.ground, coefficient_factor=site.correction.coefficient_factor(bi))
        values[k, :, 0], values[k, :, 1], values[k, :, 2] = fs, fl, mr
        speeds[k] = max(v, 0.1)
        if math.isfinite(site.curve_radius_m):  # the QSA's convention: R < 0 is wind towards the inside
            accel[k] = float(excess_centrifugal_acceleration_mps2(vehicle, v, site.curve_radius_m, site.cant_m))
    model = VehicleModel(load_mbs_params(vtype))
    lo = MBS_LEAD_S
    hi = MBS_LEAD_S + np.asarray(ends)

    def integrate(idx: np.ndarray, step_s: float) -> np.ndarray:
        """Integrate ``idx`` in segments of ``MBS_SEGMENT_S``, each from the last state of the one
        before; a run whose windward wheel has lifted (D >= 1: a danger) leaves the batch early.
        Returns the largest ratio over each exposure (NaN: the run went non-finite)."""
        d_max = np.full(idx.size, -np.inf)
        active = np.arange(idx.size)
        state = None
        t_seg = 0.0
        while active.size and t_seg < grid[-1] - 1e-9:
            t_end = min(t_seg + MBS_SEGMENT_S, float(grid[-1]))
            sel = (grid >= t_seg - 1e-9) & (grid <= t_end + 1e-9)
            loads = LoadSeries(grid[sel] - t_seg, values[idx[active]][:, sel, :])
            # numpy floating-point events inside the model are counted and reported, not hidden
            old = np.seterrcall(lambda *_: _count_fp(summary))
            try:
                with np.errstate(over="call", invalid="call", divide="call"):
                    res = simulate(model, loads, speed_mps=speeds[idx[active]], duration_s=t_end - t_seg,
                                   lateral_accel_mps2=accel[idx[active]], step_s=step_s, output_dt_s=0.05,
                                   initial_state=state)
            finally:
                np.seterrcall(old)
            d = np.asarray(res.unloading_ratio, dtype=float).max(axis=2)  # (active, nt)
            t = np.asarray(res.time_s) + t_seg
            for j, k in enumerate(active):
                on = (t >= lo) & (t <= hi[idx[k]])
                if on.any():
                    d_max[k] = max(d_max[k], float(d[j, on].max()))
                if not np.all(np.isfinite(d[j])):
                    d_max[k] = np.nan
            state = np.asarray(res.state)[:, -1, :]
            keep = np.isfinite(d_max[active]) & (d_max[active] < WHEEL_LIFT_RATIO) & np.all(np.isfinite(state), axis=1)
            summary.wheel_lift += int(np.sum(np.isfinite(d_max[active]) & (d_max[active] >= WHEEL_LIFT_RATIO)))
            active, state = active[keep], state[keep]
            t_seg = t_end
        return d_max

    def solve(idx: np.ndarray) -> np.ndarray:
        """Run ``idx`` as one batch; if it diverges (a non-finite state or an integrator error), split
        it in halves, so only the passage that diverges is rerun with finer steps."""
        try:
            out = integrate(idx, 0.01)
            if np.all(np.isfinite(out)):
                return out
        except MbsError:
            pass
        if idx.size > 1:
            h = idx.size // 2
            return np.concatenate([solve(idx[:h]), solve(idx[h:])])
        for step in (0.005, 0.002):
            try:
                out = integrate(idx, step)
                if np.all(np.isfinite(out)):
                    return out
            except MbsError:
                continue
        summary.diverged += 1
        return np.array([np.inf])  # diverged even at 2 ms: an overturning-class event

    return solve(np.arange(len(chunk)))


def _count_fp(summary: TruthSummary) -> None:
    summary.fp_events += 1


def score(passages: list[PassageLog], restricted: dict[str, float], limit: float,
          sites: dict[str, SiteLog] | None = None) -> dict[str, dict[str, float | int]]:
    """The per-policy figures of the module docstring (``speed_taken_time_s`` only with the
    ``sites`` of the replay)."""
    out: dict[str, dict[str, float | int]] = {}
    for name, rt in restricted.items():
        restricted_n = missed = unjudged = 0
        for p in passages:
            level, speed = p.decisions.get(name, (0, math.inf))
            restricted_n += int(level >= STOP or (level >= RESTRICT and speed < p.speed_mps))
            d = p.ratio_at(p.run_speed(name))
            if math.isnan(d):
                unjudged += 1
            missed += int(d > limit)
        out[name] = {
            "restricted_time_s": rt,
            "trains_restricted": restricted_n,
            "missed_dangers": missed,
            "unjudged": unjudged,
        }
        if sites is not None:
            out[name]["speed_taken_time_s"] = sum(
                float(sum(log.speed_taken.get(name, []))) * log.period_s for log in sites.values()
            )
    return out


def danger_count(passages: list[PassageLog], limit: float) -> int:
    """Passages whose true ratio at their own speed exceeded the limit."""
    return sum(1 for p in passages if p.d_own > limit)


def passage_rows(passages: list[PassageLog], policies: list[str], limit: float) -> list[dict[str, object]]:
    """The per-passage table (``--passages``): SI units, one dict per passage."""
    rows = []
    for p in passages:
        r: dict[str, object] = {
            "site": p.site_id,
            "train": p.train_id,
            "vehicle": p.vehicle_type,
            "arrival_s": p.arrive_s,
            "speed_mps": p.speed_mps,
            "direction": p.direction,
            "gust_at_arrival_mps": p.gust_at_arrival_mps,
            "forecast_wind_mps": p.wind_at_arrival_mps,
            "d_true_own_speed": p.d_own,
            "danger": bool(p.d_own > limit),
        }
        for name in policies:
            level, _lim = p.decisions.get(name, (0, math.inf))
            v = p.run_speed(name)
            d = p.ratio_at(v)
            r[f"{name}_level"] = LEVEL_NAMES.get(level, str(level))
            r[f"{name}_run_speed_mps"] = 0.0 if v is None else v
            r[f"{name}_d_true"] = d
            r[f"{name}_truth"] = "stopped" if v is None else p.truth_model.get(round(v, 6), "")
            r[f"{name}_outcome"] = "unjudged" if math.isnan(d) else ("missed" if d > limit else "safe")
        rows.append(r)
    return rows


__all__ = [
    "QUALITY_OK",
    "CompareError",
    "PassageLog",
    "TruthSummary",
    "danger_count",
    "passage_rows",
    "replay",
    "score",
    "true_ratios",
]
