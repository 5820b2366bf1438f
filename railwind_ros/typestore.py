"""railwind's message types in a rosbags typestore, from the same .msg files rosidl builds.

The .msg files in ``msgs_spec/railwind_msgs/msg`` are the one source of truth for railwind's types.
rosidl compiles them into the ``railwind_msgs`` Python package for live topics; this module registers
the very same files in a rosbags :class:`~rosbags.typesys.store.Typestore` (on top of the ROS 2
Jazzy standard types) so bags can be written and read without the compiled package. The type
hashes agree with rosidl's and each side decodes the other's CDR bytes to equal values
(``tests/test_wire_compat.py``).
"""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from railwind_ros.errors import RailwindError

if TYPE_CHECKING:
    from collections.abc import Iterable

    from rosbags.typesys.store import Typestore

PACKAGE = "railwind_msgs"


class TypestoreError(RailwindError):
    """The railwind .msg definitions could not be found or parsed."""


def msg_dir() -> Path:
    """Return the folder holding railwind_msgs' .msg files.

    Looks, in order, at ``$RAILWIND_MSGS_DIR``, the source tree beside this package
    (``msgs_spec/railwind_msgs/msg``, an editable install or a checkout) and the folder rosidl
    installs them to (``<prefix>/share/railwind_msgs/msg``).

    Raises:
        TypestoreError: none of them holds .msg files.
    """
    candidates = []
    if os.environ.get("RAILWIND_MSGS_DIR"):
        candidates.append(Path(os.environ["RAILWIND_MSGS_DIR"]))
    candidates.append(Path(__file__).resolve().parents[1] / "msgs_spec" / PACKAGE / "msg")
    candidates.append(Path(sys.prefix) / "share" / PACKAGE / "msg")
    for c in candidates:
        if c.is_dir() and any(c.glob("*.msg")):
            return c
    raise TypestoreError(
        "cannot find the railwind_msgs .msg files; looked in " + ", ".join(str(c) for c in candidates)
    )


def railwind_types(folder: Path | None = None) -> dict[str, Any]:
    """Parse every .msg file of railwind_msgs into rosbags type definitions."""
    folder = folder or msg_dir()
    types: dict[str, Any] = {}
    for path in sorted(folder.glob("*.msg")):
        name = f"{PACKAGE}/msg/{path.stem}"
        try:
            types.update(get_types_from_msg(path.read_text(encoding="utf-8"), name))
        except Exception as exc:  # rosbags raises several parser error types
            raise TypestoreError(f"{path}: cannot parse message definition: {exc}") from exc
    return types


@functools.cache
def typestore() -> Typestore:
    """Return the ROS 2 Jazzy typestore with railwind_msgs registered (built once, cached)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(railwind_types())
    return store


def bag_typestore(connections: Iterable[Any]) -> Typestore:
    """The typestore to read a bag's messages with: :func:`typestore`, unless the bag embeds a
    definition of a railwind type that differs from ours (a recording made by an older railwind,
    before a field was added); then a store holding the bag's own definitions of those types, so
    the recording reads as it was written (the newer fields absent: read them with ``getattr``).

    ``connections``: the bag's rosbags connections (their ``msgdef`` holds the definitions).
    """
    ours = typestore()
    theirs: dict[str, Any] = {}
    for c in connections:
        text = getattr(getattr(c, "msgdef", None), "data", None)
        if not (isinstance(text, str) and text and str(c.msgtype).startswith(f"{PACKAGE}/")):
            continue
        try:
            types = get_types_from_msg(text, c.msgtype)
        except Exception:  # an unreadable embedded definition: read with ours, as before
            continue
        for name, definition in types.items():
            if name.startswith(f"{PACKAGE}/") and ours.fielddefs.get(name) != definition:
                theirs[name] = definition
    if not theirs:
        return ours
    return _store_with(tuple(sorted((k, repr(v)) for k, v in theirs.items())), theirs)


_with_cache: dict[tuple[tuple[str, str], ...], Typestore] = {}


def _store_with(key: tuple[tuple[str, str], ...], theirs: dict[str, Any]) -> Typestore:
    store = _with_cache.get(key)
    if store is None:
        store = get_typestore(Stores.ROS2_JAZZY)
        store.register(theirs)
        store.register({k: v for k, v in railwind_types().items() if k not in theirs})
        _with_cache[key] = store
    return store


def msgtype(short: str) -> str:
    """Return the full type name of a railwind message, e.g. ``"GustEstimate"`` ->
    ``"railwind_msgs/msg/GustEstimate"``."""
    return f"{PACKAGE}/msg/{short}"


def unsigned_auth(store: Typestore | None = None) -> Any:
    """An empty ``railwind_msgs/msg/Auth`` (unsigned message), for writing bags with rosbags."""
    import numpy as np

    store = store or typestore()
    time_t = store.types["builtin_interfaces/msg/Time"]
    return store.types[msgtype("Auth")](source_id="", sequence=0, signed_at=time_t(sec=0, nanosec=0), key_id="",
                                        mac=np.zeros(0, dtype=np.uint8))
