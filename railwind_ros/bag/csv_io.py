"""Anemometer CSV logs <-> bags of ``railwind_msgs/msg/AnemometerReading``.

``from-csv`` reads a log as loggers write it: one time column (ISO 8601, naive = UTC, or
seconds: epoch seconds when above 1e8, otherwise seconds after ``start_time``), one speed column
per sensor (``speed_columns``) or one pair of horizontal components per sonic
(``vectors``: speed = hypot(Ux, Uy); direction unknown, NaN, because a sonic's coordinate
frame is not in the file), and optionally one direction column per speed column (wind FROM,
degrees clockwise from north, or radians). Speeds in m/s, km/h, knots or mph are converted to
m/s. Empty, ``NaN``/``NAN`` cells and negative or non-finite speeds are not written; they are
counted per sensor in the returned :class:`CsvImport`. Numbers are read strictly (no underscores,
``inf`` or non-ASCII digits: a one-line error naming the column); a direction outside [0, 360] deg
is refused, written as NaN (unknown) and counted, never wrapped; times must lie in 1970-2106 and
are stored past 2038 correctly (:mod:`railwind_ros.monitoring.stamps`). The bag is written by
:class:`railwind_ros.bag.recorder.BagWriter` (zstd chunks with real CRCs).

``to-csv`` writes any topic of railwind or standard types as one row per message with its
fields flattened (``header.stamp`` as ISO 8601 UTC), or, with ``wide=True`` for
``AnemometerReading``, one row per time stamp with ``<sensor>_speed_mps`` and
``<sensor>_direction_deg`` columns, which ``from-csv`` reads back.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import re
from dataclasses import dataclass, field
from datetime import UTC, datetime
from decimal import Decimal
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from railwind_ros.errors import RailwindError
from railwind_ros.monitoring.stamps import ERA_S, NS_PER_S, split_ns, stamp_ns

if TYPE_CHECKING:
    from collections.abc import Sequence

    from railwind_ros.monitoring.site import Site

#: Speed unit -> factor to m/s. km/h exact; 1 knot = 1852 m / 3600 s and 1 mph = 1609.344 m / 3600 s
#: (international nautical mile and international mile, exact by definition).
SPEED_UNITS: dict[str, float] = {
    "m/s": 1.0,
    "mps": 1.0,
    "km/h": 1000.0 / 3600.0,
    "kmh": 1000.0 / 3600.0,
    "kph": 1000.0 / 3600.0,
    "knots": 1852.0 / 3600.0,
    "kn": 1852.0 / 3600.0,
    "kt": 1852.0 / 3600.0,
    "mph": 1609.344 / 3600.0,
}
DIRECTION_UNITS = ("deg", "rad")
READING_TYPE = "railwind_msgs/msg/AnemometerReading"
_MAX_SECONDS = Decimal(ERA_S)
_MISSING = {"", "nan", "NaN", "NAN", "-nan", "NA", "N/A", "null", "None", "-9999", "-9999.0"}


class CsvError(RailwindError):
    """A CSV file or option is unusable, or a bag cannot be written as CSV."""


@dataclass(frozen=True)
class CsvSpec:
    """How to read an anemometer CSV (see the module docstring)."""

    speed_columns: tuple[str, ...] = ()
    direction_columns: tuple[str, ...] = ()
    vectors: tuple[tuple[str, str], ...] = ()
    time_column: str | None = None  # default: "time_utc" if present, else the first column
    unit: str = "m/s"
    direction_unit: str = "deg"
    sensor_ids: tuple[
        str, ...
    ] = ()  # default: the site's ids (if the count matches), else column names
    heights_m: tuple[float, ...] = ()  # default: the site's anemometer heights, else NaN
    site_id: str | None = None  # default: the site's id, else "csv"
    topic: str | None = None  # default: the site's raw topic, else /<site_id>/wind/raw
    start_time: str = "1970-01-01T00:00:00Z"  # origin of relative-seconds time columns


@dataclass
class CsvImport:
    """What ``from-csv`` did."""

    rows: int
    messages: int
    topic: str
    site_id: str
    sensors: tuple[str, ...]
    skipped_missing: dict[str, int] = field(default_factory=dict)
    skipped_invalid: dict[str, int] = field(default_factory=dict)
    start_utc: str = ""
    end_utc: str = ""
    invalid_direction: dict[str, int] = field(default_factory=dict)  # outside [0, 360] deg: written as NaN


def parse_time(
    values: Sequence[str], *, start_time: str = "1970-01-01T00:00:00Z", where: str = ""
) -> np.ndarray:
    """Time column -> int64 ns since the epoch.

    Raises:
        CsvError: a value is neither ISO 8601 nor a number, or the column mixes both.
    """

    def iso(v: str, row: int) -> int:
        try:
            d = datetime.fromisoformat(v.strip())
        except (ValueError, OverflowError):
            raise CsvError(
                f"{where}: row {row}: time {v!r} is neither ISO 8601 nor seconds"
            ) from None
        if d.tzinfo is None:
            d = d.replace(tzinfo=UTC)
        delta = d - datetime(1970, 1, 1, tzinfo=UTC)
        return (delta.days * 86400 + delta.seconds) * 1_000_000_000 + delta.microseconds * 1000

    if not values:
        return np.zeros(0, dtype=np.int64)
    # decimal, not float: epoch seconds in float64 lose the nanoseconds
    secs = [Decimal(v.strip()) for v in values] if all(_NUMBER.match(v.strip()) for v in values) else None
    if secs is not None:
        if not all(x.is_finite() and abs(x) < _MAX_SECONDS for x in secs):
            raise CsvError(f"{where}: time column holds values outside 1970-2106 (or non-finite)")
        ns_list = [int((x * 1_000_000_000).to_integral_value()) for x in secs]
        if min(secs) <= Decimal("1e8"):
            origin = iso(start_time, 0)
            ns_list = [origin + n for n in ns_list]
        out = ns_list
    else:
        out = [iso(v, i + 2) for i, v in enumerate(values)]
    bad = next((i for i, n in enumerate(out) if not 0 <= n < ERA_S * NS_PER_S), None)
    if bad is not None:
        raise CsvError(f"{where}: row {bad + 2}: time {values[bad].strip()[:40]!r} is outside 1970-2106, "
                       "the range a ROS time stamp can carry")
    return np.array(out, dtype=np.int64)


#: A CSV number: optional sign, digits with an optional fraction, optional exponent. Python's
#: ``float`` also takes underscores (``1_5.5``), ``inf``, ``infinity`` and non-ASCII digits: refused.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]{1,3})?\Z")


def _num(v: str) -> float:
    """A cell as a float; NaN for a missing-value marker.

    Raises:
        ValueError: the cell is not a plain decimal number (see ``_NUMBER``).
    """
    v = v.strip()
    if v in _MISSING:
        return math.nan
    if not _NUMBER.match(v):
        raise ValueError(f"{v[:30]!r} is not a number")
    return float(v)  # may be inf for 1e999: then counted as invalid, never written


def read_csv_columns(path: str | Path) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a CSV file.

    Raises:
        CsvError: missing, unreadable or empty file, or ragged rows.
    """
    p = Path(path)
    if not p.is_file():
        raise CsvError(f"{p}: no such file")
    try:
        with p.open(newline="", encoding="utf-8-sig") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise CsvError(f"{p}: cannot read as CSV: {exc}") from None
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise CsvError(f"{p}: empty CSV file")
    header = [h.strip() for h in rows[0]]
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise CsvError(f"{p}: row {i} has {len(r)} fields, the header {len(header)}")
    return header, rows[1:]


def csv_to_bag(
    csv_path: str | Path,
    out: str | Path,
    spec: CsvSpec,
    *,
    site: Site | None = None,
    overwrite: bool = False,
    compression: str = "zstd",
) -> CsvImport:
    """Convert an anemometer CSV log into a bag of AnemometerReading messages.

    Raises:
        CsvError: unknown column, option mismatch, bad unit, unparsable value, nothing to write.
        RecorderError: the output exists or cannot be written.
    """
    from railwind_ros.bag.generate import READINGS_QOS
    from railwind_ros.bag.recorder import BagWriter
    from railwind_ros.typestore import typestore, unsigned_auth

    p = Path(csv_path)
    if spec.unit not in SPEED_UNITS:
        raise CsvError(f"unknown speed unit {spec.unit!r}; use one of {', '.join(SPEED_UNITS)}")
    if spec.direction_unit not in DIRECTION_UNITS:
        raise CsvError(f"unknown direction unit {spec.direction_unit!r}; use deg or rad")
    header, rows = read_csv_columns(p)
    if not spec.speed_columns and not spec.vectors:
        raise CsvError(
            f"{p}: name the speed columns (--columns) or sonic components (--vector Ux,Uy); "
            f"columns are {', '.join(header)}"
        )
    if spec.direction_columns and len(spec.direction_columns) != len(spec.speed_columns):
        raise CsvError(
            f"{len(spec.direction_columns)} direction columns for {len(spec.speed_columns)} speed columns"
        )
    tcol = spec.time_column or ("time_utc" if "time_utc" in header else header[0])
    needed = [
        tcol,
        *spec.speed_columns,
        *spec.direction_columns,
        *(c for v in spec.vectors for c in v),
    ]
    for c in needed:
        if c not in header:
            raise CsvError(f"{p}: no column {c!r}; columns are {', '.join(header)}")
    col = {h: i for i, h in enumerate(header)}
    n_sensors = len(spec.speed_columns) + len(spec.vectors)
    default_ids = [*spec.speed_columns, *(ux for ux, _ in spec.vectors)]
    if spec.sensor_ids:
        ids = list(spec.sensor_ids)
    elif site is not None and len(site.anemometers) == n_sensors:
        ids = list(site.sensor_ids)
    else:
        ids = default_ids
    if len(ids) != n_sensors:
        raise CsvError(f"{len(ids)} sensor ids for {n_sensors} sensors (speed columns + vectors)")
    if len(set(ids)) != len(ids):
        raise CsvError(f"sensor ids must be unique, got {ids}")
    if spec.heights_m:
        if len(spec.heights_m) != n_sensors:
            raise CsvError(f"{len(spec.heights_m)} heights for {n_sensors} sensors")
        heights = list(spec.heights_m)
    elif site is not None:
        by_id = {a.sensor_id: a.height_m for a in site.anemometers}
        missing = [i for i in ids if i not in by_id]
        if missing:
            raise CsvError(
                f"sensor ids {missing} are not anemometers of site {site.site_id} ({list(by_id)})"
            )
        heights = [by_id[i] for i in ids]
    else:
        heights = [math.nan] * n_sensors
    site_id = spec.site_id or (site.site_id if site is not None else "csv")
    topic = spec.topic or (site.raw_topic if site is not None else f"/{site_id}/wind/raw")

    t_ns = parse_time([r[col[tcol]] for r in rows], start_time=spec.start_time, where=str(p))
    factor = SPEED_UNITS[spec.unit]

    def column(name: str) -> np.ndarray:
        try:
            return np.array([_num(r[col[name]]) for r in rows])
        except ValueError as exc:
            raise CsvError(f"{p}: column {name!r}: {exc}") from None

    speeds, dirs = [], []
    bad_dirs: dict[str, int] = dict.fromkeys(ids, 0)
    for k, c in enumerate(spec.speed_columns):
        speeds.append(column(c) * factor)
        if spec.direction_columns:
            d = column(spec.direction_columns[k])
            full = 360.0 if spec.direction_unit == "deg" else 2 * math.pi
            with np.errstate(invalid="ignore"):
                bad = np.isfinite(d) & ~((d >= 0.0) & (d <= full))  # refused, never wrapped
            bad_dirs[ids[k]] = int(bad.sum())
            d = np.where(bad, math.nan, d)
            d = np.radians(d) if spec.direction_unit == "deg" else d
            dirs.append(np.where(d >= 2 * math.pi, 0.0, d))  # 360 deg is north
        else:
            dirs.append(np.full(len(rows), math.nan))
    for ux, uy in spec.vectors:
        speeds.append(np.hypot(column(ux), column(uy)) * factor)
        dirs.append(np.full(len(rows), math.nan))

    store = typestore()
    reading_t: Any = store.types[READING_TYPE]
    header_t = store.types["std_msgs/msg/Header"]
    time_t = store.types["builtin_interfaces/msg/Time"]
    auth = unsigned_auth(store)
    result = CsvImport(
        len(rows),
        0,
        topic,
        site_id,
        tuple(ids),
        skipped_missing=dict.fromkeys(ids, 0),
        skipped_invalid=dict.fromkeys(ids, 0),
        invalid_direction=bad_dirs,
    )
    order = np.argsort(t_ns, kind="stable")
    with BagWriter(out, compression=compression, overwrite=overwrite, flush_interval_s=3600.0) as w:
        cid = w.add_topic(topic, READING_TYPE, qos=[READINGS_QOS])
        for r in order:
            ns = int(t_ns[r])
            sec, nsec = split_ns(ns)  # past 2038 too (railwind_ros.monitoring.stamps)
            stamp = time_t(sec=sec, nanosec=nsec)
            for i, sid in enumerate(ids):
                v = float(speeds[i][r])
                if math.isnan(v):
                    result.skipped_missing[sid] += 1
                    continue
                if not math.isfinite(v) or v < 0:
                    result.skipped_invalid[sid] += 1
                    continue
                dir_rad = float(dirs[i][r])
                msg = reading_t(
                    header=header_t(stamp=stamp, frame_id=sid),
                    site_id=site_id,
                    sensor_id=sid,
                    speed_mps=v,
                    direction_from_north_cw_rad=dir_rad if math.isfinite(dir_rad) else math.nan,
                    height_m=float(heights[i]),
                    status=reading_t.STATUS_OK,
                    status_detail="",
                    auth=auth,
                )
                w.write(cid, ns, bytes(store.serialize_cdr(msg, READING_TYPE)))
                result.messages += 1
    if result.messages == 0:
        if Path(out).exists():
            _remove(Path(out))
        raise CsvError(f"{p}: no valid sample in the chosen columns (all missing or invalid)")
    result.start_utc, result.end_utc = _iso(int(t_ns.min())), _iso(int(t_ns.max()))
    return result


def _remove(p: Path) -> None:
    import shutil

    shutil.rmtree(p) if p.is_dir() else p.unlink()


def _iso(ns: int) -> str:
    s, rem = divmod(ns, 1_000_000_000)
    d = datetime.fromtimestamp(s, tz=UTC).replace(microsecond=rem // 1000)
    return d.isoformat(timespec="microseconds").replace("+00:00", "Z")


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if dataclasses.is_dataclass(value):
        # rosbags types annotate constants as the string "ClassVar[...]", which dataclasses keeps
        fields = [
            f.name for f in dataclasses.fields(value) if not str(f.type).startswith("ClassVar")
        ]
        if set(fields) == {"sec", "nanosec"}:  # builtin_interfaces Time / Duration
            is_time = type(value).__name__.endswith("Time")
            t: Any = value  # a message instance (is_dataclass narrows it to instance-or-class)
            ns = stamp_ns(t.sec, t.nanosec) if is_time else t.sec * 1_000_000_000 + t.nanosec
            out[prefix] = _iso(ns) if prefix.endswith("stamp") else ns / 1e9
            return
        for name in fields:
            _flatten(f"{prefix}.{name}" if prefix else name, getattr(value, name), out)
        return
    if isinstance(value, np.ndarray):
        out[prefix] = " ".join(
            repr(float(x)) if value.dtype.kind == "f" else str(x) for x in value.ravel()
        )
    elif isinstance(value, list):
        out[prefix] = " ".join(str(x) for x in value)
    elif isinstance(value, float):
        out[prefix] = repr(value)
    else:
        out[prefix] = value


def bag_to_csv(
    bag: str | Path, out: str | Path, *, topic: str | None = None, wide: bool = False
) -> int:
    """Write one topic of a bag as CSV; return the number of data rows.

    Args:
        bag: bag folder or ``.mcap`` file.
        out: CSV file to write (``-`` for stdout).
        topic: which topic (may be omitted when the bag has one).
        wide: AnemometerReading only: one row per stamp, speed and direction columns per sensor.

    Raises:
        CsvError: topic missing or ambiguous, type unknown, ``wide`` for another type.
        PlayerError: the bag cannot be opened.
    """
    import sys

    from rosbags.typesys import get_types_from_msg

    from railwind_ros.bag.player import open_bag
    from railwind_ros.typestore import bag_typestore

    with open_bag(bag) as b:
        store = bag_typestore(b.connections)  # a recording of an older railwind reads as it was written
        topics = sorted({c.topic for c in b.connections})
        if topic is None:
            if len(topics) != 1:
                raise CsvError(
                    f"{b.path}: the bag has {len(topics)} topics {topics}; choose one with --topic"
                )
            topic = topics[0]
        conns = [c for c in b.connections if c.topic == topic]
        if not conns:
            raise CsvError(f"{b.path}: no topic {topic!r}; topics are {topics}")
        typename = conns[0].msgtype
        if typename not in store.types:
            try:
                if not conns[0].msgdef.data.strip():
                    raise ValueError("no definition")
                store.register(get_types_from_msg(conns[0].msgdef.data, typename))
            except Exception:
                raise CsvError(
                    f"{b.path}: topic {topic}: unknown message type {typename!r} and no usable "
                    "definition in the bag"
                ) from None
        if wide and typename != READING_TYPE:
            raise CsvError(f"--wide is for {READING_TYPE} topics; {topic} is {typename}")
        if b.damage:
            print(f"[to-csv] warning: {b.damage}", file=sys.stderr)
        rows: list[dict[str, Any]] = []

        def decode(raw: bytes, t_ns: int) -> Any:
            try:
                return store.deserialize_cdr(raw, typename)
            except Exception as exc:
                raise CsvError(
                    f"{b.path}: topic {topic}: message at {_iso(t_ns)} cannot be decoded as "
                    f"{typename}: {exc}"
                ) from None

        if wide:
            table: dict[int, dict[str, Any]] = {}
            sensors: list[str] = []
            for _conn, t_ns, raw in b.messages(connections=conns):
                m = decode(raw, t_ns)
                ns = stamp_ns(m.header.stamp.sec, m.header.stamp.nanosec)
                if m.sensor_id not in sensors:
                    sensors.append(m.sensor_id)
                r = table.setdefault(ns, {"time_utc": _iso(ns)})
                r[f"{m.sensor_id}_speed_mps"] = repr(float(m.speed_mps))
                d = m.direction_from_north_cw_rad
                r[f"{m.sensor_id}_direction_deg"] = (
                    repr(round(math.degrees(d), 9)) if math.isfinite(d) else "nan"
                )
            columns = [
                "time_utc",
                *(f"{s}_{q}" for s in sensors for q in ("speed_mps", "direction_deg")),
            ]
            rows = [table[k] for k in sorted(table)]
        else:
            for _conn, t_ns, raw in b.messages(connections=conns):
                flat: dict[str, Any] = {"bag_time_utc": _iso(t_ns)}
                _flatten("", decode(raw, t_ns), flat)
                rows.append(flat)
            columns = list(rows[0]) if rows else ["bag_time_utc"]
    f = sys.stdout if str(out) == "-" else None
    try:
        fh = f or Path(out).open("w", newline="", encoding="utf-8")  # noqa: SIM115 - closed below unless stdout
    except OSError as exc:
        raise CsvError(f"{out}: cannot write: {exc.strerror}") from None
    try:
        w = csv.DictWriter(fh, fieldnames=columns, restval="", extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    finally:
        if f is None:
            fh.close()
    return len(rows)
