"""`railwind watch`: the control-room console in the terminal.

Per site: the 3-s gust and its quality, the sensors reporting. Per train at a site: level, speed
limit (km/h), since when, held until, ETA, train speed and direction, and the reason in words.
A train that has passed (its final, cleared warning) leaves the table for the event log of level
changes below it. A source that went silent shows "no communication" instead of its last values;
"no warning node heard" is never shown as "all clear".

Subscribes ``/railwind/alerts`` (reliable + transient-local: a console started late still gets the
warnings in force), every ``/<site>/wind/gust`` and ``/<site>/trains`` it discovers (a ``passed``
report clears a train, as its cleared warning does), and ``/diagnostics`` (the warning
node's once-a-second status is its sign of life). Times are data time, shown in UTC.

``--once`` collects for ``--timeout`` seconds, prints and exits: status 0 when the warning node was
heard, 1 when it was not (no graph running) or went silent. ``--json``: one strict JSON object
(no NaN: unknown values are null). The state is kept by :mod:`railwind_ros.monitoring.console`.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from datetime import UTC, datetime
from typing import Any

from railwind_ros.commands._args import quantity
from railwind_ros.monitoring.console import COMM_TIMEOUT_S, MAX_FUTURE_S, ConsoleState, Gust, Warning

#: --timeout, --comm-timeout: a time to wait [s].
TIMEOUT_S = quantity(0.0, 3600.0, "s", low_open=True)

GUST_TYPE = "railwind_msgs/msg/GustEstimate"
TRAINS_TYPE = "railwind_msgs/msg/TrainApproach"
STYLES = {"NORMAL": "green", "ADVISORY": "yellow", "RESTRICT": "bold red", "STOP": "bold white on red",
          "NO COMMUNICATION": "bold magenta", "NO WARNING": "bold magenta", "CLEARED": "dim"}


def _clock(t: float | None) -> str:
    return "-" if not t else datetime.fromtimestamp(t, UTC).strftime("%H:%M:%S")


def _speed(row: dict[str, Any]) -> str:
    if row.get("level_code") is None:
        return "-"
    if row.get("stop"):
        return "STOP"
    v = row.get("recommended_speed_limit_kmh")
    return "none" if v is None else f"{v:.0f}"


def render(snap: dict[str, Any]) -> Any:
    """The snapshot as rich renderables (status line, sites, trains, event log)."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    code = snap["status"]
    head = Text(
        snap["status_text"], style={"all_clear": "bold green", "warnings": "bold red"}.get(code, "bold magenta")
    )
    sites = Table(title="sites", title_justify="left", expand=True)
    for c in ("site", "3-s gust m/s", "crosswind m/s", "quality", "sensors", "trains", "detail"):
        sites.add_column(c)
    for s in snap["sites"]:
        if not s["communication"]:
            sites.add_row(
                s["site_id"], Text("no communication", style="bold magenta"), "", "", "", str(s["trains"]), s["wind"]
            )
            continue
        g, c = s["gust_3s_mps"], s["crosswind_mps"]
        sites.add_row(s["site_id"], "-" if g is None else f"{g:.1f}", "-" if c is None else f"{c:+.1f}",
                      Text(s["quality"], style={"OK": "green", "DEGRADED": "yellow"}.get(s["quality"], "red")),
                      f"{s['sensors_reporting']}/{s['sensors_total']}", str(s["trains"]), s["quality_detail"])
    trains = Table(title="trains", title_justify="left", expand=True)
    for c in ("site", "train", "level", "limit km/h", "since", "held until", "ETA s", "km/h", "dir", "reason"):
        trains.add_column(c)
    for r in snap["warnings"]:
        if not r["communication"]:
            trains.add_row(
                r["site_id"],
                r["train_id"],
                Text(r["level"], style=STYLES[r["level"]]),
                "",
                "",
                "",
                "",
                "",
                "",
                r["reason"],
            )
            continue
        reason = ("FAIL-SAFE: " if r["fail_safe"] and "fail-safe" not in r["reason"] else "") + r["reason"]
        eta = r["eta_s"]
        trains.add_row(r["site_id"], r["train_id"], Text(r["level"], style=STYLES.get(r["level"], "")), _speed(r),
                       _clock(r["level_since_s"]), _clock(r["held_until_s"]),
                       "-" if eta is None else ("passing" if eta <= 0 else f"{eta:.0f}"),
                       "-" if r["train_speed_kmh"] is None else f"{r['train_speed_kmh']:.0f}", r["direction"], reason)
    if not snap["warnings"]:
        trains.add_row("", "", "", "", "", "", "", "", "", "(no active train)")
    events = Table(title="events (newest last)", title_justify="left", expand=True)
    for c in ("time", "site", "train", "from", "to", "limit km/h", "reason"):
        events.add_column(c)
    for e in snap["events"][-12:]:
        lim = "-" if e["speed_limit_kmh"] is None else f"{e['speed_limit_kmh']:.0f}"
        events.add_row(_clock(e["stamp_s"]), e["site_id"], e["train_id"], e["from"] or "",
                       Text(e["to"], style=STYLES.get(e["to"], "")), lim, e["reason"])
    parts: list[Any] = [head, sites, trains, events]
    if snap["ignored"]:
        parts.append(Text("ignored: " + ", ".join(f"{k} {n}" for k, n in sorted(snap["ignored"].items())), style="dim"))
    return Group(*parts)


def _run(args: argparse.Namespace) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from railwind_msgs.msg import GustEstimate, TrainApproach, WheelUnloadingWarning

    from railwind_ros.nodes.common import ALERT_QOS, ESTIMATE_QOS, stamp_to_s
    from railwind_ros.nodes.secure import secure_subscription
    from railwind_ros.nodes.trains import TRAINS_QOS
    from railwind_ros.nodes.warning import ALERT_TOPIC

    state = ConsoleState(sites=frozenset(args.site) if args.site else None, max_future_s=args.max_future,
                         comm_timeout_s=args.comm_timeout)
    rclpy.init(args=["railwind_watch"])
    from rclpy.parameter import Parameter

    # --use-sim-time: the age check of signed alerts follows /clock (a graph replaying a bag with --clock)
    node = rclpy.create_node("watch", parameter_overrides=[Parameter("use_sim_time", value=True)]
                             if args.use_sim_time else [])

    def on_warning(m: WheelUnloadingWarning) -> None:
        state.on_warning(Warning.from_msg(m), mono=time.monotonic(), wall=time.time())

    def on_gust(m: GustEstimate) -> None:
        state.on_gust(Gust.from_msg(m), mono=time.monotonic(), wall=time.time())

    def on_train(m: TrainApproach) -> None:
        state.on_train(m.site_id, m.train_id, stamp_to_s(m.header.stamp), passed=m.passed, mono=time.monotonic(),
                       wall=time.time(), speed_mps=m.speed_mps, direction=m.direction, eta_s=m.eta_s)

    def on_diag(arr: DiagnosticArray) -> None:
        if any(st.name.startswith("railwind warning") for st in arr.status):
            state.heard_warning_node(time.monotonic())

    secure_subscription(node, WheelUnloadingWarning, ALERT_TOPIC, on_warning, ALERT_QOS)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 50)
    subscribed: set[str] = set()

    def discover() -> None:
        for name, types in node.get_topic_names_and_types():
            if name in subscribed or name.count("/") != (3 if name.endswith("/wind/gust") else 2):
                continue
            sid = name.strip("/").split("/")[0]
            if args.site and sid not in args.site:
                continue
            if name.endswith("/wind/gust") and GUST_TYPE in types:
                secure_subscription(node, GustEstimate, name, on_gust, ESTIMATE_QOS)
            elif name.endswith("/trains") and TRAINS_TYPE in types:
                secure_subscription(node, TrainApproach, name, on_train, TRAINS_QOS)
            else:
                continue
            subscribed.add(name)

    live = None
    try:
        t_end = time.monotonic() + args.timeout
        next_discover = next_draw = 0.0
        if not args.once:
            from rich.live import Live

            live = Live(render(state.snapshot(time.monotonic())), refresh_per_second=2, screen=sys.stdout.isatty())
            live.start()
        while True:
            rclpy.spin_once(node, timeout_sec=0.1)
            now = time.monotonic()
            if now >= next_discover:
                discover()
                next_discover = now + 1.0
            if args.once:
                if now >= t_end:
                    break
            elif now >= next_draw:
                next_draw = now + 0.5
                assert live is not None  # made above unless --once
                live.update(render(state.snapshot(now)))
    except KeyboardInterrupt:
        pass
    finally:
        if live is not None:
            live.stop()
        node.destroy_node()
        rclpy.try_shutdown()
    if not args.once:
        return 0
    snap = state.snapshot(time.monotonic())
    if args.json:
        print(json.dumps(snap, allow_nan=False))
    else:
        from rich.console import Console

        Console().print(render(snap))
    if snap["status"] in ("no_warning_node", "no_communication"):
        print(f"railwind watch: {snap['status_text']}", file=sys.stderr)
        return 1
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("watch", help="control-room console: sites, trains, warnings and events, live",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--site", action="append", metavar="SITE_ID", help="show only this site (repeatable)")
    p.add_argument(
        "--once", action="store_true", help="collect for --timeout seconds, print, exit (1: no warning node heard)"
    )
    p.add_argument("--timeout", type=TIMEOUT_S, default=3.0,
                   help="seconds to collect with --once (default: 3)")
    p.add_argument("--json", action="store_true", help="with --once: one strict JSON object")
    p.add_argument("--comm-timeout", type=TIMEOUT_S, default=COMM_TIMEOUT_S, metavar="S",
                   help=f"a source silent this long shows 'no communication' (default: {COMM_TIMEOUT_S:g} s)")
    p.add_argument(
        "--max-future",
        type=quantity(0.0, 86_400.0, "s"),
        default=MAX_FUTURE_S,
        metavar="S",
        help=f"ignore (and count) messages stamped more than S ahead of this clock (default: {MAX_FUTURE_S:g} s)",
    )
    p.add_argument("--use-sim-time", action="store_true",
                   help="follow /clock (graph launched with --use-sim-time, bag play --clock)")
    p.set_defaults(func=_run)
