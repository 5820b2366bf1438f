"""`railwind compare-policies`: both policies scored on a bag, one JSON object."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from railwind_ros.analysis.policy_compare import replay, score, true_ratios
from railwind_ros.cli import main
from railwind_ros.monitoring.policy import FixedRulePolicy, PhysicsPolicy

ROOT = Path(__file__).resolve().parent.parent


def test_compare_policies_json_has_a_member_per_policy_with_the_three_scores(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["compare-policies", str(ROOT / "bags" / "faulty-sensors"), "--danger", "qsa", "--json"]) == 0
    # strict JSON: with --danger qsa no multibody ratio exists (it was printed as NaN, which jq refuses)
    out = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"not strict JSON: {c}"))
    assert out["truth"]["max_mbs_over_qsa"] is None
    for name in ("fixed_rule", "railwind"):
        assert set(out[name]) == {"restricted_time_s", "speed_taken_time_s", "trains_restricted", "missed_dangers",
                                  "unjudged"}
        assert 0 <= out[name]["speed_taken_time_s"] <= out[name]["restricted_time_s"]
    assert out["passages"] == 9 and out["danger_model"] == "qsa"


def test_every_train_a_policy_lets_enter_is_a_missed_danger_when_every_speed_is_dangerous() -> None:
    bag = ROOT / "bags" / "faulty-sensors"
    pols = {"fixed_rule": FixedRulePolicy(), "railwind": PhysicsPolicy()}
    sites, passages, restricted = replay(bag, pols)
    true_ratios(sites, passages, danger="qsa", policies=list(pols))
    base = score(passages, restricted, 0.9)
    # make every passage a danger at every speed: each one a policy let enter is now a missed danger
    for p in passages:
        p.d_true = dict.fromkeys(p.d_true, 5.0)
    worst = score(passages, restricted, 0.9)
    for name in pols:
        stopped = sum(1 for p in passages if p.run_speed(name) is None)
        assert worst[name]["missed_dangers"] == len(passages) - stopped
        assert worst[name]["missed_dangers"] >= base[name]["missed_dangers"]


def test_missing_bag_is_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare-policies", "/nonexistent/bag"]) == 2
    assert "no such file" in capsys.readouterr().err
