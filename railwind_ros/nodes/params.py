"""The ROS parameters of every railwind node, declared one way, with hard ranges.

Each node's parameters are a tuple of :class:`Param` in :data:`NODE_PARAMS`: name, default,
description, unit, a hard range, ``read_only`` where a value cannot change while the node runs,
and *why* the range is what it is. The ranges are part of the safety case (README "Parameters"):
a configuration that would switch protection off (an infinite or very long timeout, a fail-safe
speed above the line speed, an unbounded hold, a period so short the node saturates a core) is
refused at start-up with one line naming the parameter, and the node exits with status 2, which
``railwind launch`` does not restart.

:func:`declare` binds a tuple to a node: it checks every value before declaring it (so the error
is railwind's one line, not rclpy's), declares each with a ``ParameterDescriptor`` (description,
unit and range in ``additional_constraints``, ``FloatingPointRange``/``IntegerRange`` where the
range fits), and installs an on-set-parameters callback: a live ``set_parameters`` call either
takes effect at once, through the node's ``apply`` hook, or is refused with the reason (read-only,
out of range, wrong type). rclpy itself refuses read-only and out-of-descriptor-range values
before the callback runs; the callback adds railwind's own checks.

The same ranges apply to the values the nodes read from site and policy files
(:data:`SITE_FILE_PARAMS`, :data:`POLICY_FILE_PARAMS`; :func:`check_site`, :func:`check_policy`).

The check functions are pure (no rclpy at import): ``railwind params`` prints the table from them.
"""

from __future__ import annotations

import ipaddress
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from railwind_ros.errors import RailwindError

if TYPE_CHECKING:
    from rclpy.node import Node

KMH = 1.0 / 3.6

#: Highest line speed railwind accepts anywhere [m/s]: 320 km/h, the highest commercial speed in
#: Japan (Tohoku Shinkansen). A fail-safe speed must lie strictly below the site's line speed.
MAX_LINE_SPEED_MPS = 320.0 * KMH


class ParameterRangeError(RailwindError):
    """A node parameter (or a site/policy file value) is outside its hard range."""


@dataclass(frozen=True)
class Param:
    """One ROS parameter of a node.

    Attributes:
        name: parameter name (units in the name, SI).
        default: default value; its Python type is the parameter type (bool, int, float, str, list[str]).
        description: what it does, for ``ros2 param describe`` and the README table.
        unit: SI unit ("" for none).
        low, high: hard range (inclusive unless ``low_open``/``high_open``); None: unbounded on that side.
        read_only: True where the value cannot change while the node runs.
        why: the reason for the range (the safety case).
        check: an extra check, ``value -> problem or None``.
    """

    name: str
    default: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    read_only: bool = True
    why: str = ""
    check: Callable[[Any], str | None] | None = None

    @property
    def kind(self) -> type:
        return list if isinstance(self.default, list | tuple) else type(self.default)

    def range_text(self) -> str:
        """The range as text, e.g. ``[1, 30] s`` or ``(0, 1]``; "" when unbounded."""
        if self.low is None and self.high is None:
            return ""
        lo = "-inf" if self.low is None else _num(self.low)
        hi = "+inf" if self.high is None else _num(self.high)
        text = ("(" if self.low_open or self.low is None else "[") + f"{lo}, {hi}" + (
            ")" if self.high_open or self.high is None else "]")
        if self.unit == "m/s":  # speeds also in km/h, as operators and line rules state them
            lo_kmh = lo if self.low is None else f"{self.low * 3.6:.0f}"
            hi_kmh = hi if self.high is None else f"{self.high * 3.6:.0f}"
            text += f" m/s ({lo_kmh}-{hi_kmh} km/h)"
            return text
        return f"{text} {self.unit}".strip()

    def problem(self, value: Any) -> str | None:
        """Why ``value`` is not acceptable, or None."""
        kind = self.kind
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, float | int):
                return f"must be a number ({_type_name(float)}), got {value!r}"
            value = float(value)
            if not math.isfinite(value):
                return f"must be finite, got {value!r}"
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                return f"must be an integer, got {value!r}"
        elif kind is bool:
            if not isinstance(value, bool):
                return f"must be true or false, got {value!r}"
        elif kind is str:
            if not isinstance(value, str):
                return f"must be a string, got {value!r}"
        elif kind is list and (not isinstance(value, list | tuple) or not all(isinstance(v, str) for v in value)):
            return f"must be a list of strings, got {value!r}"
        if kind in (int, float):
            lo_bad = self.low is not None and (value <= self.low if self.low_open else value < self.low)
            hi_bad = self.high is not None and (value >= self.high if self.high_open else value > self.high)
            if lo_bad or hi_bad:
                kmh = f" ({value * 3.6:.0f} km/h)" if self.unit == "m/s" else ""
                return f"{_num(value)} {self.unit}".rstrip() + f"{kmh} is outside {self.range_text()}" + (
                    f" ({self.why})" if self.why else "")
        if self.check is not None:
            return self.check(value)
        return None

    def descriptor(self) -> Any:
        """The rclpy ``ParameterDescriptor`` of this parameter."""
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

        d = ParameterDescriptor(name=self.name, read_only=self.read_only)
        d.description = self.description + (f" [{self.unit}]" if self.unit else "")
        constraints = []
        if self.range_text():
            constraints.append(f"range {self.range_text()}")
        if self.why:
            constraints.append(self.why)
        d.additional_constraints = "; ".join(constraints)
        if self.kind is float and self.low is not None and self.high is not None:
            d.floating_point_range = [FloatingPointRange(from_value=float(self.low), to_value=float(self.high),
                                                         step=0.0)]
        elif self.kind is int and self.low is not None and self.high is not None:
            d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
        return d


def _num(x: float) -> str:
    return f"{x:g}"


def _type_name(kind: type) -> str:
    return {float: "double", int: "integer", bool: "bool", str: "string", list: "string array"}[kind]


# -- extra checks ----------------------------------------------------------------------------------
def _ip_address(value: str) -> str | None:
    try:
        ipaddress.ip_address(value)
    except ValueError:
        return f"{value!r} is not an IP address (e.g. 127.0.0.1, or 0.0.0.0 for every interface)"
    return None


def _non_empty(value: Sequence[str]) -> str | None:
    return None if len(value) > 0 else "needs at least one site"


def _policy_name(value: str) -> str | None:
    return None if value.strip() else "must name a policy (railwind, jr-east-2006) or a policy YAML path"


_SITES = Param("site_files", ["field-test"], "site YAML names or paths served by this node", check=_non_empty)

#: Every node's parameters (the node name is the key).
#: When a train's expected passage (report + ETA + (length + section) / speed) is over by this margin
#: without a ``passed`` report, it is cleared (railwind_ros/monitoring/lifecycle.py).
_CLEAR_MARGIN = Param(
    "clear_margin_s", 120.0, "margin after a train's expected passage before it is cleared without a passed report",
    "s", low=30.0, high=3600.0,
    why="at least 30 s so a late train keeps its protection; at most 1 h so a lost passed report leaves no "
        "ghost restriction for long")

NODE_PARAMS: dict[str, tuple[Param, ...]] = {
    "ingest": (
        _SITES,
        Param("udp", True, "read NMEA 0183 MWV over UDP, one port per anemometer (udp_port in the site file)"),
        Param("udp_host", "127.0.0.1", "address the anemometer UDP ports are bound on", check=_ip_address,
              why="an IP address of this host; a bad one is refused at start-up"),
        Param("stuck_count", 20, "identical non-zero samples in a row that mark a sensor stuck", "samples",
              low=3, high=200, read_only=False,
              why="below 3 a steady wind looks stuck; above 200 (100 s at 2 Hz) a frozen cup goes unnoticed"),
        Param("max_speed_mps", 90.0, "plausibility limit of a sample", "m/s", low=50.0, high=120.0, read_only=False,
              why="at least 50 m/s so no real storm gust is rejected (stop rules act at 25-30 m/s); at most "
                  "120 m/s, above the highest gust ever measured (113 m/s, Barrow Island 1996)"),
    ),
    "gust": (
        _SITES,
        Param("window_s", 3.0, "gust averaging window (Eq. B2: 3 s)", "s", low=1.0, high=3.0,
              why="the limits are set for the 3-s gust; a longer window averages the peak away (unsafe "
                  "side), below 1 s it holds two samples at 2 Hz"),
        Param("period_s", 0.5, "spacing of the estimates in sample time; also the silence watchdog's period", "s",
              low=0.1, high=1.0,
              why="at least 0.1 s so the node cannot saturate a core; at most 1 s so a silent site "
                  "is reported INVALID within a second"),
    ),
    "trains": (
        _SITES,
        Param("stale_s", 600.0, "drop a train this long after its expected passage without news", "s",
              low=60.0, high=3600.0, read_only=False,
              why="at least 60 s so a late train keeps its protection; at most 1 h so a silent "
                  "signalling interface leaves no ghost trains"),
        Param("max_line_speed_mps", MAX_LINE_SPEED_MPS, "a report with a higher speed is rejected (also above the "
              "vehicle's own maximum)", "m/s", low=0.0, high=MAX_LINE_SPEED_MPS, low_open=True,
              why="at most 320 km/h, the highest commercial speed in Japan: a faster report is corrupt or forged"),
        Param("eta_horizon_s", 7200.0, "a report whose ETA is further ahead than this is rejected", "s",
              low=60.0, high=86400.0,
              why="signalling reports trains minutes ahead; an ETA of days is corrupt, and accepting it would "
                  "keep a ghost train active"),
    ),
    "predictor": (
        _SITES,
        Param("limit", 0.9, "wheel unloading ratio limit D_lim the safe speed is computed for", "1",
              low=0.1, high=0.9,
              why="at most 0.9, the EN 14067-6 limit (D = 1 is wheel lift-off); lower is more conservative"),
        Param("multibody_workers", 1, "worker processes for multibody runs (0 disables them)", "processes",
              low=0, high=8, why="each worker takes a CPU core"),
        _CLEAR_MARGIN,
    ),
    "warning": (
        _SITES,
        Param("policy", "railwind", "warning policy: a bundled name (railwind, jr-east-2006) or a YAML path",
              check=_policy_name,
              why="read-only: changing it live would drop the holds in force; restart the node"),
        Param("prediction_timeout_s", 3.0, "a train whose predictions stopped this long goes fail-safe", "s",
              low=1.0, high=30.0, read_only=False,
              why="finite and short: the fail-safe must follow a dead gust node or predictor within "
                  "seconds; at least 1 s, two gust periods, so it does not flap between estimates"),
        Param("max_predictor_lag_s", 5.0, "how long beyond prediction_timeout_s a train waits for a predictor "
              "that is alive but behind (a replay faster than it) before it goes fail-safe", "s",
              low=0.0, high=60.0, read_only=False,
              why="bounded: a predictor that falls behind must not leave a train unwarned (a 200x replay once "
                  "left 60 of 237 trains with only their clear); long enough that a fast replay on a busy "
                  "machine keeps the same decisions as a slow one"),
        Param("publish_all", False, "publish a warning for every prediction, not only on change", read_only=False),
        Param("line_speed_mps", 120.0 * KMH, "line speed of the sites served (fail-safe speeds must be below it)",
              "m/s", low=0.0, high=MAX_LINE_SPEED_MPS, low_open=True,
              why="at most 320 km/h, the highest commercial speed in Japan; the default 120 km/h is the "
                  "E233's maximum service speed"),
        _CLEAR_MARGIN,
        Param("journal_path", "", "warning journal file (empty: $RAILWIND_STATE_DIR or build/state, "
              "warnings.jsonl)", why="read-only: the journal is reloaded at start-up"),
        Param("journal_max_bytes", 8 << 20, "size at which the journal is rotated (two files are kept)", "bytes",
              low=1 << 16, high=1 << 30,
              why="at least 64 KiB so the warnings in force always fit; at most 1 GiB so a full disk cannot "
                  "be caused by the journal"),
    ),
}

#: Values read from site files, with their hard ranges (checked by :func:`check_site`).
SITE_FILE_PARAMS: tuple[Param, ...] = (
    Param("sensor_timeout_s", 2.0, "a sensor silent longer than this makes the site's estimate DEGRADED", "s",
          low=0.0, high=10.0, low_open=True,
          why="at most 10 s: a dead sensor must be noticed within seconds (it bounds the time to fail-safe)"),
)

#: Values read from policy files, with their hard ranges (checked by :func:`check_policy`).
POLICY_FILE_PARAMS: tuple[Param, ...] = (
    Param("fail_safe_speed_mps", 25.0 * KMH, "speed limit when wind data is missing or invalid", "m/s",
          low=0.0, high=MAX_LINE_SPEED_MPS, high_open=True,
          why="0 (stop) up to below the line speed (warning: line_speed_mps): a fail-safe must restrict"),
    Param("hold_s", 600.0, "a level is held this long after the condition that raised it has gone", "s",
          low=0.0, high=7200.0,
          why="at most 2 h: an unbounded hold restricts forever and teaches operators to ignore alarms "
              "(JR East holds 30 min)"),
    Param("restrict_speed_mps", 25.0 * KMH, "fixed rule: the restriction's speed limit", "m/s",
          low=0.0, high=MAX_LINE_SPEED_MPS, high_open=True, why="as fail_safe_speed_mps"),
)


def _find(specs: Sequence[Param], name: str) -> Param:
    for p in specs:
        if p.name == name:
            return p
    raise KeyError(name)


def check_value(spec: Param, value: Any, *, where: str = "parameter") -> Any:
    """Return ``value`` (ints widened to float for float parameters) or raise naming the parameter.

    Raises:
        ParameterRangeError: the value is of the wrong type or outside the hard range.
    """
    problem = spec.problem(value)
    if problem is not None:
        raise ParameterRangeError(f"{where} {spec.name!r}: {problem}")
    if spec.kind is float:
        return float(value)
    if spec.kind is list:
        return list(value)
    return value


def check_site(site: Any) -> None:
    """Apply :data:`SITE_FILE_PARAMS` to a loaded :class:`railwind_ros.monitoring.site.Site`.

    Raises:
        ParameterRangeError: naming the site file and the value.
    """
    where = f"site file {getattr(site, 'source_file', '') or getattr(site, 'site_id', '?')}:"
    for spec in SITE_FILE_PARAMS:
        if hasattr(site, spec.name):
            check_value(spec, getattr(site, spec.name), where=where)


def check_policy(policy: Any, *, line_speed_mps: float = MAX_LINE_SPEED_MPS) -> None:
    """Apply :data:`POLICY_FILE_PARAMS` to a loaded policy; speeds must also lie below ``line_speed_mps``.

    Raises:
        ParameterRangeError: naming the policy and the value.
    """
    where = f"policy {getattr(policy, 'name', '?')}:"
    for spec in POLICY_FILE_PARAMS:
        if not hasattr(policy, spec.name):
            continue
        value = check_value(spec, getattr(policy, spec.name), where=where)
        if spec.unit == "m/s" and value >= line_speed_mps:
            raise ParameterRangeError(f"{where} {spec.name!r}: {value / KMH:.0f} km/h is not below the line speed "
                                      f"{line_speed_mps / KMH:.0f} km/h (a fail-safe must restrict)")


# -- the rclpy binding -----------------------------------------------------------------------------
def declare(node: Node, node_name: str, hooks: Mapping[str, Callable[[Any], None]] | None = None) -> dict[str, Any]:
    """Declare the parameters of ``NODE_PARAMS[node_name]`` on ``node``; return their checked values.

    Every value (from a params file or ``-p``) is checked before it is declared: a bad one raises
    :class:`ParameterRangeError` naming it (``run_node`` prints it as one line and exits 2). A live
    parameter (``read_only=False``) must have a hook in ``hooks``: ``set_parameters`` calls it with
    the checked new value, and the change is refused if the hook raises a ``RailwindError``.
    """
    specs = NODE_PARAMS[node_name]
    hooks = dict(hooks or {})
    for spec in specs:
        if not spec.read_only and spec.name not in hooks:
            raise AssertionError(f"{node_name}: live parameter {spec.name!r} needs an apply hook")
    unknown = set(hooks) - {s.name for s in specs}
    if unknown:
        raise AssertionError(f"{node_name}: hooks for undeclared parameters {sorted(unknown)}")
    overrides = getattr(node, "_parameter_overrides", {})  # rclpy keeps --params-file/-p values here
    values: dict[str, Any] = {}
    for spec in specs:
        raw = overrides[spec.name].value if spec.name in overrides else spec.default
        values[spec.name] = check_value(spec, raw)
    for spec in specs:
        default = list(spec.default) if spec.kind is list else spec.default
        if spec.name in overrides and spec.kind is float and isinstance(overrides[spec.name].value, int):
            # `-p x:=3` is an integer to ROS; a double parameter takes it as 3.0
            from rclpy.parameter import Parameter

            overrides[spec.name] = Parameter(spec.name, Parameter.Type.DOUBLE, float(overrides[spec.name].value))
        node.declare_parameter(spec.name, default, spec.descriptor())
    by_name = {s.name: s for s in specs}

    def on_set(params: list[Any]) -> Any:
        from rcl_interfaces.msg import SetParametersResult

        checked = []
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue  # rclpy's own (use_sim_time) and undeclared names: rclpy decides
            if spec.read_only:
                return SetParametersResult(successful=False,
                                           reason=f"{p.name} is read-only: restart the node to change it")
            try:
                checked.append((spec, check_value(spec, p.value)))
            except ParameterRangeError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        for spec, value in checked:
            try:
                hooks[spec.name](value)
            except RailwindError as exc:
                return SetParametersResult(successful=False, reason=f"parameter {spec.name!r}: {exc}")
            values[spec.name] = value
            node.get_logger().info(f"parameter {spec.name} set to {value!r}")
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values


def table(*, markdown: bool = True) -> str:
    """Every parameter with default, unit, range, live/read-only and the reason, as a table."""
    rows = [(node, p) for node, specs in NODE_PARAMS.items() for p in specs]
    rows += [("site file", p) for p in SITE_FILE_PARAMS] + [("policy file", p) for p in POLICY_FILE_PARAMS]
    head = ("node", "parameter", "default", "range", "live", "description; why the range")
    out = []
    for node, p in rows:
        if p.kind is list:
            default = ", ".join(p.default)
        elif isinstance(p.default, float):
            default = f"{p.default:.4g}"
        else:
            default = str(p.default).lower() if isinstance(p.default, bool) else str(p.default)
        desc = p.description + (f"; {p.why}" if p.why else "")
        out.append((node, p.name, default, p.range_text() or (p.unit or "-"), "no" if p.read_only else "yes", desc))
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(c.replace("|", "\\|") for c in (r[0], f"`{r[1]}`", *r[2:])) + " |" for r in out]
        return "\n".join(lines)
    widths = [max(len(str(r[i])) for r in [head, *out]) for i in range(5)]
    return "\n".join("  ".join(str(c).ljust(w) for c, w in zip(r[:5], widths, strict=True)) + "  " + r[5]
                     for r in [head, *out])
