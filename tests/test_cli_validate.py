"""`railwind validate --quick`: one table of the paper's numbers beside ours (issue 12).

The command runs once for the module. Rows are asserted to pass where the tolerance is honest
(inputs the paper gives, the paper's own identifications, trends); rows whose inputs are
estimates without a source are asserted to carry their source and a sensitivity line, not to
pass.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any

import pytest

from railwind_ros.cli import main
from railwind_ros.physics.validation import Row

pytestmark = pytest.mark.slow

FIGURES = (
    "fig09b_vehicle_centre_wind.png",
    "fig11a_model_roll.png",
    "fig12_model_qsa_vs_mbs.png",
    "fig18_e233_wheel_unloading.png",
    "fig19_daf_vs_passing_time.png",
    "fig21_daf_formula_vs_simulation.png",
)


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict[str, Any], Path]:
    out = tmp_path_factory.mktemp("validate")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["validate", "--quick", "--out", str(out), "--no-progress", "--json"])
    return code, json.loads(buf.getvalue(), parse_constant=_not_strict), out


def _not_strict(c: str) -> None:
    pytest.fail(f"validate --json printed {c}: not strict JSON (NaN and infinities must be null)")


def _rows(doc: dict[str, Any], group: str, contains: str = "") -> list[dict[str, Any]]:
    rows = [r for r in doc["rows"] if r["group"] == group and contains in r["item"]]
    assert rows, f"no row {group!r} / {contains!r}"
    return rows


def test_exit_status_is_non_zero_exactly_when_a_checked_number_fails(run) -> None:  # type: ignore[no-untyped-def]
    code, doc, out = run
    failed = [r for r in doc["rows"] if r["passed"] is False]
    assert doc["failed"] == len(failed)
    assert code == (1 if failed else 0)
    saved = json.loads((out / "validate.json").read_text(), parse_constant=_not_strict)
    assert saved["rows"] == doc["rows"]


def test_figures_like_the_papers_are_written(run) -> None:  # type: ignore[no-untyped-def]
    _, doc, out = run
    for name in FIGURES:
        path = out / name
        assert path.is_file(), name
        assert path.stat().st_size > 5000, name
    assert sorted(Path(p).name for p in doc["figures"]) == sorted(FIGURES)


def test_every_row_has_paper_ours_difference_tolerance_and_a_note(run) -> None:  # type: ignore[no-untyped-def]
    _, doc, _ = run
    for r in doc["rows"]:
        assert set(r) >= {"paper", "ours", "difference", "tolerance", "passed", "note"}
        assert r["note"], r["item"]
        if r["kind"] in ("abs", "rel"):
            assert r["tolerance"] is not None
            assert r["difference"] is not None


def test_inputs_the_paper_gives_and_its_identifications_pass(run) -> None:  # type: ignore[no-untyped-def]
    _, doc, _ = run
    for r in _rows(doc, "Table 5") + _rows(doc, "Table 9"):
        assert r["passed"], r["item"]
    for item in ("identified: frequency", "identified: damping"):
        (r,) = _rows(doc, "Table A1", item)
        assert r["passed"], r
    for r in _rows(doc, "Table A2"):
        assert r["passed"], r
    (case1,) = _rows(doc, "Table 8", "case 1")
    assert case1["passed"]


def test_trends_and_steady_state_of_the_e233_pass(run) -> None:  # type: ignore[no-untyped-def]
    _, doc, _ = run
    for r in _rows(doc, "Fig. 18"):
        assert r["passed"], r
    (slow,) = _rows(doc, "Eqs. 35/39/40", "L = 40 m")
    assert slow["passed"], slow  # the long, slow gust: DAF ~ 1 as Eq. 35 says
    (falls,) = _rows(doc, "Fig. 19", "falls")
    assert falls["passed"]


def test_misses_name_their_estimated_inputs_and_show_a_sensitivity_line(run) -> None:  # type: ignore[no-untyped-def]
    _, doc, _ = run
    for r in _rows(doc, "Table 6", "max roll with"):
        if not r["passed"]:
            assert "estimate" in r["note"]
    sens6 = [r for r in _rows(doc, "Table 6", "sensitivity") if r["kind"] == "sensitivity"]
    assert {"C_M = 0" in r["item"] for r in sens6} == {True, False}
    assert all("->" in r["note"] for r in sens6)
    sens = _rows(doc, "Eqs. 35/39/40", "sensitivity")
    labels = " ".join(r["item"] for r in sens)
    assert "bump stops out of reach" in labels
    assert "C_M = 0" in labels
    assert "per car" in labels
    for r in _rows(doc, "Eqs. 35/39/40", "DAF at L = 5 m"):
        assert "estimates, no source" in r["note"]
    # the bump-stop sensitivity takes the stops out of the QSA's D_static too (consistent), and
    # the old MBS-only variant stays beside it
    assert "bump stops out of reach (MBS and QSA)" in labels
    assert "MBS only" in labels
    (r2_free,) = _rows(doc, "Eq. 35", "sensitivity: R^2")
    assert r2_free["kind"] == "sensitivity" and "->" in r2_free["note"]
    # Fig. 12's misses (the model car overturns) with the estimated coefficients scaled
    sens12 = [r for r in _rows(doc, "Fig. 12", "sensitivity") if r["kind"] == "sensitivity"]
    assert len(sens12) == 2 and all("no source" in r["note"] and "->" in r["note"] for r in sens12)
    # each estimated stop alone and the ends of its plausible range, and the clearance it needs
    assert "lateral bump stop alone" in labels and "vertical bump stops alone" in labels
    assert "clearances lateral 20 mm, vertical 25 mm" in labels
    assert "stiffnesses x 2" in labels
    (travel,) = _rows(doc, "Eqs. 35/39/40", "bump-stop travel")
    assert travel["kind"] == "info" and "no source" in travel["note"]
    # with the stops free, the U0 = 20 m/s points pass the estimated 25 mm lateral clearance
    assert travel["ours"] > 25.0


def test_the_daf_is_split_into_overshoot_and_steady_gap_and_checked_where_stops_stay_free(run) -> None:  # type: ignore[no-untyped-def]
    _, doc, _ = run
    for r in _rows(doc, "Eqs. 35/39/40", "DAF split"):
        assert r["kind"] == "info" and "D_static" in r["note"]
        assert r["ours"] > 1.0
    # Table 7 case 1 at 120 km/h (U0 = 10 m/s): the estimated stops stay free, the miss is small
    (low,) = _rows(doc, "Eqs. 35/39/40", "L = 5 m, U0 = 10 m/s")
    assert low["passed"], low
    (u0,) = _rows(doc, "Eq. 35", "independent of U0")
    assert u0["kind"] == "true" and "out of reach" in u0["note"]


@pytest.mark.parametrize(
    ("row", "passed"),
    [
        (Row("g", "i", 1.0, 1.05, 0.1, "rel"), True),
        (Row("g", "i", 1.0, 1.2, 0.1, "rel"), False),
        (Row("g", "i", 2.25, 3.1, None, "max"), False),
        (Row("g", "i", 2.25, 2.0, None, "max"), True),
        (Row("g", "i", 1.0, 0.0, None, "true"), False),
        (Row("g", "i", 1.0, float("nan"), 0.1, "abs"), False),
        (Row("g", "i", None, 3.0, None, "sensitivity"), None),
    ],
)
def test_row_pass_fail_rules(row: Row, passed: bool | None) -> None:
    assert row.passed is passed
