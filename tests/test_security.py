"""The EN 50159 defences of railwind_ros/monitoring/security.py, without ROS running: canonical encoding
(rclpy and rosbags objects agree), MAC, sequence, age bounds, key files."""

from __future__ import annotations

import math
import os
import struct
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railwind_ros.monitoring import security as S  # noqa: N812
from railwind_ros.typestore import msgtype, typestore

GUST = msgtype("GustEstimate")
WARN = msgtype("WheelUnloadingWarning")
NOW = 1_800_000_000 * 1_000_000_000


@pytest.fixture(scope="module")
def ring(tmp_path_factory) -> S.KeyRing:
    return S.generate_key_file(tmp_path_factory.mktemp("keys") / "keys")


def _gust(**kw) -> object:
    store = typestore()
    T = store.types  # noqa: N806
    hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=5, nanosec=7), frame_id="s")
    vals = {"site_id": "s", "gust_3s_mps": 20.0, "spatial_average_mps": 19.0, "instantaneous_max_mps": 25.0,
            "direction_from_north_cw_rad": 1.0, "crosswind_mps": 18.0, "beta_w_rad": 1.5, "window_s": 3.0,
            "samples_used": 30, "sensors_total": 3, "sensors_reporting": 3, "quality": 0, "quality_detail": "",
            "stats_window_s": 600.0, "mean_speed_mps": 12.0, "std_speed_mps": 2.0, "max_gust_3s_window_mps": 22.0}
    vals.update(kw)
    from railwind_ros.typestore import unsigned_auth

    return T[GUST](header=hdr, **vals, auth=unsigned_auth(store))


def test_sign_then_verify_accepts_once_and_refuses_the_replay(ring) -> None:
    m = S.Signer(ring, "gust@h").sign(_gust(), "/s/wind/gust", NOW, GUST)
    assert len(m.auth.mac) == 32
    assert m.auth.key_id == ring.active
    assert m.auth.sequence > 0
    v = S.Verifier(ring)
    assert v.check(m, "/s/wind/gust", NOW + 10**8) is None
    assert v.check(m, "/s/wind/gust", NOW + 10**8) == S.REPLAYED
    assert v.counts() == {"accepted": 1, **dict.fromkeys(S.REASONS, 0), S.REPLAYED: 1}


def test_a_sample_written_long_after_its_signature_is_refused_as_republished(ring) -> None:
    """The sequence is the signer's wall clock; DDS keeps the first write time in transient-local
    history, so written - sequence is about zero for genuine history of any age and large for a
    recording published again (issue 13)."""
    m = S.Signer(ring, "warning@h").sign(_gust(), "/t", NOW, GUST)
    seq = m.auth.sequence
    limit = int(S.REPUBLISH_MAX_S * 1e9)
    # history 50 min old, as a late joiner gets it: written when signed
    assert S.Verifier(ring, max_age_s=3600).check(m, "/t", NOW, written_ns=seq + 40_000) is None
    # a writer's clock behind the signer's (clock step): not a republication
    assert S.Verifier(ring).check(m, "/t", NOW, written_ns=seq - 10**12) is None
    assert S.Verifier(ring).check(m, "/t", NOW, written_ns=seq + limit) is None
    v = S.Verifier(ring, max_age_s=3600)
    assert v.check(m, "/t", NOW, written_ns=seq + limit + 1) == S.REPUBLISHED
    assert v.counts()[S.REPUBLISHED] == 1
    # a refused republication leaves no sequence behind: the genuine message is still accepted
    assert v.check(m, "/t", NOW, written_ns=seq) is None
    # a forgery is refused for its MAC first, whatever its write time
    m.gust_3s_mps = 1.0
    assert S.Verifier(ring).check(m, "/t", NOW, written_ns=seq + 10**12) == S.BAD_MAC


@pytest.mark.parametrize("field", ["gust_3s_mps", "quality", "site_id", "header.stamp.sec", "header.frame_id",
                                   "auth.sequence", "auth.source_id", "auth.signed_at.sec", "max_gust_3s_window_mps"])
def test_any_changed_field_breaks_the_mac(ring, field) -> None:
    m = S.Signer(ring, "gust@h").sign(_gust(), "/t", NOW, GUST)
    *path, leaf = field.split(".")
    obj = m
    for p in path:
        obj = getattr(obj, p)
    old = getattr(obj, leaf)
    setattr(obj, leaf, old + "x" if isinstance(old, str) else (old + 1 if isinstance(old, int) else old * 0.5))
    assert S.Verifier(ring).check(m, "/t", NOW) == S.BAD_MAC


def test_topic_type_key_and_unsigned(ring, tmp_path) -> None:
    m = S.Signer(ring, "gust@h").sign(_gust(), "/a/wind/gust", NOW, GUST)
    assert S.Verifier(ring).check(m, "/b/wind/gust", NOW) == S.BAD_MAC  # a message moved to another topic
    other = S.generate_key_file(tmp_path / "other")
    assert S.Verifier(other).check(m, "/a/wind/gust", NOW) == S.UNKNOWN_KEY
    impostor = S.KeyRing({ring.active: b"k" * 32}, ring.active)
    forged = S.Signer(impostor, "gust@h").sign(_gust(), "/a/wind/gust", NOW, GUST)
    assert S.Verifier(ring).check(forged, "/a/wind/gust", NOW) == S.BAD_MAC  # right key id, wrong key
    assert S.Verifier(ring).check(_gust(), "/a/wind/gust", NOW) == S.UNSIGNED


def test_age_bounds_far_future_far_past_and_sim_time_scale(ring) -> None:
    s, v = S.Signer(ring, "x"), S.Verifier(ring, max_age_s=30.0, max_ahead_s=5.0)
    assert v.check(s.sign(_gust(), "/t", NOW + 6 * 10**9, GUST), "/t", NOW) == S.FAR_FUTURE
    assert v.check(s.sign(_gust(), "/t", NOW - 31 * 10**9, GUST), "/t", NOW) == S.FAR_PAST
    assert v.check(s.sign(_gust(), "/t", NOW + 4 * 10**9, GUST), "/t", NOW) is None
    # a receiver whose clock runs at 100x (replay): 31 sim seconds is 0.31 wall seconds, accepted
    assert v.check(s.sign(_gust(), "/t", NOW - 31 * 10**9, GUST), "/t", NOW, scale=100.0) is None
    assert v.check(s.sign(_gust(), "/t", NOW - 3100 * 10**9, GUST), "/t", NOW, scale=100.0) == S.FAR_PAST
    # a rejected message leaves no trace: the next genuine one is accepted
    assert v.check(s.sign(_gust(), "/t", NOW, GUST), "/t", NOW) is None
    # no clock yet (sim time before the first /clock): MAC and sequence only, counted
    assert v.check(s.sign(_gust(), "/t", 1, GUST), "/t", None) is None
    assert v.unclocked == 1


def test_sequence_is_per_source_and_topic_and_survives_a_restart(ring) -> None:
    v = S.Verifier(ring)
    a = S.Signer(ring, "a")
    m1, m2 = (a.sign(_gust(), "/t", NOW, GUST) for _ in range(2))
    assert m2.auth.sequence > m1.auth.sequence
    x, y = a.sign(_gust(), "/t", NOW, GUST), a.sign(_gust(), "/t", NOW, GUST)
    assert v.check(y, "/t", NOW) is None
    assert v.check(x, "/t", NOW) == S.REPLAYED
    assert v.check(a.sign(_gust(), "/u", NOW, GUST), "/u", NOW) is None  # another topic: its own sequence
    restarted = S.Signer(ring, "a")  # no stored state: the sequence is seeded from the clock
    assert v.check(restarted.sign(_gust(), "/t", NOW, GUST), "/t", NOW) is None


def test_nan_is_canonical_and_a_key_rotation_keeps_old_signatures_valid(ring, tmp_path) -> None:
    quiet = struct.unpack(">d", bytes.fromhex("7ff8000000000001"))[0]
    assert math.isnan(quiet)
    a, b = _gust(beta_w_rad=math.nan), _gust(beta_w_rad=quiet)
    assert S.canonical(a, "/t", GUST) == S.canonical(b, "/t", GUST)
    assert S.canonical(_gust(beta_w_rad=0.0), "/t", GUST) != S.canonical(_gust(beta_w_rad=-0.0), "/t", GUST)
    path = tmp_path / "keys"
    first = S.generate_key_file(path)
    old = S.Signer(first, "n").sign(_gust(), "/t", NOW, GUST)
    rotated = S.generate_key_file(path, rotate=True)
    assert rotated.active != first.active
    assert set(rotated.keys) == {first.active, rotated.active}
    assert S.Verifier(rotated).check(old, "/t", NOW) is None
    assert S.Signer(rotated, "n").sign(_gust(), "/t", NOW, GUST).auth.key_id == rotated.active


def test_key_file_must_be_private_well_formed_and_is_never_overwritten(tmp_path) -> None:
    path = tmp_path / "cfg" / "keys"
    ring = S.generate_key_file(path)
    assert (path.stat().st_mode & 0o777) == 0o600
    assert len(ring.keys[ring.active]) == 32
    with pytest.raises(S.SecurityError, match="exists"):
        S.generate_key_file(path)
    os.chmod(path, 0o644)
    with pytest.raises(S.SecurityError, match="chmod 600"):
        S.load_keys(path)
    for text, msg in (("k1 abcd\n", "at least 16"), ("k1 zz\n", "hexadecimal"), ("# only a comment\n", "no key"),
                      (f"k1 {'00' * 32}\nk1 {'11' * 32}\n", "twice"), ("k1\n", "expected")):
        with pytest.raises(S.SecurityError, match=msg):
            S.parse_keys(text)
    with pytest.raises(S.SecurityError, match="no key file"):
        S.load_keys(tmp_path / "missing")
    assert S.ensure_key_file(tmp_path / "dev" / "keys").exists()


_f64 = st.floats(allow_nan=True, allow_infinity=True)
_text = st.text(max_size=20)


@pytest.mark.ros
@settings(max_examples=60, deadline=None)
@given(gust=_f64, beta=_f64, detail=_text, site=_text, samples=st.integers(0, 2**32 - 1),
       sec=st.integers(-(2**31), 2**31 - 1), level=st.integers(0, 255), policy=_text, cleared=st.booleans(),
       direction=st.integers(-128, 127))
def test_canonical_encoding_is_the_same_for_rclpy_and_rosbags_messages(gust, beta, detail, site, samples, sec, level,
                                                                        policy, cleared, direction) -> None:
    """Sign an rclpy message, send its CDR through rosbags and back: both verify, both encode equal."""
    from railwind_msgs.msg import GustEstimate, WheelUnloadingWarning
    from rclpy.serialization import deserialize_message, serialize_message

    ring = S.KeyRing({"k": b"\x01" * 32}, "k")
    store = typestore()
    g = GustEstimate(site_id=site, gust_3s_mps=gust, beta_w_rad=beta, quality_detail=detail, samples_used=samples)
    g.header.stamp.sec = sec
    w = WheelUnloadingWarning(site_id=site, level=level, predicted_ratio=gust, recommended_speed_limit_mps=beta,
                              policy=policy, cleared=cleared, direction=direction)
    w.arrival.sec = max(sec, 0)
    for msg, typename in ((g, GUST), (w, WARN)):
        S.Signer(ring, "src").sign(msg, "/t", NOW, typename)
        rb = store.deserialize_cdr(serialize_message(msg), typename)
        back = deserialize_message(store.serialize_cdr(rb, typename).tobytes(), type(msg))
        enc = S.canonical(msg, "/t")
        assert S.canonical(rb, "/t") == enc == S.canonical(back, "/t")
        assert S.Verifier(ring).check(rb, "/t", NOW) is None
        assert S.Verifier(ring).check(back, "/t", NOW) is None


def test_default_key_file_location(monkeypatch, tmp_path) -> None:
    monkeypatch.setenv("RAILWIND_KEY_FILE", str(tmp_path / "k"))
    assert S.default_key_file() == tmp_path / "k"
    monkeypatch.delenv("RAILWIND_KEY_FILE")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    assert S.default_key_file() == Path(tmp_path) / "railwind" / "keys"
