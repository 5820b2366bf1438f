"""What a report shows, read from a recorded run (no ROS needed: rosbags and the bag's types).

A run is a bag recorded by `railwind bag record` (what `make demo` writes under
``results/demo-<time>/``): gust estimates, predictions, operator alerts and diagnostics. The raw
anemometer readings and the train reports are the replay's input, so they come from the input bag
(``input_bag``), or from the run itself when it recorded them.

Everything here is in SI units and data time (seconds since the epoch, as the stamps are); the
figures convert to km/h and degrees.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from railwind_ros.errors import RailwindError

LEVELS = ("NORMAL", "ADVISORY", "RESTRICT", "STOP")
RAW_STATUS = ("OK", "SUSPECT", "FAILED", "REJECTED")
DIAG_LEVELS = ("OK", "WARN", "ERROR", "STALE")


class ReportError(RailwindError):
    """The run cannot be reported (missing or empty bag, nothing the report can show)."""


def _t(stamp: Any) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


@dataclass
class Warning_:  # noqa: N801 - the trailing underscore keeps it apart from the builtin Warning
    t: float
    train_id: str
    site_id: str
    level: int
    predicted_ratio: float
    limit_ratio: float
    speed_limit_mps: float
    reason: str
    fail_safe: bool
    policy: str
    cleared: bool
    level_since: float
    held_until: float
    train_speed_mps: float
    direction: int
    arrival: float
    signed: bool


@dataclass
class Run:
    """The arrays of one run (each a dict of numpy arrays or a list of records)."""

    path: Path
    input_bag: Path | None
    site_id: str = ""
    gust: dict[str, np.ndarray] = field(default_factory=dict)
    predictions: dict[str, np.ndarray] = field(default_factory=dict)
    prediction_trains: list[str] = field(default_factory=list)
    vehicle_types: list[str] = field(default_factory=list)
    warnings: list[Warning_] = field(default_factory=list)
    off_clock_warnings: int = 0
    raw: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    approaches: list[dict[str, Any]] = field(default_factory=list)
    diagnostics: dict[str, list[tuple[float, int, str]]] = field(default_factory=dict)
    topics: dict[str, int] = field(default_factory=dict)
    ingest_counts: dict[str, dict[str, str]] = field(default_factory=dict)  # last ingest counters per sensor
    site_file: str = ""  # site file (name or path) for the characteristic wind curve; "": by site_id

    def train_ends(self) -> dict[str, float]:
        """When each train stopped being a concern: its first ``passed`` report, else its last prediction."""
        ends: dict[str, float] = {}
        if self.predictions:
            for train, t in zip(self.prediction_trains, self.predictions["t"], strict=True):
                ends[train] = max(ends.get(train, -math.inf), float(t))
        passed: dict[str, float] = {}
        for a in self.approaches:
            if a["passed"] and a["train_id"] not in passed:
                passed[a["train_id"]] = a["t"]
        ends.update(passed)
        return ends

    @property
    def t0(self) -> float:
        ts = [a[0] for a in (self.gust.get("t"), *(r["t"] for r in self.raw.values())) if a is not None and a.size]
        return float(min(ts)) if ts else 0.0

    @property
    def t1(self) -> float:
        ts = [a[-1] for a in (self.gust.get("t"), *(r["t"] for r in self.raw.values())) if a is not None and a.size]
        return float(max(ts)) if ts else 1.0


def _messages(bag: Path, topics: set[str] | None = None) -> Any:
    from railwind_ros.bag.player import open_reader
    from railwind_ros.typestore import bag_typestore

    reader = open_reader(bag)
    store = bag_typestore(reader.connections)  # a recording of an older railwind reads as it was written
    try:
        for conn, _t, raw in reader.messages():
            if topics is not None and conn.topic not in topics:
                continue
            yield conn.topic, conn.msgtype, store.deserialize_cdr(raw, conn.msgtype)
    finally:
        reader.close()


def _arrays(records: list[tuple], names: tuple[str, ...]) -> dict[str, np.ndarray]:
    if not records:
        return {}
    cols = list(zip(*records, strict=True))
    return {n: np.asarray(c, dtype=float) for n, c in zip(names, cols, strict=True)}


GUST_FIELDS = ("t", "gust_3s_mps", "spatial_average_mps", "instantaneous_max_mps", "direction_from_north_cw_rad",
               "crosswind_mps", "beta_w_rad", "samples_used", "sensors_total", "sensors_reporting", "quality")
PRED_FIELDS = ("t", "train_speed_mps", "wind_speed_mps", "beta_w_rad", "d_static", "daf", "d_dynamic",
               "limit_ratio", "safe_speed_mps", "method", "gust_quality", "gust_now_mps", "forecast_gust_mps")


def load_run(path: str | Path, input_bag: str | Path | None = None) -> Run:
    """Read a recorded run (and the raw wind and train reports from ``input_bag``)."""
    path = Path(path)
    if not path.exists():
        raise ReportError(f"{path}: no such run (a bag folder or .mcap written by `railwind bag record` / `make demo`)")
    run = Run(path=path, input_bag=Path(input_bag) if input_bag else None)
    gust, pred, ptrain, vtypes = [], [], [], []
    raw: dict[str, list[tuple[float, float, float, int]]] = defaultdict(list)
    diag: dict[str, list[tuple[float, int, str]]] = defaultdict(list)
    all_warnings: list[Warning_] = []
    counts: dict[str, int] = defaultdict(int)

    def take(topic: str, msgtype: str, m: Any, *, recorded: bool = True) -> None:
        if recorded:
            counts[topic] += 1
        short = msgtype.rsplit("/", 1)[-1]
        if short == "GustEstimate":
            run.site_id = run.site_id or m.site_id
            gust.append((_t(m.header.stamp), *(float(getattr(m, f)) for f in GUST_FIELDS[1:])))
        elif short == "WheelUnloadingPrediction":
            pred.append((_t(m.header.stamp), *(float(getattr(m, f)) for f in PRED_FIELDS[1:])))
            ptrain.append(m.train_id)
            vtypes.append(m.vehicle_type)
        elif short == "WheelUnloadingWarning":
            all_warnings.append(Warning_(
                _t(m.header.stamp), m.train_id, m.site_id, int(m.level), float(m.predicted_ratio),
                float(m.limit_ratio), float(m.recommended_speed_limit_mps), m.reason, bool(m.fail_safe), m.policy,
                bool(getattr(m, "cleared", False)), _t(m.level_since) if hasattr(m, "level_since") else math.nan,
                _t(m.held_until) if hasattr(m, "held_until") else 0.0, float(getattr(m, "train_speed_mps", math.nan)),
                int(getattr(m, "direction", 0)), _t(m.arrival) if hasattr(m, "arrival") else 0.0,
                bool(getattr(getattr(m, "auth", None), "sequence", 0))))
        elif short == "AnemometerReading":
            raw[m.sensor_id].append((_t(m.header.stamp), float(m.speed_mps), float(m.direction_from_north_cw_rad),
                                     int(m.status)))
        elif short == "TrainApproach":
            run.approaches.append({"t": _t(m.header.stamp), "train_id": m.train_id, "vehicle_type": m.vehicle_type,
                                   "speed_mps": float(m.speed_mps), "eta_s": float(m.eta_s),
                                   "direction": int(m.direction), "passed": bool(m.passed)})
        elif short == "DiagnosticArray":
            t = _t(m.header.stamp)
            for st in m.status:
                lvl = st.level if isinstance(st.level, int) else int.from_bytes(bytes(st.level), "little")
                diag[st.name].append((t, int(lvl), st.message))
                if st.name.startswith("railwind ingest: "):
                    run.ingest_counts[st.hardware_id or st.name] = {kv.key: kv.value for kv in st.values}

    for topic, msgtype, m in _messages(path):
        take(topic, msgtype, m)
    if run.input_bag is not None and not raw:
        if not run.input_bag.exists():
            raise ReportError(f"{run.input_bag}: input bag not found")
        for topic, msgtype, m in _messages(run.input_bag):
            if msgtype.endswith(("AnemometerReading", "TrainApproach")):
                take(topic, msgtype, m, recorded=False)
    if not gust and not all_warnings and not raw:
        raise ReportError(f"{path}: no gust estimate, warning or anemometer reading in the run")
    if raw and gust:  # estimates of the silence watchdog may carry the wall clock: keep the data span
        lo_r = min(v[0][0] for v in raw.values()) - 3600.0
        hi_r = max(v[-1][0] for v in raw.values()) + 3600.0
        gust = [g for g in gust if lo_r <= g[0] <= hi_r]
    elif gust:
        good = [g[0] for g in gust if g[GUST_FIELDS.index("samples_used")] > 0]
        if good:
            gust = [g for g in gust if min(good) - 3600.0 <= g[0] <= max(good) + 3600.0]
    gust.sort(key=lambda g: g[0])
    run.gust = _arrays(gust, GUST_FIELDS)
    run.predictions = _arrays(pred, PRED_FIELDS)
    run.prediction_trains, run.vehicle_types = ptrain, vtypes
    run.raw = {k: _arrays(v, ("t", "speed_mps", "direction_rad", "status")) for k, v in sorted(raw.items())}
    # Warnings are stamped in data time; keep those within the run's data span (a warning stamped by
    # a wall clock far from the data would squash the time axes) and count the others.
    lo, hi = run.t0 - 3600.0, run.t1 + 3600.0
    run.warnings = sorted((w for w in all_warnings if lo <= w.t <= hi), key=lambda w: w.t)
    run.off_clock_warnings = len(all_warnings) - len(run.warnings)
    run.diagnostics = dict(sorted(diag.items()))
    run.topics = dict(sorted(counts.items()))
    return run


def level_intervals(warnings: list[Warning_], t_end: float,
                    ends: dict[str, float] | None = None) -> dict[str, list[tuple[float, float, int]]]:
    """Per train, the intervals ``(start, end, level)`` during which each alert's level was in force:
    until the train's next alert, its cleared alert, its end in ``ends`` (when it passed, or its
    last prediction), or ``t_end``."""
    by_train: dict[str, list[Warning_]] = defaultdict(list)
    for w in warnings:
        by_train[w.train_id].append(w)
    ends = ends or {}
    out: dict[str, list[tuple[float, float, int]]] = {}
    for train, ws in by_train.items():
        ws.sort(key=lambda w: w.t)
        last = ends.get(train, t_end)
        spans = []
        for i, w in enumerate(ws):
            if w.cleared:
                break
            end = ws[i + 1].t if i + 1 < len(ws) else max(last, w.t)
            if end > w.t:
                spans.append((w.t, end, w.level))
        out[train] = spans
    return out


def site_level(warnings: list[Warning_], t_end: float,
               ends: dict[str, float] | None = None) -> list[tuple[float, float, int]]:
    """Intervals of the highest level in force for any train: the site's warning level over time."""
    edges = []
    for spans in level_intervals(warnings, t_end, ends).values():
        for a, b, lvl in spans:
            if lvl > 0:
                edges.append((a, b, lvl))
    if not edges:
        return []
    e = np.asarray(edges, dtype=float)
    cuts = np.unique(e[:, :2])
    mids = 0.5 * (cuts[:-1] + cuts[1:])
    inside = (e[None, :, 0] <= mids[:, None]) & (mids[:, None] < e[None, :, 1])
    lv = np.where(inside, e[None, :, 2], 0.0).max(axis=1).astype(int)
    out: list[tuple[float, float, int]] = []
    for a, b, lvl in zip(cuts[:-1], cuts[1:], lv, strict=True):
        if lvl == 0:
            continue
        if out and out[-1][2] == lvl and out[-1][1] == a:
            out[-1] = (out[-1][0], float(b), int(lvl))
        else:
            out.append((float(a), float(b), int(lvl)))
    return out


def worst_per_train(warnings: list[Warning_]) -> list[Warning_]:
    """Each train's alert with the highest level (then highest ratio), by train id."""
    best: dict[str, Warning_] = {}
    for w in warnings:
        if w.cleared and w.train_id in best:
            continue
        key = (w.level, w.predicted_ratio if math.isfinite(w.predicted_ratio) else -1.0)
        cur = best.get(w.train_id)
        if cur is None or key > (cur.level, cur.predicted_ratio if math.isfinite(cur.predicted_ratio) else -1.0):
            best[w.train_id] = w
    return [best[k] for k in sorted(best)]
