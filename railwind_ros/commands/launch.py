"""`railwind launch`: start the node graph (ros2 launch is not on PyPI).

One process per node, supervised. A node that exits unexpectedly is restarted with a back-off; a
node that crashes more than ``--max-restarts`` times within ``--restart-window`` seconds is given
up, and **the rest of the graph stays up**: the sites it served go fail-safe through the downstream
watchdogs (no readings -> the gust node's INVALID estimates; no estimates or predictions -> the
warning node's fail-safe RESTRICT within ``prediction_timeout_s``). The crash counter is a sliding
window, so a node that has run for a whole window since its last crash has a full budget again.

A node that exits with status 2 refused its configuration (bad parameter, bad site file, a UDP port
it cannot bind): restarting cannot help, so it is never restarted. On the first start that stops the
whole graph with status 2 (fix the configuration); later, only that node is given up.

``--isolate-sites`` runs ingest, gust and predictor once per site (in the namespace ``/<site_id>``),
so a node that cannot be kept up takes down the protection of its own site only, and the other
sites keep running normally. trains and warning serve every site.

``--wayside`` runs ingest, gust and predictor as one ``wayside`` process
(``railwind_ros/nodes/wayside.py``: the same three nodes, readings and estimates handed over in
memory instead of over DDS; with ``--without predictor``, ingest and gust only), as a wayside
computer runs its sites: two DDS hops less per reading, which is what lets the commuter bag replay
losslessly at 200x and cuts the sample-to-warning latency (``railwind bench graph`` measures both
beside the separate processes). The nodes are supervised as one: a crash restarts all of them.

Everything after ``--ros-args`` is passed to every node (namespace, remaps, parameters, log level);
prefix a parameter with a node name to set it on one node only:
``railwind launch --ros-args -p warning:prediction_timeout_s:=2.0``.

Ctrl-C (SIGINT) or SIGTERM stops every node cleanly. ``--single-process`` runs all nodes in this
process on a ``MultiThreadedExecutor`` instead (no supervision). ``--list-params`` prints every
node parameter with its range and exits.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from railwind_ros.commands._args import integer, quantity
from railwind_ros.errors import RailwindError

NODES = ("ingest", "gust", "trains", "predictor", "warning")
#: Nodes that ``--isolate-sites`` runs once per site (``wayside``: ingest, gust and predictor in one process).
PER_SITE = ("ingest", "gust", "wayside", "predictor")
#: Exit status of a node that refused its configuration (railwind_ros/nodes/common.py: run_node).
CONFIG_ERROR = 2


class LaunchError(RailwindError):
    """The graph could not be started."""


@dataclass
class RestartBudget:
    """At most ``max_restarts`` restarts of one node within any ``window_s`` seconds (sliding window).

    ``crashed(now)`` records a crash and says whether the node may be restarted: the crash that
    would be restart number ``max_restarts + 1`` within the window is refused. Crashes older than the
    window are forgotten, so the count resets after a healthy period of ``window_s``.
    """

    max_restarts: int = 5
    window_s: float = 60.0
    _crashes: deque[float] = field(default_factory=deque)

    def crashed(self, now: float) -> bool:
        self._crashes.append(now)
        while self._crashes and self._crashes[0] <= now - self.window_s:
            self._crashes.popleft()
        return len(self._crashes) <= self.max_restarts

    @property
    def recent(self) -> int:
        """Crashes within the window, as of the last call."""
        return len(self._crashes)


@dataclass(frozen=True)
class Unit:
    """One supervised node process: ``node`` (module name), the site it serves (or None: all)."""

    node: str
    site_id: str | None = None
    site_file: str | None = None
    options: tuple[str, ...] = ()  # the node module's own options, before --ros-args

    @property
    def label(self) -> str:
        return self.node if self.site_id is None else f"{self.site_id}/{self.node}"


def _site_arg(s: str) -> str:
    return str(Path(s).resolve()) if Path(s).exists() else s


def units(args: argparse.Namespace) -> list[Unit]:
    """The processes to start."""
    names = [n for n in NODES if n not in (args.without or [])]
    if getattr(args, "wayside", False):
        if "ingest" not in names or "gust" not in names:
            raise LaunchError("--wayside runs ingest and gust together: it cannot go with --without ingest or gust")
        opts = () if "predictor" in names else ("--no-predictor",)
        names = ["wayside" if n == "ingest" else n for n in names if n not in ("gust", "predictor")]
    else:
        opts = ()

    def options(n: str) -> tuple[str, ...]:
        return opts if n == "wayside" else ()

    if not getattr(args, "isolate_sites", False):
        return [Unit(n, options=options(n)) for n in names]
    from railwind_ros.monitoring.site import load_site

    sites = [(load_site(s).site_id, s) for s in args.site]
    ids = [sid for sid, _ in sites]
    if len(set(ids)) != len(ids):
        raise LaunchError(f"--site: a site given twice ({', '.join(sorted({i for i in ids if ids.count(i) > 1}))})")
    out = []
    for n in names:
        if n in PER_SITE:
            out += [Unit(n, sid, f, options(n)) for sid, f in sites]
        else:
            out.append(Unit(n, options=options(n)))
    return out


def node_command(name: str, args: argparse.Namespace, unit: Unit | None = None) -> list[str]:
    """The command line of one node process."""
    cmd = [sys.executable, "-m", f"railwind_ros.nodes.{name}", *(unit.options if unit else ()), "--ros-args"]
    if args.params:
        cmd += ["--params-file", str(Path(args.params).resolve())]
    if unit is not None and unit.site_file is not None:
        cmd += ["-r", f"__ns:=/{unit.site_id}", "-p", f"site_files:=[{_site_arg(unit.site_file)}]"]
    elif args.site:
        cmd += ["-p", "site_files:=[" + ",".join(_site_arg(s) for s in args.site) + "]"]
    if args.policy and name == "warning":
        cmd += ["-p", f"policy:={args.policy}"]
    if args.use_sim_time:
        cmd += ["-p", "use_sim_time:=true"]
    cmd += ["--log-level", args.log_level]
    cmd += list(getattr(args, "ros_args", None) or [])
    return cmd


def _log(text: str) -> None:
    print(f"[launch] {text}", file=sys.stderr, flush=True)


def _supervise(args: argparse.Namespace) -> int:
    todo = units(args)
    env = dict(os.environ)
    procs: dict[Unit, subprocess.Popen] = {}
    budgets = {u: RestartBudget(args.max_restarts, args.restart_window) for u in todo}
    runs = dict.fromkeys(todo, 0)
    pending: dict[Unit, float] = {}  # unit -> monotonic time of its restart (back-off)
    given_up: list[Unit] = []
    stopping = False

    def stop(signum: int, _frame: object) -> None:
        nonlocal stopping
        stopping = True

    def start(u: Unit) -> None:
        procs[u] = subprocess.Popen(node_command(u.node, args, u), env=env)
        runs[u] += 1

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    for u in todo:
        start(u)
    _log(f"started {', '.join(f'{u.label} (pid {p.pid})' for u, p in procs.items())}")
    status = 0
    while not stopping:
        time.sleep(0.1)
        now = time.monotonic()
        for u, t in list(pending.items()):
            if now >= t and not stopping:
                del pending[u]
                start(u)
                _log(f"{u.label} restarted (pid {procs[u].pid})")
        for u, p in list(procs.items()):
            rc = p.poll()
            if rc is None or stopping or u in pending:
                continue
            del procs[u]
            if rc == CONFIG_ERROR and runs[u] == 1:
                _log(f"{u.label} refused its configuration (exit 2, see its error above); stopping the graph")
                stopping, status = True, CONFIG_ERROR
                break
            if rc == CONFIG_ERROR:
                ok, why = False, "refused its configuration on a restart (exit 2)"
            else:
                ok = budgets[u].crashed(now)
                why = f"{budgets[u].recent} exits within {args.restart_window:g} s"
            if not ok:
                given_up.append(u)
                scope = f"site {u.site_id}" if u.site_id else "every site it serves"
                _log(f"{u.label} exited with status {rc}: {why}; given up. The rest of the graph keeps running; "
                     f"{scope} goes fail-safe through the downstream watchdogs")
                status = 1
                continue
            delay = min(2.0, 0.2 * 2 ** min(budgets[u].recent, 4))
            _log(f"{u.label} exited with status {rc}; restart in {delay:.1f} s "
                 f"({budgets[u].recent}/{args.max_restarts} within {args.restart_window:g} s)")
            pending[u] = now + delay
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + 10
    for p in procs.values():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
    _log("stopped" + (f"; given up: {', '.join(u.label for u in given_up)}" if given_up else ""))
    return status


def _single_process(args: argparse.Namespace) -> int:
    import importlib

    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

    ros_args = node_command("x", args)[4:]
    rclpy.init(args=["railwind_launch", "--ros-args", *ros_args])
    classes = {"ingest": "IngestNode", "gust": "GustNode", "trains": "TrainsNode", "predictor": "PredictorNode",
               "warning": "WarningNode"}
    nodes = []
    try:
        for n in NODES:
            if n in (args.without or []):
                continue
            mod = importlib.import_module(f"railwind_ros.nodes.{n}")
            nodes.append(getattr(mod, classes[n])())
        ex = MultiThreadedExecutor(num_threads=4)
        for node in nodes:
            ex.add_node(node)
        ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _run(args: argparse.Namespace) -> int:
    if args.list_params:
        from railwind_ros.nodes.params import table

        print(table(markdown=args.list_params == "markdown"))
        return 0
    if args.params and not Path(args.params).is_file():
        raise LaunchError(f"{args.params}: no such params file")
    if args.max_restarts < 0 or not 0 < args.restart_window < 1e6:
        raise LaunchError("--max-restarts must be >= 0 and --restart-window in (0, 1e6) s")
    if args.single_process and (args.isolate_sites or args.wayside):
        raise LaunchError(f"{'--isolate-sites' if args.isolate_sites else '--wayside'} needs one process per node "
                          "(not --single-process)")
    if args.isolate_sites and not args.site:
        # the per-site processes are made from --site; sites only in a params file would be served
        # by trains and warning but by no ingest/gust/predictor
        raise LaunchError("--isolate-sites needs the sites on the command line (--site S, repeatable)")
    _secure_setup(args)
    return _single_process(args) if args.single_process else _supervise(args)


def _secure_setup(args: argparse.Namespace) -> None:
    """A development key if there is none (nodes sign and verify); the network switch for the nodes."""
    from railwind_ros import dds
    from railwind_ros.monitoring.security import ensure_key_file

    ensure_key_file(notice=lambda s: print(f"[launch] {s}", file=sys.stderr, flush=True))
    if args.open_network:
        os.environ[dds.NETWORK_ENV] = "open"
    dds.apply()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "launch",
        help="start the node graph (ingest, gust, trains, predictor, warning)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--params", help="ROS 2 params YAML file passed to every node (--params-file)")
    p.add_argument(
        "--site",
        action="append",
        help="site YAML name or path (repeatable); default: the params file's, else field-test",
    )
    p.add_argument("--policy", help="warning policy name or YAML path (railwind, jr-east-2006)")
    p.add_argument(
        "--use-sim-time", action="store_true", help="nodes follow /clock (replay with `railwind bag play --clock`)"
    )
    p.add_argument("--without", action="append", choices=NODES, help="do not start this node (repeatable)")
    p.add_argument("--single-process", action="store_true", help="all nodes in this process, multi-threaded executor")
    p.add_argument(
        "--isolate-sites",
        action="store_true",
        help="one ingest, gust and predictor process per site (needs --site), so a failing node affects one site",
    )
    p.add_argument(
        "--wayside",
        action="store_true",
        help="ingest, gust and predictor in one process (readings and estimates in memory, no DDS hop), "
             "as a wayside computer runs its sites",
    )
    p.add_argument(
        "--max-restarts",
        type=integer(0, 1000, "restarts"),
        default=5,
        help="restarts of a node within --restart-window before it is given up (default: 5)",
    )
    p.add_argument(
        "--restart-window",
        type=quantity(0.0, 86_400.0, "s", low_open=True),
        default=60.0,
        metavar="S",
        help="sliding window of the restart limit [s] (default: 60); a node up that long has a full budget again",
    )
    p.add_argument(
        "--open-network",
        action="store_true",
        help=(
            "DDS reachable from other hosts (multi-host deployment; same as RAILWIND_NETWORK=open); "
            "default: loopback only"
        ),
    )
    p.add_argument("--log-level", default="info", choices=["debug", "info", "warn", "error"], help="node log level")
    p.add_argument("--list-params", nargs="?", const="text", choices=["text", "markdown"],
                   help="print every node parameter with its default, range and reason, and exit")
    p.add_argument("--ros-args", nargs=argparse.REMAINDER, dest="ros_args", metavar="ARG",
                   help="everything after it goes to every node: -r __ns:=/x, -r from:=to, -p [node:]name:=value, "
                        "--params-file F, --log-level L")
    p.set_defaults(func=_run)
