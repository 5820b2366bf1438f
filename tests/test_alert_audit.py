"""The demo's verdict on a recorded alert stream: every fault an operator would see is caught."""

from __future__ import annotations

import math
from types import SimpleNamespace as NS  # noqa: N814 - short: builds many fake messages

from railwind_ros.monitoring.alert_audit import audit

T0 = 1_768_467_600.0


def stamp(t: float) -> NS:
    return NS(sec=int(t), nanosec=round((t - int(t)) * 1e9))


def alert(
    tid: str, t: float, level: int = 0, *, fail_safe: bool = False, cleared: bool = False, reason: str = ""
) -> NS:
    return NS(header=NS(stamp=stamp(t)), train_id=tid, level=level, fail_safe=fail_safe, cleared=cleared,
              reason=reason or ("cleared" if cleared else f"L{level}"), predicted_ratio=0.5,
              recommended_speed_limit_mps=math.inf)


def report(tid: str, t: float, passed: bool = False) -> NS:
    return NS(header=NS(stamp=stamp(t)), train_id=tid, passed=passed)


REPORTS = [report("A", T0 + 10), report("A", T0 + 120, True), report("B", T0 + 70), report("B", T0 + 180, True)]
RANGE = (T0, T0 + 300)


def test_a_clean_stream_passes_and_tells_final_states() -> None:
    alerts = [
        alert("A", T0 + 10, 1),
        alert("A", T0 + 10, 1),
        alert("B", T0 + 70, 2),
        alert("A", T0 + 120, cleared=True),
        alert("B", T0 + 180, cleared=True),
    ]
    v = audit(alerts, REPORTS, RANGE)
    assert v.ok and v.problems() == [] and v.passed == ["A", "B"]
    assert v.by_final_state() == {"cleared after ADVISORY": ["A"], "cleared after RESTRICT": ["B"]}
    assert len(v.trains["A"].decisions) == 1  # the re-send is not a decision


def test_every_fault_is_caught() -> None:
    alerts = [alert("A", T0 + 10, 1), alert("A", T0 + 120, cleared=True), alert("A", T0 + 121, 2, fail_safe=True),
              alert("B", T0 + 70, 2), alert("B", T0 + 200, 2, fail_safe=True), alert("C", 1.797e9, 2)]
    v = audit(alerts, REPORTS, RANGE)
    assert not v.ok
    assert [a.train_id for a in v.after_clear] == ["A"]
    assert v.passed_not_cleared == ["A", "B"]  # A's last alert is not its clear
    assert {a.train_id for a in v.ghost_fail_safes} == {"A", "B"}  # fail-safes after their passed reports
    assert [a.train_id for a in v.out_of_range] == ["C"]  # a wall-clock stamp in a bag of 2026
    assert v.unwarned == []
    assert len(v.problems()) == 4


def test_a_train_whose_only_alert_is_its_clear_is_a_fault() -> None:
    # the 200x demo's defect: the predictor fell behind, the train was cleared before any warning
    alerts = [alert("A", T0 + 10, 1), alert("A", T0 + 120, cleared=True), alert("B", T0 + 180, cleared=True)]
    v = audit(alerts, [*REPORTS, report("D", T0 + 250)], RANGE)
    assert v.passed_not_cleared == [] and v.after_clear == [] and v.ghost_fail_safes == []
    assert v.unwarned == ["B", "D"]  # B: cleared, no warning; D: reported, no alert at all
    assert v.trains["B"].final_state == "cleared, no warning" and v.trains["D"].final_state == "no alert"
    assert not v.ok and any("never warned" in p for p in v.problems())


def test_the_resend_flag_tells_decisions_and_a_resend_that_changes_the_warning_is_a_fault() -> None:
    def flagged(a: NS, resend: bool) -> NS:
        a.resend = resend
        return a

    alerts = [
        flagged(alert("A", T0 + 10, 1), False),
        flagged(alert("A", T0 + 10, 1), True),  # a re-send
        flagged(alert("A", T0 + 10, 1), False),  # the same content, decided again (publish_all): a decision
        flagged(alert("B", T0 + 70, 2), True),  # a late recorder's first alert of B: the decision in force
        flagged(alert("A", T0 + 120, cleared=True), False),
        flagged(alert("B", T0 + 180, cleared=True), False),
    ]
    v = audit(alerts, REPORTS, RANGE)
    assert v.ok, v.problems()
    assert len(v.trains["A"].decisions) == 2 and len(v.trains["B"].decisions) == 1
    assert v.unwarned == []
    # a re-send that says something else than the warning it repeats
    bad = [flagged(alert("A", T0 + 10, 1), False), flagged(alert("A", T0 + 10, 3), True),
           flagged(alert("A", T0 + 120, cleared=True), False)]
    v = audit(bad, REPORTS[:2], RANGE)
    assert not v.ok and [a.level for a in v.false_resends] == [3]
    assert "re-sends that change" in v.problems()[0]
    assert v.trains["A"].worst.level == 1  # a re-send is not a decision, even a false one
