"""Message authentication after the EN 50159 model for open transmission systems (no ROS import).

DDS security (SROS2) is not in the PyPI wheels (``shared/ROS2_ON_PIP.md``), so railwind
authenticates its safety messages itself. Every railwind message ends with ``railwind_msgs/Auth
auth`` (source id, sequence number, signing time, key id, MAC). EN 50159 lists the threats to a
message on an open network and the defences; this module implements these:

==============================  =================================================================
threat (EN 50159)               defence here
==============================  =================================================================
masquerade (forgery)            HMAC-SHA256 over the message with a shared key (:class:`KeyRing`)
corruption                      the same MAC (any changed field, the type or the topic breaks it)
repetition (replay)             sequence number strictly increasing per (source, topic)
repetition to a new receiver    the sequence is the signer's wall clock [ns] at signing; a sample
                                whose DDS write (source timestamp) is more than
                                :data:`REPUBLISH_MAX_S` after it is a recording published again
re-sequencing                   the same check: an older sequence than one seen is refused
delay                           age of ``signed_at`` against the receiver's clock (far past)
insertion from the future       ``signed_at`` too far ahead of the receiver's clock (far future)
deletion                        not here: the receivers' silence watchdogs (fail-safe on timeout)
==============================  =================================================================

What is MACed is a **canonical encoding** of the message's field values (:func:`canonical`), not
its CDR bytes: Fast CDR leaves alignment padding uninitialised, so the bytes of one message from
rclpy and from rosbags differ while the values agree. The encoding covers the type name, the topic
(a message signed for one topic is refused on another) and every field except ``auth.mac``; every
NaN is encoded as one NaN. It reads the field list from the .msg definitions (rosbags typestore),
so an rclpy message and a rosbags message of the same type encode to the same bytes.

Not protected: confidentiality (messages travel in clear), and anyone who can read the key file
can sign. A rejected message is simply not accepted, so it can never lower a level.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import os
import secrets
import stat
import struct
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, cast

from railwind_ros.errors import RailwindError

#: Environment variable naming the key file.
KEY_FILE_ENV = "RAILWIND_KEY_FILE"
MAC_SIZE = 32
_DOMAIN = b"railwind-auth-v1\x00"

#: Reasons a message is refused (and the counters of :class:`Verifier`).
UNSIGNED = "unsigned"
UNKNOWN_KEY = "unknown_key"
BAD_MAC = "bad_mac"
REPLAYED = "replayed"  # sequence not above the last accepted one of its source and topic
FAR_FUTURE = "far_future"
FAR_PAST = "far_past"
REPUBLISHED = "republished"  # written to DDS long after it was signed: a recording published again
REASONS = (UNSIGNED, UNKNOWN_KEY, BAD_MAC, REPLAYED, FAR_FUTURE, FAR_PAST, REPUBLISHED)

#: Longest a signed message may wait between its signature and its DDS write [s]. A
#: :class:`Signer` signs and the publisher writes at once (microseconds; 5 s is a wide margin for a
#: starved process), and DDS keeps a sample's original source timestamp in its transient-local
#: history (measured: 41 us after 3 s), so genuine history passes however old it is, while a
#: recorded message published again by anyone carries a new write time. Both times are the writer
#: host's wall clock, so clock offsets between hosts do not enter.
REPUBLISH_MAX_S = 5.0


class SecurityError(RailwindError):
    """A key file is missing, malformed or readable by others."""


# --------------------------------------------------------------------------------------------
# canonical encoding

_INT_FORMATS = {"bool": "?", "int8": "b", "uint8": "B", "byte": "B", "char": "B", "int16": "h",
                "uint16": "H", "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q",
                "float32": "f", "float64": "d"}
_NAN = float("nan")


def _f(v: float) -> float:
    return v if v == v else _NAN  # every NaN -> the one canonical NaN (struct packs 0x7ff8...)


def _b(v: Any) -> int:
    """``byte`` / ``char``: rclpy gives bytes/str of length 1, rosbags an int."""
    if isinstance(v, (bytes, bytearray)):
        return v[0]
    if isinstance(v, str):
        return ord(v)
    return int(v)


def _s(v: str) -> bytes:
    if "\x00" in v:  # CDR strings end at a NUL: encode what the receiver will read
        v = v[: v.index("\x00")]
    b = v.encode("utf-8", "surrogatepass")
    return len(b).to_bytes(4, "big") + b


def _octets(v: Any) -> bytes:
    """A ``uint8[]`` / ``byte[]`` of rclpy (array.array, list of bytes) or rosbags (numpy)."""
    if isinstance(v, (bytes, bytearray)):
        b = bytes(v)
    elif v and isinstance(v[0], (bytes, bytearray)):
        b = b"".join(v)
    else:
        b = bytes(bytearray(v)) if not hasattr(v, "tobytes") else v.tobytes()
    return len(b).to_bytes(4, "big") + b


def _prim_seq(fmt: str, v: Any) -> bytes:
    vals = list(v)
    if fmt in "fd":
        vals = [_f(float(x)) for x in vals]
    elif fmt == "?":
        vals = [bool(x) for x in vals]
    elif fmt == "B":
        vals = [_b(x) for x in vals]
    return len(vals).to_bytes(4, "big") + struct.pack(f">{len(vals)}{fmt}", *vals)


class _Compiler:
    """Generates, per message type, a Python function ``enc(msg) -> bytes`` from the .msg
    definitions: fixed-size fields packed with one ``struct`` call, then the strings and sequences,
    each with its length. Nested messages are flattened."""

    def __init__(self, fielddefs: dict[str, Any]) -> None:
        self.fielddefs = fielddefs
        self.cache: dict[tuple[str, tuple[str, ...]], Any] = {}

    def encoder(self, typename: str, exclude: tuple[str, ...] = ()) -> Any:
        key = (typename, exclude)
        fn = self.cache.get(key)
        if fn is None:
            fn = self.cache[key] = self._compile(typename, exclude)
        return fn

    def _compile(self, typename: str, exclude: tuple[str, ...]) -> Any:
        fmt: list[str] = []
        fixed: list[str] = []
        var: list[str] = []
        env: dict[str, Any] = {"_f": _f, "_b": _b, "_s": _s, "_octets": _octets, "_prim_seq": _prim_seq,
                               "_struct": struct}
        self._walk(typename, "m", fmt, fixed, var, env, set(exclude), "")
        body = []
        if fmt:
            env["_pack"] = struct.Struct(">" + "".join(fmt)).pack
            body.append("_pack(" + ", ".join(fixed) + ")")
        body += var
        src = "def enc(m):\n    return b''.join((" + "".join(f"{b}, " for b in body) + "))\n"
        exec(compile(src, f"<railwind canonical {typename}>", "exec"), env)
        return env["enc"]

    def _walk(self, typename: str, expr: str, fmt: list[str], fixed: list[str], var: list[str],
              env: dict[str, Any], exclude: set[str], prefix: str) -> None:
        try:
            _, fields = self.fielddefs[typename]
        except KeyError:
            raise SecurityError(f"message type {typename!r} is not known to the typestore") from None
        for name, (nodetype, detail) in fields:
            path = prefix + name
            if path in exclude:
                continue
            e = f"{expr}.{name}"
            kind = getattr(nodetype, "name", str(nodetype))
            if kind == "BASE":
                t = detail[0]
                if t == "string" or t == "wstring":
                    var.append(f"_s({e})")
                elif t in ("float32", "float64"):
                    fmt.append(_INT_FORMATS[t])
                    fixed.append(f"_f({e})")
                elif t in ("byte", "char"):
                    fmt.append("B")
                    fixed.append(f"_b({e})")
                elif t == "bool":
                    fmt.append("?")
                    fixed.append(f"bool({e})")
                else:
                    fmt.append(_INT_FORMATS[t])
                    fixed.append(e)
            elif kind == "NAME":
                self._walk(detail, e, fmt, fixed, var, env, exclude, path + ".")
            else:  # ARRAY or SEQUENCE
                (sub_kind, sub_detail), _n = detail
                sk = getattr(sub_kind, "name", str(sub_kind))
                if sk == "BASE" and sub_detail[0] in ("uint8", "byte"):
                    var.append(f"_octets({e})")
                elif sk == "BASE" and sub_detail[0] in ("string", "wstring"):
                    var.append(f"(len({e}).to_bytes(4, 'big') + b''.join(_s(x) for x in {e}))")
                elif sk == "BASE":
                    var.append(f"_prim_seq({_INT_FORMATS[sub_detail[0]]!r}, {e})")
                else:
                    sub = self.encoder(sub_detail)
                    fname = f"_enc_{len(env)}"
                    env[fname] = sub
                    var.append(f"(len({e}).to_bytes(4, 'big') + b''.join({fname}(x) for x in {e}))")


_compiler: _Compiler | None = None
_compiler_lock = threading.Lock()


def _get_compiler() -> _Compiler:
    global _compiler
    if _compiler is None:
        with _compiler_lock:
            if _compiler is None:
                from railwind_ros.typestore import typestore

                _compiler = _Compiler(typestore().fielddefs)
    return _compiler


def typename_of(msg: Any) -> str:
    """``pkg/msg/Name`` of an rclpy or a rosbags message object."""
    t = getattr(msg, "__msgtype__", None)
    if t:
        return str(t)
    cls = type(msg)
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def has_auth(typename: str) -> bool:
    """True for message types that end with ``railwind_msgs/Auth auth``."""
    try:
        _, fields = _get_compiler().fielddefs[typename]
    except KeyError:
        return False
    return bool(fields) and fields[-1][0] == "auth" and fields[-1][1][1] == "railwind_msgs/msg/Auth"


def canonical(msg: Any, topic: str, typename: str | None = None) -> bytes:
    """The bytes the MAC is computed over: domain tag, type name, topic, and every field value of
    ``msg`` (rclpy or rosbags object) except ``auth.mac``, NaN canonicalised."""
    typename = typename or typename_of(msg)
    got = _prefixes.get((typename, topic)) or prepare(typename, topic)
    return got[0] + cast("bytes", got[1](msg))


def prepare(typename: str, topic: str) -> tuple[bytes, Any]:
    """Build (once) what :func:`canonical` needs for ``typename`` on ``topic``.

    The first build loads the rosbags typestore and compiles the type's encoder: 0.4-0.7 s,
    measured. A node calls this when it creates a signed publisher or subscription, so that cost is
    paid at start-up, not by the first train report (which waited 0.66 s in the trains node).
    """
    got = _prefixes.get((typename, topic))
    if got is None:
        got = _prefixes[(typename, topic)] = (_DOMAIN + _s(typename) + _s(topic),
                                              _get_compiler().encoder(typename, ("auth.mac",)))
    return got


_prefixes: dict[tuple[str, str], tuple[bytes, Any]] = {}


# --------------------------------------------------------------------------------------------
# keys


def default_key_file() -> Path:
    """``$RAILWIND_KEY_FILE``, else ``$XDG_CONFIG_HOME/railwind/keys`` (``~/.config/railwind/keys``)."""
    env = os.environ.get(KEY_FILE_ENV)
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "railwind" / "keys"


@dataclass(frozen=True)
class KeyRing:
    """HMAC keys by id; ``active`` (the file's first key) signs, every key verifies."""

    keys: dict[str, bytes]
    active: str
    path: Path | None = None


def _check_mode(path: Path) -> None:
    st = path.stat()
    if st.st_mode & 0o077:
        raise SecurityError(f"{path}: key file is accessible by group or others "
                            f"(mode {stat.S_IMODE(st.st_mode):04o}); run: chmod 600 {path}")
    if hasattr(os, "geteuid") and st.st_uid != os.geteuid():
        raise SecurityError(f"{path}: key file belongs to uid {st.st_uid}, not to this user ({os.geteuid()})")


def parse_keys(text: str, path: Path | None = None) -> KeyRing:
    """Parse ``<key id> <hex key>`` lines (``#`` comments); the first key is the signing key."""
    keys: dict[str, bytes] = {}
    active = None
    where = str(path) if path else "key file"
    for n, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        if len(parts) != 2:
            raise SecurityError(f"{where}:{n}: expected '<key id> <hex key>'")
        kid, hexkey = parts
        if not kid.isprintable() or len(kid) > 64:
            raise SecurityError(f"{where}:{n}: bad key id {kid!r}")
        try:
            key = bytes.fromhex(hexkey)
        except ValueError:
            raise SecurityError(f"{where}:{n}: key {kid!r} is not hexadecimal") from None
        if len(key) < 16:
            raise SecurityError(f"{where}:{n}: key {kid!r} is {len(key)} bytes; at least 16 (32 recommended)")
        if kid in keys:
            raise SecurityError(f"{where}:{n}: key id {kid!r} appears twice")
        keys[kid] = key
        active = active or kid
    if active is None:
        raise SecurityError(f"{where}: no key in it (make one with `railwind key generate`)")
    return KeyRing(keys, active, path)


def load_keys(path: str | Path | None = None) -> KeyRing:
    """Read and check the key file (default :func:`default_key_file`).

    Raises:
        SecurityError: missing, not mode 0600 (or stricter), someone else's, or malformed.
    """
    p = Path(path).expanduser() if path else default_key_file()
    if not p.is_file():
        raise SecurityError(f"{p}: no key file; make one with `railwind key generate --file {p}` "
                            f"(or set ${KEY_FILE_ENV})")
    _check_mode(p)
    return parse_keys(p.read_text(encoding="utf-8"), p)


def new_key_id() -> str:
    return "k" + datetime.now(tz=UTC).strftime("%Y%m%dT%H%M%S") + secrets.token_hex(2)


def generate_key_file(path: str | Path | None = None, *, rotate: bool = False, key_id: str | None = None) -> KeyRing:
    """Write a new 256-bit key, mode 0600. ``rotate``: put it first in an existing file (it signs
    from now on) and keep the older keys (they still verify). Refuses to overwrite otherwise."""
    p = Path(path).expanduser() if path else default_key_file()
    kid = key_id or new_key_id()
    old = ""
    if p.exists():
        if not rotate:
            raise SecurityError(f"{p}: key file exists; use --rotate to add a new signing key to it")
        old_ring = load_keys(p)
        if kid in old_ring.keys:
            raise SecurityError(f"{p}: key id {kid!r} already in the file")
        old = "".join(f"{k} {v.hex()}\n" for k, v in old_ring.keys.items())
    p.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    text = ("# railwind HMAC-SHA256 keys: '<key id> <hex key>' a line. The first key signs; every key verifies.\n"
            "# Anyone who can read this file can sign railwind messages: keep it mode 0600.\n"
            f"{kid} {secrets.token_bytes(32).hex()}\n{old}")
    tmp = p.with_name(p.name + f".tmp{os.getpid()}")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        if rotate:
            os.replace(tmp, p)
        else:
            os.link(tmp, p)  # atomic, and never over a key file another process made meanwhile
    finally:
        tmp.unlink(missing_ok=True)
    return load_keys(p)


def ensure_key_file(path: str | Path | None = None, notice: Any = None) -> Path:
    """Make a development key if there is no key file (``railwind launch``, ``make demo``); return its path."""
    p = Path(path).expanduser() if path else default_key_file()
    if not p.exists():
        try:
            generate_key_file(p)
        except FileExistsError:  # another process made it at the same time
            pass
        else:
            if notice:
                notice(f"no key file: made a development key in {p} (mode 0600); for a deployment provision "
                       f"keys with `railwind key generate` and set ${KEY_FILE_ENV}")
    return p


# --------------------------------------------------------------------------------------------
# signing and verifying


def mac_of(key: bytes, data: bytes) -> bytes:
    return hmac.digest(key, data, hashlib.sha256)


def _set_mac(msg: Any, digest: bytes) -> None:
    cur = msg.auth.mac
    if hasattr(cur, "dtype"):  # rosbags: numpy uint8 array
        import numpy as np

        msg.auth.mac = np.frombuffer(digest, dtype=np.uint8).copy()
    else:
        msg.auth.mac = digest


class Signer:
    """Signs messages as ``source_id`` with the key ring's active key.

    The sequence of each topic is strictly increasing and seeded from the wall clock in
    nanoseconds (``max(last + 1, time_ns())``), so it keeps increasing across a restart with no
    stored state, and it dates the signature in wall time (a receiver that knows when the sample
    was written to DDS can tell a recording published again: :data:`REPUBLISHED`).
    """

    def __init__(self, keys: KeyRing, source_id: str) -> None:
        self.keys = keys
        self.source_id = source_id
        self._key = keys.keys[keys.active]
        self._last: dict[str, int] = {}
        self._lock = threading.Lock()
        self.signed = 0

    def next_sequence(self, topic: str) -> int:
        with self._lock:
            seq = max(self._last.get(topic, 0) + 1, time.time_ns())
            self._last[topic] = seq
            self.signed += 1
        return seq

    def sign(self, msg: Any, topic: str, signed_at_ns: int, typename: str | None = None) -> Any:
        """Fill ``msg.auth`` (source, next sequence, ``signed_at``, key id, MAC); return ``msg``."""
        a = msg.auth
        a.source_id = self.source_id
        a.sequence = self.next_sequence(topic)
        a.signed_at.sec, a.signed_at.nanosec = divmod(int(signed_at_ns), 1_000_000_000)
        a.key_id = self.keys.active
        _set_mac(msg, mac_of(self._key, canonical(msg, topic, typename)))
        return msg


@dataclass
class Verifier:
    """Checks key id, MAC, age of ``signed_at`` and sequence; counts the outcome by reason.

    Args:
        keys: the key ring (every key in it verifies).
        max_age_s: ``signed_at`` older than this against the receiver's clock: far past.
        max_ahead_s: ``signed_at`` more than this ahead of the receiver's clock: far future.
    """

    keys: KeyRing
    max_age_s: float = 30.0
    max_ahead_s: float = 5.0
    accepted: int = 0
    unclocked: int = 0
    rejected: Counter[str] = field(default_factory=Counter)
    _last: dict[tuple[str, str], int] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def check(self, msg: Any, topic: str, now_ns: int | None, *, scale: float = 1.0,
              typename: str | None = None, written_ns: int | None = None) -> str | None:
        """``None`` if ``msg`` is accepted (its sequence is then remembered), else the reason.

        ``now_ns``: the receiver's clock (ROS time: ``/clock`` under sim time); ``None`` skips the
        age check (a sim clock that has not started yet; counted in :attr:`unclocked`).
        ``scale``: the receiver's clock rate (a replay at 100x: 100), which widens the age bounds
        so that they stay the same in wall seconds.
        ``written_ns``: the sample's DDS source timestamp (the writer's wall clock when it was
        written), where the receiver has it; a message written more than :data:`REPUBLISH_MAX_S`
        after its sequence (the signer's wall clock) is refused as :data:`REPUBLISHED`.
        """
        reason = self._reason(msg, topic, now_ns, scale, typename, written_ns)
        with self._lock:
            if reason is None:
                self.accepted += 1
            else:
                self.rejected[reason] += 1
        return reason

    def _reason(self, msg: Any, topic: str, now_ns: int | None, scale: float, typename: str | None,
                written_ns: int | None = None) -> str | None:
        a = msg.auth
        mac = a.mac
        if a.sequence == 0 or len(mac) == 0:
            return UNSIGNED
        key = self.keys.keys.get(a.key_id)
        if key is None:
            return UNKNOWN_KEY
        got = mac.tobytes() if hasattr(mac, "tobytes") else bytes(mac)
        if not hmac.compare_digest(got, mac_of(key, canonical(msg, topic, typename))):
            return BAD_MAC
        if now_ns is not None:
            age_s = (now_ns - (a.signed_at.sec * 1_000_000_000 + a.signed_at.nanosec)) * 1e-9
            k = max(1.0, scale) if math.isfinite(scale) else 1.0
            if age_s < -self.max_ahead_s * k:
                return FAR_FUTURE
            if age_s > self.max_age_s * k:
                return FAR_PAST
        src = (a.source_id, topic)
        with self._lock:
            if a.sequence <= self._last.get(src, 0):
                return REPLAYED  # a copy of one this receiver took (or older): the more telling reason
            if written_ns is not None and written_ns - a.sequence > REPUBLISH_MAX_S * 1e9:
                return REPUBLISHED
            self._last[src] = a.sequence
            if now_ns is None:
                self.unclocked += 1
        return None

    def counts(self) -> dict[str, int]:
        """``accepted`` and every rejection reason (zeros included)."""
        with self._lock:
            return {"accepted": self.accepted, **{r: self.rejected.get(r, 0) for r in REASONS}}
