"""`railwind validate`: every checkable number of the paper beside ours, with figures.

The table (paper, ours, difference, tolerance, pass/fail, source or sensitivity of the input) is
computed by :mod:`railwind_ros.physics.validation`; this module prints it, writes the figures
like the paper's Figs. 9(b), 11(a), 12, 18, 19 and 21 and returns 1 when a checked number falls
outside its tolerance.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from railwind_ros.commands._args import integer
from railwind_ros.commands._output import dumps
from railwind_ros.commands._plot import save_figure
from railwind_ros.errors import RailwindError

if TYPE_CHECKING:
    from railwind_ros.physics.validation import Row, Validation


class ValidateCliError(RailwindError, ValueError):
    """Bad command-line input to ``railwind validate``."""


def _fmt(value: float | None, digits: int = 4) -> str:
    if value is None:
        return "-"
    if not math.isfinite(value):
        return "nan"
    return f"{value:.{digits}g}"


def _status(row: Row) -> str:
    if row.passed is None:
        return "sens" if row.kind == "sensitivity" else "info"
    return "PASS" if row.passed else "FAIL"


def _tol(row: Row) -> str:
    if row.kind == "true":
        return "holds"
    if row.kind == "max":
        return "<= paper"
    if row.tolerance is None:
        return "-"
    return f"{100 * row.tolerance:g} %" if row.kind == "rel" else f"+-{row.tolerance:g}"


def table_lines(val: Validation) -> list[str]:
    """The validation table as text lines."""
    lines = [
        f"railwind validate{' --quick' if val.quick else ''}: the paper (Ishihara, Zhang & Nagumo) beside ours",
        f"{'group':<14} {'item':<64} {'paper':>8} {'ours':>8} {'diff':>8} {'tol':>9}  result",
    ]
    group = None
    for r in val.rows:
        if r.group != group:
            group = r.group
            lines.append("")
        diff = r.difference
        d = "-" if diff is None else (f"{100 * diff:+.1f}%" if r.kind == "rel" else _fmt(diff, 3))
        lines.append(
            f"{r.group:<14} {r.item[:64]:<64} {_fmt(r.paper):>8} {_fmt(r.ours):>8} {d:>8} {_tol(r):>9}  {_status(r)}"
        )
        if r.note:
            lines.append(f"{'':<15}  {r.note}")
    checked = [r for r in val.rows if r.checked]
    lines += [
        "",
        f"{len(checked) - len(val.failed)} of {len(checked)} checked numbers within tolerance; "
        f"{len(val.failed)} outside. Time per part: " + ", ".join(f"{k} {v:.0f} s" for k, v in val.timings_s.items()),
    ]
    return lines


# --------------------------------------------------------------------------------- figures
def write_figures(val: Validation, out_dir: Path) -> list[str]:
    """Figures like the paper's 9(b), 11(a), 12, 18, 19 and 21; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from railwind_ros.physics import daf as dafm

    written: list[str] = []

    def save(fig: Any, name: str) -> None:
        path = str(out_dir / name)
        save_figure(fig, path)
        written.append(path)

    s = val.series
    if "fig9b" in s:
        d = s["fig9b"]
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(d["time_s"], d["ewf_mps"], label="equivalent wind force, Eq. (4)")
        ax.plot(d["time_s"], d["cma_mps"], "--", label="centred moving average, Eq. (1)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("wind speed at the vehicle centre [m/s]")
        ax.set_title("Fig. 9(b): model vehicle, V = 9.8 km/h, U0 = 8.8 m/s, L = 0.5 m")
        ax.legend()
        save(fig, "fig09b_vehicle_centre_wind.png")
    if "fig11a" in s:
        d = s["fig11a"]
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(d["time_s"], d["roll_deg_without"], label="MBS without irregularity")
        ax.plot(d["time_s"], d["roll_deg_with"], label="MBS with Eq. (A1)")
        ax.axhline(-2.25, color="k", ls=":", label="experiment max 2.25 deg (Table 6)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("car-body roll [deg]")
        ax.set_title("Fig. 11(a): model vehicle rolling angle")
        ax.legend()
        save(fig, "fig11a_model_roll.png")
    if "fig12" in s:
        d = s["fig12"]
        v = [r["speed_kmh"] for r in d]
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(v, [r["d_static"] for r in d], "o-", label="QSA")
        ax.plot(v, [r["d_dynamic_max"] for r in d], "s-", label="MBS max")
        for r in d:
            if r["overturned"]:
                ax.annotate("overturned", (r["speed_kmh"], r["d_dynamic_max"]), fontsize=7)
        ax.set_xlabel("train speed [km/h]")
        ax.set_ylabel("wheel unloading ratio D [-]")
        ax.set_title("Fig. 12: model vehicle, U0 = 8.8 m/s")
        ax.legend()
        save(fig, "fig12_model_qsa_vs_mbs.png")
    if "fig18" in s:
        d = s["fig18"]
        t = np.array(d["time_s"])
        fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
        titles = {
            "a": "gust duration L (U0 20 m/s, 120 km/h)",
            "b": "gust amplitude U0 (L 20 m, 120 km/h)",
            "c": "train speed (L 20 m, U0 20 m/s)",
        }
        for ax, key in zip(axes, ("a", "b", "c"), strict=True):
            for case, series, d_static in d["groups"][key]:
                (line,) = ax.plot(t, series, label=f"L {case[0]:g}, U0 {case[1]:g}, V {case[2]:g}")
                ax.axhline(d_static, color=line.get_color(), ls="--", lw=0.8)
            ax.set_ylabel("D [-]")
            ax.set_title(f"Fig. 18({key}): {titles[key]}; dashed = QSA", fontsize=9)
            ax.legend(fontsize=6)
        axes[-1].set_xlabel("time [s]")
        save(fig, "fig18_e233_wheel_unloading.png")
    if "study" in s:
        st = s["study"]
        cases = st["cases"]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
        for c in cases:
            dt = np.array(c["passing_time_s"])
            grid = np.linspace(max(dt.min(), 0.1), dt.max(), 100)
            if c["f_case"] == 1:
                a1.scatter(dt, c["daf"], s=10, label=f"zeta {100 * c['zeta']:.2f} %")
                a1.plot(grid, dafm.daf_formula(grid, c["a"], c["b"]), lw=0.8)
            if c["z_case"] == 3:
                a2.scatter(dt, c["daf"], s=10, label=f"f_n {c['f_n_hz']:.3f} Hz")
                a2.plot(grid, dafm.daf_formula(grid, c["a"], c["b"]), lw=0.8)
        a1.set_title("Fig. 19(a): f_n case 1 (0.451 Hz)")
        a2.set_title("Fig. 19(b): zeta 5.88 %")
        for ax in (a1, a2):
            ax.set_xlabel("passing time (L + L0)/V [s]")
            ax.set_ylabel("DAF [-]")
            ax.legend(fontsize=7)
        save(fig, "fig19_daf_vs_passing_time.png")
        sim, pred = [], []
        for c in cases:
            d = np.array(c["daf"])
            dt = np.array(c["passing_time_s"])
            ok = np.isfinite(d)
            sim += d[ok].tolist()
            pred += dafm.predicted_daf(
                f_n_hz=c["f_n_hz"], zeta=c["zeta"], gust_length_m=0.0, body_length_m=1.0, speed_mps=1.0 / dt[ok]
            ).tolist()
        fig, ax = plt.subplots(figsize=(5, 5))
        ax.scatter(sim, pred, s=8)
        lo, hi = min(sim + pred), max(sim + pred)
        ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
        ax.set_xlabel("DAF, our simulations")
        ax.set_ylabel("DAF, paper's formula Eqs. (35), (39), (40)")
        ax.set_title(f"Fig. 21: R^2 = {st['r2_paper_formula']:.3f} (paper 0.91)")
        save(fig, "fig21_daf_formula_vs_simulation.png")
    return written


# ------------------------------------------------------------------------------------ command
def _validate(args: argparse.Namespace) -> int:
    from railwind_ros.physics.validation import validate

    if args.workers < 1:
        raise ValidateCliError(f"--workers must be at least 1, got {args.workers}")
    out_dir = None
    if args.out:
        out_dir = Path(args.out)
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ValidateCliError(f"cannot create --out {out_dir}: {exc.strerror}") from None
    bar = None
    progress = None
    if not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(total=7, desc="validate", unit="part", file=sys.stderr)

        def progress(name: str) -> None:
            assert bar is not None
            bar.set_postfix_str(name)
            if bar.n < bar.total:
                bar.update(0 if name == "Table 5" else 1)

    try:
        val = validate(quick=args.quick, workers=args.workers, progress=progress)
    finally:
        if bar is not None:
            bar.update(bar.total - bar.n)
            bar.close()
    figures = write_figures(val, out_dir) if out_dir is not None else []
    if args.json:
        doc = val.to_dict() | {"figures": figures}
        print(dumps(doc))
    else:
        print("\n".join(table_lines(val)))
        if figures:
            print("figures: " + ", ".join(figures))
    if out_dir is not None:
        (out_dir / "validate.json").write_text(json.dumps(json.loads(dumps(val.to_dict())), indent=1))
    return 1 if val.failed else 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``validate``."""
    p = sub.add_parser(
        "validate",
        help="every checkable number of the paper beside ours (Tables 5-9, A1, A2, Eqs. 35-40)",
        description="Reproduce the paper's checkable numbers and print them in one table: "
        "paper, ours, difference, tolerance, pass/fail, and where the input behind our number "
        "comes from (or, for an estimated input without a source, a sensitivity line: how much "
        "our number moves over the plausible range of that input). Covers Table 5 (model "
        "vehicle), Tables 8-9 (f_n, Eqs. 36-38), Table A1/A2 (Appendix A), Table 6 and Fig. 12 "
        "(running-vehicle test), the DAF at three points against Eqs. 35/39/40, MBS steady = "
        "QSA and the trends of Fig. 18, and the DAF study (planes of Eqs. 39-40, R^2, maximum "
        "DAFs of Fig. 19). Exit status 1 when a checked number is outside its tolerance. "
        "--quick skips the re-identifications and runs the quick DAF study (about 2 min).",
    )
    p.add_argument("--quick", action="store_true", help="fewer speeds, quick study, no re-identification")
    p.add_argument("--out", metavar="DIR", help="write the figures and validate.json into DIR")
    p.add_argument("--workers", type=integer(1, 64, "processes"), default=2,
                   help="processes for the DAF study (default 2)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.set_defaults(func=_validate)
