"""The honest score and the per-passage table of `railwind compare-policies`, on a hand-made bag
with one known danger and one known safe passage."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from railwind_ros.analysis.policy_compare import (
    _speed_taken,
    danger_count,
    passage_rows,
    replay,
    score,
    true_ratios,
)
from railwind_ros.bag.generate import Passage, write_scenario
from railwind_ros.cli import main
from railwind_ros.monitoring.policy import FixedRulePolicy, PhysicsPolicy
from railwind_ros.monitoring.site import load_site

SPEED = 80.0 / 3.6


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Field-test site: a 48 m/s northerly (38 m/s at the vehicle, D about 1.2 at 80 km/h) for 500 s,
    then 5 m/s (D about 0.2); train DANGER arrives at 300 s in the storm, SAFE at 2500 s in the calm
    (after the fixed rule's 30-min hold)."""
    site = load_site("field-test")
    t = np.arange(1, 5201) * 0.5
    u = np.where(t < 500, 48.0 + np.sin(2 * np.pi * t / 37.0), 5.0 + 0.2 * np.sin(2 * np.pi * t / 23.0))
    speed = np.round(np.repeat(u[None, :], 3, axis=0), 3)
    direction = np.zeros_like(speed)  # from the north: normal to the eastbound track
    out = tmp_path_factory.mktemp("handmade") / "one-danger-one-safe"
    write_scenario(out, site, t, speed, direction, [Passage("DANGER", "e233", 300.0, SPEED, 1),
                                                   Passage("SAFE", "e233", 2500.0, SPEED, -1)])
    return out


def _policies() -> dict[str, object]:
    never = FixedRulePolicy(restrict_gust_mps=1e3, stop_gust_mps=2e3, name="never")  # a rule that never acts
    return {"fixed_rule": FixedRulePolicy(), "railwind": PhysicsPolicy(), "never": never}


@pytest.mark.parametrize("danger", ["qsa", "mbs"])
def test_passage_table_of_one_danger_and_one_safe_passage(bag: Path, danger: str) -> None:
    pols = _policies()
    sites, passages, restricted = replay(bag, pols)
    truth = true_ratios(sites, passages, danger=danger, limit=0.9, policies=list(pols))
    rows = {r["train"]: r for r in passage_rows(passages, list(pols), 0.9)}
    d, s = rows["DANGER"], rows["SAFE"]
    assert d["danger"] and d["d_true_own_speed"] > 1.0
    assert not s["danger"] and s["d_true_own_speed"] < 0.5
    assert danger_count(passages, 0.9) == 1
    # the fixed rule stops the train at a 38 m/s gust: it does not enter
    assert (d["fixed_rule_level"], d["fixed_rule_run_speed_mps"], d["fixed_rule_outcome"]) == ("STOP", 0.0, "safe")
    # railwind restricts it to a speed whose true ratio, over the slower (longer) exposure, is within the limit
    print(f"\nrailwind: {d['railwind_run_speed_mps'] * 3.6:.1f} km/h, true D {d['railwind_d_true']:.4f} ({danger})")
    assert d["railwind_level"] == "RESTRICT" and 15 / 3.6 <= d["railwind_run_speed_mps"] < SPEED
    assert d["railwind_d_true"] <= 0.9 and d["railwind_outcome"] == "safe" and d["railwind_truth"] == danger
    # a rule that never acts lets it run at its own speed: missed, at the own-speed ratio
    assert d["never_level"] == "NORMAL" and d["never_outcome"] == "missed"
    assert d["never_d_true"] == pytest.approx(d["d_true_own_speed"])
    for name in pols:
        assert s[f"{name}_level"] == "NORMAL" and s[f"{name}_outcome"] == "safe"
        assert s[f"{name}_run_speed_mps"] == pytest.approx(SPEED)
    res = score(passages, restricted, 0.9)
    assert [res[n]["missed_dangers"] for n in pols] == [0, 0, 1]
    assert [res[n]["trains_restricted"] for n in pols] == [1, 1, 0]
    if danger == "mbs":  # the storm passage is integrated, the calm one screened (its doubled-pressure bound is low)
        assert truth.integrated >= 1 and truth.screened >= 1 and s["railwind_truth"] == "qsa (screened)"
        assert truth.wheel_lift >= 1 and d["never_truth"] == "qsa (wheel lift)"  # D = 1.2 at its own speed


def test_in_a_steady_storm_the_recommended_speed_is_safe_under_the_multibody_truth_too(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A 50 m/s storm that hardly varies (+-0.05 m/s): the forecast adds almost nothing, so the
    recommended speed sits right at the limit of the model it was computed with. With the
    quasi-static analysis alone that speed's multibody truth was over the limit (0.908 at 34.6 km/h,
    a miss); with the multibody's steady factor in the predictor (physics/mbs/steady.py) it is
    within it under both truths."""
    import railwind_ros.monitoring.prediction as prediction

    site = load_site("field-test")
    t = np.arange(1, 5201) * 0.5
    u = np.where(t < 500, 50.0 + 0.05 * np.sin(2 * np.pi * t / 7.0), 5.0 + 0.2 * np.sin(2 * np.pi * t / 23.0))
    speed = np.round(np.repeat(u[None, :], 3, axis=0), 3)
    storm = tmp_path / "steady-storm"
    write_scenario(storm, site, t, speed, np.zeros_like(speed), [Passage("DANGER", "e233", 300.0, SPEED, 1),
                                                                 Passage("SAFE", "e233", 2500.0, SPEED, -1)])

    def danger_row(truth: str) -> dict[str, object]:
        sites, passages, _ = replay(storm, {"railwind": PhysicsPolicy()})
        true_ratios(sites, passages, danger=truth, limit=0.9, policies=["railwind"])
        row = {r["train"]: r for r in passage_rows(passages, ["railwind"], 0.9)}["DANGER"]
        print(f"\n{truth}: railwind {row['railwind_level']} {row['railwind_run_speed_mps'] * 3.6:.1f} km/h, "
              f"true D {row['railwind_d_true']:.4f}, {row['railwind_outcome']}")
        return row

    for truth in ("mbs", "qsa"):
        d = danger_row(truth)
        assert d["danger"] and d["railwind_level"] == "RESTRICT" and d["railwind_truth"] == truth
        assert 15 / 3.6 <= d["railwind_run_speed_mps"] < SPEED
        assert d["railwind_d_true"] <= 0.9 and d["railwind_outcome"] == "safe"
    # the same storm without the factor: the test can fail
    monkeypatch.setattr(prediction, "steady_factor", lambda name: None)
    d = danger_row("mbs")
    assert d["railwind_level"] == "RESTRICT" and d["railwind_d_true"] > 0.9 and d["railwind_outcome"] == "missed"


def test_a_slowed_train_whose_ratio_is_still_over_the_limit_is_a_miss(bag: Path) -> None:
    """The old score counted any slowing as safe: a restriction to 75 km/h in a 40 m/s gust is not."""
    slow = FixedRulePolicy(restrict_gust_mps=20.0, restrict_speed_mps=75 / 3.6, stop_gust_mps=1e3, name="slow")
    sites, passages, restricted = replay(bag, {"slow": slow})
    true_ratios(sites, passages, danger="qsa", limit=0.9, policies=["slow"])
    row = {r["train"]: r for r in passage_rows(passages, ["slow"], 0.9)}["DANGER"]
    assert row["slow_level"] == "RESTRICT" and row["slow_run_speed_mps"] == pytest.approx(75 / 3.6)
    assert row["slow_d_true"] > 0.9 and row["slow_outcome"] == "missed"
    assert score(passages, restricted, 0.9)["slow"] == {"restricted_time_s": restricted["slow"], "trains_restricted": 1,
                                                        "missed_dangers": 1, "unjudged": 0}


def test_speed_weighted_time_counts_the_share_of_speed_a_restriction_takes(bag: Path) -> None:
    """A rule that restricts 80 km/h trains to 75 km/h takes 1/16 of their speed: its speed-weighted
    time is 1/16 of its restricted time; one that stops them takes all of it."""
    slow = FixedRulePolicy(restrict_gust_mps=20.0, restrict_speed_mps=75 / 3.6, stop_gust_mps=1e3, name="slow")
    stop = FixedRulePolicy(restrict_gust_mps=20.0, stop_gust_mps=20.5, name="stop")
    sites, passages, restricted = replay(bag, {"slow": slow, "stop": stop})
    res = score(passages, restricted, 0.9, sites)
    # counted while DANGER approaches in the storm: from its report 90 s ahead to its passing 20 s after
    assert restricted["slow"] == pytest.approx(110.0, abs=1.0) and restricted["stop"] == pytest.approx(110.0, abs=1.0)
    assert res["slow"]["speed_taken_time_s"] == pytest.approx(restricted["slow"] * (1 - 75 / 80))
    assert res["stop"]["speed_taken_time_s"] == pytest.approx(restricted["stop"])
    assert "speed_taken_time_s" not in score(passages, restricted, 0.9)["slow"]  # needs the replay's site logs


@pytest.mark.parametrize(("level", "limit_kmh", "own_kmh", "share"), [
    (3, 0.0, 80.0, 1.0), (2, 20.0, 80.0, 0.75), (2, 90.0, 80.0, 0.0), (1, 20.0, 80.0, 0.0), (0, math.inf, 80.0, 0.0),
    (2, 20.0, math.nan, 1.0), (2, 20.0, 0.0, 1.0), (2, -5.0, 80.0, 1.0),
])
def test_share_of_speed_taken(level: int, limit_kmh: float, own_kmh: float, share: float) -> None:
    assert _speed_taken(level, limit_kmh / 3.6, own_kmh / 3.6) == pytest.approx(share)


def test_cli_writes_the_passage_table_and_the_plot(
    bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    table, png = tmp_path / "passages.csv", tmp_path / "plot.png"
    assert (
        main(["compare-policies", str(bag), "--danger", "qsa", "--passages", str(table), "--plot", str(png), "--quiet"])
        == 0
    )
    out = capsys.readouterr().out
    assert "1 with a true ratio above D_lim = 0.90" in out
    rows = list(csv.DictReader(table.open()))
    assert [r["train"] for r in rows] == ["DANGER", "SAFE"]
    assert float(rows[0]["speed_kmh"]) == pytest.approx(80.0)
    assert rows[0]["railwind_outcome"] == "safe" and rows[0]["fixed_rule_level"] == "STOP"
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert (
        main(["compare-policies", str(bag), "--danger", "qsa", "--passages", "/nonexistent/dir/x.csv", "--quiet"]) == 2
    )
    assert "cannot write passage table" in capsys.readouterr().err


def test_a_gust_rising_while_the_train_approaches_raises_its_level_before_arrival(tmp_path: Path) -> None:
    """Reported at 210 s in a calm; the storm starts at 260 s; the train arrives at 300 s: every new
    estimate re-evaluates it, and the level in effect at arrival is the raised one."""
    sites, row = _storm_before_arrival(tmp_path / "rising", 260.0)
    assert row["danger"] and row["railwind_level"] in ("RESTRICT", "STOP") and row["railwind_outcome"] == "safe"
    log = sites["field_test"]
    raised = [ts for ts, flag in zip(log.t_s, log.restricted["railwind"], strict=True) if flag]
    # within seconds of the storm's onset, 35 s before arrival
    assert raised and 260 <= raised[0] - 1_768_467_600 <= 265


def test_a_restriction_raised_in_the_last_30_s_before_arrival_does_not_protect_the_passage(tmp_path: Path) -> None:
    """The same train, the storm starting at 285 s, 15 s before its arrival: railwind raises its level
    at once, but a warning in the last alert margin (30 s) cannot reach the driver: the decision that
    counts is the NORMAL of 270 s, and the dangerous passage is a miss."""
    sites, row = _storm_before_arrival(tmp_path / "too-late", 285.0)
    log = sites["field_test"]
    raised = [ts for ts, flag in zip(log.t_s, log.restricted["railwind"], strict=True) if flag]
    assert raised and raised[0] - 1_768_467_600 < 300  # it did restrict before arrival ...
    assert row["danger"] and row["railwind_level"] == "NORMAL" and row["railwind_outcome"] == "missed"  # ... too late


def _storm_before_arrival(out: Path, storm_at_s: float) -> tuple[dict, dict]:
    """A calm (5 m/s) that turns into a 50 m/s storm at ``storm_at_s``; train LATE arrives at 300 s.
    Returns the replay's site logs and LATE's passage row (railwind, quasi-static truth)."""
    site = load_site("field-test")
    t = np.arange(1, 1001) * 0.5
    u = np.where(t < storm_at_s, 5.0, 50.0) + 0.2 * np.sin(2 * np.pi * t / 23.0)
    speed = np.round(np.repeat(u[None, :], 3, axis=0), 3)
    write_scenario(out, site, t, speed, np.zeros_like(speed), [Passage("LATE", "e233", 300.0, SPEED, 1)])
    sites, passages, _restricted = replay(out, {"railwind": PhysicsPolicy()})
    true_ratios(sites, passages, danger="qsa", limit=0.9, policies=["railwind"])
    (row,) = passage_rows(passages, ["railwind"], 0.9)
    return sites, row
