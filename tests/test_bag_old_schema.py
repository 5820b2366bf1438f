"""A recording made by an older railwind (a railwind type without a field added since) reads as it
was written: the readers take the bag's own embedded definition (typestore.bag_typestore)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from railwind_ros.monitoring.alert_audit import audit
from railwind_ros.typestore import bag_typestore, msg_dir, railwind_types, typestore

WARNING = "railwind_msgs/msg/WheelUnloadingWarning"
PREDICTION = "railwind_msgs/msg/WheelUnloadingPrediction"
T0 = 1_768_467_600


def _without(typename: str, field_line: str) -> object:
    """The store of a railwind from before ``field_line`` was added to ``typename`` (the field's
    line and its continued comment taken out of today's .msg file)."""
    path = msg_dir() / f"{typename.rsplit('/', 1)[1]}.msg"
    lines = path.read_text(encoding="utf-8").splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith(field_line))
    j = i + 1
    while j < len(lines) and lines[j].startswith(" " * 20):
        j += 1
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg("\n".join(lines[:i] + lines[j:]) + "\n", typename))
    store.register({k: v for k, v in railwind_types().items() if k != typename})
    return store


def _old_bag(out: Path, typename: str, field_line: str, topic: str, values: list[dict[str, object]]) -> None:
    store = _without(typename, field_line)
    tm = store.types["builtin_interfaces/msg/Time"]
    header = store.types["std_msgs/msg/Header"]
    auth = store.types["railwind_msgs/msg/Auth"](source_id="", sequence=0, signed_at=tm(sec=0, nanosec=0), key_id="",
                                                 mac=np.zeros(0, dtype=np.uint8))
    cls = store.types[typename]
    w = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    w.open()
    conn = w.add_connection(topic, typename, typestore=store)
    def default(kind_detail: tuple[object, object]) -> object:
        kind, detail = kind_detail
        if getattr(kind, "name", "") == "NAME":  # a nested type: here only builtin_interfaces/Time
            return tm(sec=T0, nanosec=0)
        base = detail[0]  # type: ignore[index]
        return "" if base == "string" else False if base == "bool" else 0.0 if base.startswith("float") else 0

    for k, v in enumerate(values):
        fields = {f: default(t) for f, t in store.fielddefs[typename][1] if f not in ("header", "auth")}
        fields.update(v)
        t = T0 + int(fields.pop("_t", 10 * k))  # type: ignore[call-overload]
        m = cls(header=header(stamp=tm(sec=t, nanosec=0), frame_id="field_test"), auth=auth, **fields)
        w.write(conn, (T0 + 10 * k) * 1_000_000_000, bytes(store.serialize_cdr(m, typename)))
    w.close()


def test_a_prediction_recording_from_before_the_steady_factor_reads_as_written(tmp_path: Path) -> None:
    from railwind_ros.bag.player import open_bag
    from railwind_ros.report.data import _messages

    bag = tmp_path / "old-predictions"
    rows = [{"train_id": "OLD1", "site_id": "field_test", "vehicle_type": "e233", "train_speed_mps": 22.0,
             "d_static": 0.8, "daf": 1.0, "d_dynamic": 0.8 + 0.01 * k, "limit_ratio": 0.9, "safe_speed_mps": 30.0}
            for k in range(3)]
    _old_bag(bag, PREDICTION, "float64 steady_factor", "/field_test/predictions", rows)
    with open_bag(bag) as b:
        assert bag_typestore(b.connections) is not typestore()  # the bag's definition differs from ours
        raws = [raw for _c, _t, raw in b.messages()]
    # today's definition cannot read the old bytes: every field after daf is shifted (rosbags refuses
    # the string it then meets, or would read other numbers)
    try:
        wrong = typestore().deserialize_cdr(raws[1], PREDICTION)
    except Exception:
        wrong = None
    assert wrong is None or wrong.d_dynamic != pytest.approx(0.81)
    got = [m for _topic, _type, m in _messages(bag)]  # what `railwind report` reads
    assert [(m.train_id, m.d_dynamic, m.limit_ratio, m.safe_speed_mps) for m in got] == [
        ("OLD1", pytest.approx(0.8 + 0.01 * k), 0.9, 30.0) for k in range(3)]
    assert not hasattr(got[0], "steady_factor")


def test_an_alert_recording_from_before_the_resend_field_reads_as_written(tmp_path: Path) -> None:
    from railwind_ros.commands.demo import read_topics

    bag = tmp_path / "old-alerts"
    common = {"site_id": "field_test", "train_id": "OLD1", "predicted_ratio": 0.95, "limit_ratio": 0.9,
              "recommended_speed_limit_mps": 12.5, "reason": "old", "policy": "railwind", "train_speed_mps": 22.0,
              "direction": 1}
    _old_bag(bag, WARNING, "bool resend", "/railwind/alerts",
             [{**common, "level": 2, "_t": 0}, {**common, "level": 2, "_t": 0},  # a decision and its re-send
              {**common, "level": 0, "cleared": True, "_t": 20}])
    alerts = read_topics(bag, {"/railwind/alerts"})["/railwind/alerts"]
    assert [(a.train_id, a.level, a.cleared, a.train_speed_mps) for a in alerts] == [
        ("OLD1", 2, False, 22.0), ("OLD1", 2, False, 22.0), ("OLD1", 0, True, 22.0)]
    assert not hasattr(alerts[0], "resend") and math.isfinite(alerts[0].predicted_ratio)
    # the audit reads it the old way: the repeated alert is a re-send by equality
    v = audit(alerts, [], (T0, T0 + 100))
    assert len(v.trains["OLD1"].decisions) == 1 and v.trains["OLD1"].cleared


def test_a_recording_of_this_railwind_reads_with_the_shared_store(tmp_path: Path) -> None:
    from railwind_ros.bag.generate import TRAINS_QOS, BagOut

    out = tmp_path / "new"
    with BagOut(out, overwrite=False) as b:
        b.write("/trains/approach", "TrainApproach", T0 * 1_000_000_000, TRAINS_QOS,
                header=b.header(T0 * 1_000_000_000, "signalling"), train_id="N1", vehicle_type="e233",
                site_id="field_test", speed_mps=20.0, eta_s=60.0, direction=1, passed=False, length_m=0.0)
    from railwind_ros.bag.player import open_bag

    with open_bag(out) as bag:
        assert bag_typestore(bag.connections) is typestore()
