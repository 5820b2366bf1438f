"""The table of every ``railwind`` sub-command: its module in :mod:`railwind_ros.commands`, its group
in ``railwind --help`` and its one-line help. Data only: :mod:`railwind_ros.cli` reads it to show
``--help`` without importing any command module, and :mod:`railwind_ros.commands._args` to give each
sub-parser its help (so the commands need not import the CLI above them).
"""

from __future__ import annotations

from typing import NamedTuple


class Command(NamedTuple):
    """One sub-command: its module in :mod:`railwind_ros.commands`, its group in ``--help``, its help."""

    module: str
    group: str
    help: str


#: Groups in the order ``railwind --help`` shows them.
GROUPS = (
    ("operate", "run the node graph and watch it"),
    ("wind", "wind records and gusts"),
    ("vehicle", "wheel unloading: quasi-static analysis, multibody model, DAF"),
    ("bags", "recorded data"),
    ("evaluate", "scores, validation, benchmarks and reports"),
)

#: Every sub-command, by name. Keep sorted within a group (``tests/test_cli_front.py`` checks it).
COMMANDS: dict[str, Command] = {
    "demo": Command("demo", "operate", "run the main job on the bundled field-test bag (real processes, real DDS)"),
    "key": Command("key", "operate", "make and list the keys that sign railwind messages"),
    "launch": Command("launch", "operate", "start the node graph (ingest, gust, trains, predictor, warning)"),
    "params": Command("params", "operate", "every node parameter with its default, hard range and reason"),
    "watch": Command("watch", "operate", "operator console: current warning per site and train, live"),
    "gust": Command("gust", "wind", "3-s average gust (Eq. B2) and spatial average (Eq. B1) of anemometer CSV records"),
    "tunnel-wind": Command(
        "tunnel_wind", "wind", "v_c(t) by Eq. (1) and Eq. (4) and the forces of Eqs. (7)-(9) for a tunnel-exit gust"
    ),
    "cwc": Command("cwc", "vehicle", "characteristic wind curve: critical wind speed (D = D_lim) over train speeds"),
    "daf-study": Command("mbs", "vehicle", "the DAF study of Section 3.3: Tables 7 x 8 x 9, fitted a, b, planes, R^2"),
    "eigen": Command(
        "mbs", "vehicle", "eigenvalues of the 31-DOF model: f_n, equivalent damping (Eqs. 36-38), lowest modes"
    ),
    "identify": Command("mbs", "vehicle", "identification: E233 roll inertia from f_n (Table 8); model-103 Appendix A"),
    "mbs": Command(
        "mbs", "vehicle", "one tunnel-exit run of the 31-DOF model: max D, D_static, DAF (Eq. 33), roll, lateral"
    ),
    "model-test": Command("mbs", "vehicle", "the running-vehicle test of Section 3.1: Table 6 and Fig. 12"),
    "qsa": Command(
        "qsa", "vehicle", "wheel unloading ratio D by the quasi-static 2-D model for one wind and train speed"
    ),
    "safe-speed": Command(
        "cwc", "vehicle", "highest train speed keeping D <= D_lim at a given wind (the warning's advice)"
    ),
    "steady-factor": Command(
        "mbs", "vehicle", "steady multibody D over quasi-static D by train speed: the factor the predictor applies"
    ),
    "bag": Command("bag", "bags", "make, replay, record, inspect and convert MCAP bags"),
    "bench": Command(
        "bench", "evaluate", "run the benchmarks (speed as ratios against a baseline measured in the same run)"
    ),
    "compare-policies": Command(
        "compare_policies", "evaluate", "score railwind's policy against the fixed wind rule on a bag"
    ),
    "validate": Command(
        "validate",
        "evaluate",
        "the paper's checkable numbers beside ours, with sources and sensitivities; exit 1 on a miss",
    ),
    "report": Command("report", "evaluate", "write an HTML page with figures of a recorded run (e.g. make demo's)"),
}
