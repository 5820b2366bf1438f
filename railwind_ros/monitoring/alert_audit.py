"""What a recorded ``/railwind/alerts`` stream says, checked against the train reports (no ROS).

:func:`audit` takes the alerts in recorded order (nothing filtered out) and the train reports the
graph was given, and returns every train's final state and the faults an operator would see:

- a train that passed (both its approach and its ``passed`` report were given) whose last alert
  is not its clear;
- any alert of a train after its clear;
- a stamp outside the input's time range (every stamp is data time);
- a ghost fail-safe: a fail-safe alert of a train stamped after its ``passed`` report;
- a reported train that never got a warning: its only alert is its clear ("cleared, no warning"),
  or it got no alert at all. Every reported train must be warned (predicted or fail-safe) before
  it is cleared: a clear alone tells the operator nothing about the wind the train met;
- a false re-send: an alert flagged ``resend`` that does not repeat the train's alert before it
  (a consumer that skips re-sends would miss a decision).

A decision is an alert that is neither a re-send nor the clear: with the ``resend`` flag, what it
says; in a recording made before the flag existed, an alert equal to the one before it (stamp
included) is taken as a re-send. A train's first alert in a recording counts as a decision even when
it is a re-send (a recorder that joined late saw the decision in force only as its re-send).

Alerts are anything with the ``WheelUnloadingWarning`` fields (messages or rosbags objects).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

LEVELS = ("NORMAL", "ADVISORY", "RESTRICT", "STOP")


def _t(m: Any) -> float:
    return float(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)


@dataclass
class TrainStory:
    """One train's alerts, in recorded order."""

    train_id: str
    alerts: list[Any] = field(default_factory=list)
    reported_s: float | None = None
    passed_s: float | None = None

    @property
    def cleared(self) -> bool:
        return bool(self.alerts) and bool(self.alerts[-1].cleared)

    @property
    def decisions(self) -> list[Any]:
        """Alerts that are neither re-sends nor the clear (module docstring)."""
        out: list[Any] = []
        for a in self.alerts:
            if a.cleared:
                continue
            flag = getattr(a, "resend", None)
            # a recording that starts late may hold only a re-send: then it is all we know of the decision
            if out and (flag is True or (flag is None and _same(out[-1], a))):
                continue
            out.append(a)
        return out

    @property
    def final(self) -> Any | None:
        """The last decision before the clear."""
        d = self.decisions
        return d[-1] if d else None

    @property
    def worst(self) -> Any | None:
        d = self.decisions
        return max(d, key=lambda a: (a.level, _finite(a.predicted_ratio))) if d else None

    @property
    def final_state(self) -> str:
        f = self.final
        if f is None:
            return "cleared, no warning" if self.cleared else "no alert"
        name = LEVELS[f.level] + (" fail-safe" if f.fail_safe else "")
        return f"cleared after {name}" if self.cleared else f"in force: {name}"


def _finite(x: float) -> float:
    return x if math.isfinite(x) else -1.0


def _same(a: Any, b: Any) -> bool:
    return (_t(a), a.level, a.fail_safe, a.cleared, a.reason) == (
        _t(b),
        b.level,
        b.fail_safe,
        b.cleared,
        b.reason,
    ) and (a.recommended_speed_limit_mps == b.recommended_speed_limit_mps)


@dataclass
class Audit:
    """The verdict on one alert stream."""

    trains: dict[str, TrainStory]
    alerts: int
    t_range: tuple[float, float]
    out_of_range: list[Any]
    after_clear: list[Any]
    passed_not_cleared: list[str]
    ghost_fail_safes: list[Any]
    unwarned: list[str] = field(default_factory=list)
    false_resends: list[Any] = field(default_factory=list)

    @property
    def passed(self) -> list[str]:
        return sorted(t for t, s in self.trains.items() if s.passed_s is not None and s.reported_s is not None)

    @property
    def ok(self) -> bool:
        return not (self.out_of_range or self.after_clear or self.passed_not_cleared or self.ghost_fail_safes
                    or self.unwarned or self.false_resends)

    def by_final_state(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {}
        for tid, s in sorted(self.trains.items()):
            out.setdefault(s.final_state, []).append(tid)
        return out

    def problems(self) -> list[str]:
        p = []
        if self.passed_not_cleared:
            p.append(
                f"{len(self.passed_not_cleared)} passed trains not cleared: {', '.join(self.passed_not_cleared[:10])}"
            )
        if self.after_clear:
            p.append(
                f"{len(self.after_clear)} alerts after their train's clear (first: {self.after_clear[0].train_id})"
            )
        if self.out_of_range:
            lo, hi = self.t_range
            a = self.out_of_range[0]
            p.append(f"{len(self.out_of_range)} alerts stamped outside the input's time range {lo:.3f} .. {hi:.3f} s "
                     f"(first: {a.train_id} at {_t(a):.3f} s)")
        if self.ghost_fail_safes:
            p.append(f"{len(self.ghost_fail_safes)} ghost fail-safes after a train's passed report "
                     f"(first: {self.ghost_fail_safes[0].train_id})")
        if self.unwarned:
            p.append(f"{len(self.unwarned)} reported trains never warned before their clear (or at all): "
                     f"{', '.join(self.unwarned[:10])}")
        if self.false_resends:
            p.append(f"{len(self.false_resends)} alerts flagged as re-sends that change the train's warning "
                     f"(first: {self.false_resends[0].train_id})")
        return p


def audit(
    alerts: Iterable[Any], reports: Iterable[Any], t_range: tuple[float, float], *, slack_s: float = 1e-6
) -> Audit:
    """Check an alert stream (recorded order) against the train reports given to the graph.

    Args:
        alerts: ``WheelUnloadingWarning``-like objects, in the order they were recorded.
        reports: ``TrainApproach``-like objects given to the graph.
        t_range: first and last data time of the input [s]; every stamp must lie inside.
    """
    trains: dict[str, TrainStory] = {}
    for r in reports:
        s = trains.setdefault(r.train_id, TrainStory(r.train_id))
        if r.passed:
            s.passed_s = _t(r) if s.passed_s is None else s.passed_s
        elif s.reported_s is None:
            s.reported_s = _t(r)
    lo, hi = t_range
    out_of_range, after_clear, ghosts, false_resends = [], [], [], []
    n = 0
    for a in alerts:
        n += 1
        s = trains.setdefault(a.train_id, TrainStory(a.train_id))
        if s.cleared:
            after_clear.append(a)
        if getattr(a, "resend", False) and s.alerts and not _same(s.alerts[-1], a):
            false_resends.append(a)
        s.alerts.append(a)
        t = _t(a)
        if not (lo - slack_s <= t <= hi + slack_s):
            out_of_range.append(a)
        if a.fail_safe and not a.cleared and s.passed_s is not None and t > s.passed_s + slack_s:
            ghosts.append(a)
    # a train only counts as passed if the graph saw both of its reports
    not_cleared = sorted(t for t, s in trains.items()
                         if s.passed_s is not None and s.reported_s is not None and not s.cleared)
    seen = {t: s for t, s in trains.items() if s.alerts or s.reported_s is not None}
    unwarned = sorted(t for t, s in seen.items() if s.reported_s is not None and s.final is None)
    return Audit(seen, n, t_range, out_of_range, after_clear, not_cleared, ghosts, unwarned, false_resends)
