"""Warning node: train reports and predictions in, operator warnings out.

Subscribes ``/<site>/trains`` and ``/<site>/predictions`` for every site and applies the warning
policy of the ``policy`` parameter (a bundled name — ``railwind``, ``jr-east-2006`` — or a YAML path;
:mod:`railwind_ros.monitoring.policy`). Publishes ``railwind_msgs/WheelUnloadingWarning`` on ``/railwind/alerts``
(reliable + transient-local: a console that joins late still gets the current warnings) whenever a
train's warning changes, and re-sends every active train's warning once a second (a re-send carries
the stamp of the decision it repeats, and ``resend = True``, so a consumer counts decisions without
comparing messages).

Lifecycle (:mod:`railwind_ros.monitoring.lifecycle`). A train is active from its report until its ``passed``
report or until its expected passage is over by ``clear_margin_s`` (data time); then one final
warning with ``cleared = True`` is published, and anything later for it is ignored and counted.

Clocks (:mod:`railwind_ros.nodes.clock`). The node's data clock, per site, follows the stamps of
the predictions (when they stop, it runs on at real-time rate on the steady clock, so trains still
expire). Every stamp is data time: a warning carries the stamp of
the prediction it was decided on. A watchdog on the steady clock (it runs on when ``/clock`` or the
bag stops) makes a train fail-safe RESTRICT when no prediction came for it for
``prediction_timeout_s`` — counted from its report, so every reported train gets a warning within
the timeout, predicted or not — and either no prediction came for the whole site meanwhile (the
predictor or the wind is gone) or the site's predictions have moved on past the train's data
without it (the predictor lost it). A predictor that is alive but behind (a replay faster than it
can go) is waited for, so decisions stay the same at any replay rate, but only for
``max_predictor_lag_s`` beyond the timeout: then the train goes fail-safe too (a predictor an hour of
data behind once left trains with only their clear). Such a fail-safe is stamped with the latest
data time the node has seen. A train cleared without ever having been warned says so in its
clear's reason and is counted (``cleared_unwarned_count``, WARN): it is a fault.

Journal (:mod:`railwind_ros.monitoring.journal`). Every warning decided is appended to the journal
(``journal_path``, default ``$RAILWIND_STATE_DIR/warnings.jsonl`` or ``build/state/warnings.jsonl``)
with the policy's hold state; after a restart (kill -9 included) the node reloads it and publishes
the warnings in force, with their holds, before it subscribes to anything.

Parameters:
    site_files (string[]), policy (string), prediction_timeout_s (double, 3.0), max_predictor_lag_s (double, 5.0),
    publish_all (bool, false): publish a warning for every prediction, not only on change;
    clear_margin_s (double, 120.0): how long after its expected passage a train without a
    ``passed`` report is cleared [s]; journal_path (string, ""): "" = the default path;
    journal_max_bytes (int, 8 MiB): rotate the journal past this size.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

from railwind_msgs.msg import TrainApproach, WheelUnloadingPrediction, WheelUnloadingWarning
from rclpy.node import Node

from railwind_ros.monitoring.journal import Journal, JournalError, default_path
from railwind_ros.monitoring.lifecycle import Key, Life, Lifecycle, section_length_m, train_length_m
from railwind_ros.monitoring.policy import LEVEL_NAMES, NORMAL, QUALITY_INVALID, Assessment, Decision, load_policy
from railwind_ros.nodes import diagnostics as diag
from railwind_ros.nodes.clock import StallGuard, deep, set_stamp, stamp_s, steady_s, steady_timer
from railwind_ros.nodes.common import (
    ALERT_QOS,
    ESTIMATE_QOS,
    DiagnosticsPublisher,
    run_node,
)
from railwind_ros.nodes.params import check_policy, declare
from railwind_ros.nodes.secure import secure_publisher, secure_subscription
from railwind_ros.nodes.trains import TRAINS_QOS

ALERT_TOPIC = "/railwind/alerts"
#: Watchdog period on the steady clock [s]; re-sends come every RESEND_S.
WATCHDOG_S = 0.25
RESEND_S = 1.0
#: A hold state that moved on by this much data time is journaled even between warnings [s].
HOLD_JOURNAL_S = 10.0


@dataclass
class _Train:
    """What the node holds for one active train."""

    decision: Decision | None = None
    stamp_s: float = 0.0  # data time of the decision
    level_since_s: float = 0.0
    last_pred_steady_s: float | None = None
    watchdog_fired: bool = False
    sent: WheelUnloadingWarning | None = None  # the last warning published: what a re-send repeats


class WarningNode(Node):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("warning")
        params = declare(self, "warning", {"prediction_timeout_s": lambda v: setattr(self, "_timeout", v),
                                           "publish_all": lambda v: setattr(self, "_publish_all", v),
                                           "max_predictor_lag_s": lambda v: setattr(self, "_lag_wait", v)})
        self._lag_wait = params["max_predictor_lag_s"]
        self._publish_all = params["publish_all"]
        self._timeout = params["prediction_timeout_s"]
        self._policy = load_policy(params["policy"])
        check_policy(self._policy, line_speed_mps=params["line_speed_mps"])
        self._margin = params["clear_margin_s"]
        self._lives: dict[str, Lifecycle] = {}  # per site: each site's data clock
        self._sections: dict[str, float] = {}
        self._trains: dict[Key, _Train] = {}
        self._site_pred: dict[str, tuple[float, float]] = {}  # site -> (steady clock, stamp) of its latest prediction
        self.counts = {name: 0 for name in LEVEL_NAMES.values()}
        self.cleared = 0
        self.cleared_unwarned = 0
        self.lag_fail_safes = 0
        self.journal_errors = 0
        self._hold_saved: dict[Key, dict] = {}
        self._hold_steady: dict[Key, float] = {}
        # after a restart, the warnings in force go out first: before the sites are loaded (numpy)
        # and before anything is subscribed
        path = params["journal_path"] or str(default_path())
        self._journal = Journal(path, max_bytes=int(params["journal_max_bytes"]))
        self._journal.start_background_sync()  # the group commit off the executor thread
        self._pub = secure_publisher(self, WheelUnloadingWarning, ALERT_TOPIC, ALERT_QOS)
        restored = self._restore()
        from railwind_ros.monitoring.site import load_site

        sites = [load_site(f) for f in params["site_files"]]
        for site in sites:
            self._sections[site.site_id] = section_length_m([a.position_m for a in site.anemometers])
        self.get_logger().info(
            f"journal {path}: {self._journal.loaded} records, {restored} warnings in force restored, "
            f"{self._journal.state.corrupt} corrupt lines skipped"
        )
        for site in sites:
            secure_subscription(self, WheelUnloadingPrediction, site.predictions_topic, self._on_prediction,
                                deep(ESTIMATE_QOS))
            secure_subscription(self, TrainApproach, site.trains_topic, self._on_train, TRAINS_QOS)
        self._guard = StallGuard(WATCHDOG_S)
        self._ticks = 0
        steady_timer(self, WATCHDOG_S, self._watchdog)
        self._diag = DiagnosticsPublisher(self, self._diagnostics)
        self.get_logger().info(f"policy {self._policy.name}: alerts on {ALERT_TOPIC}")

    def _lc(self, site_id: str) -> Lifecycle:
        lc = self._lives.get(site_id)
        if lc is None:
            lc = self._lives[site_id] = Lifecycle(margin_s=self._margin)
        return lc

    def _active(self, key: Key) -> Life | None:
        lc = self._lives.get(key[0])
        return lc.active.get(key) if lc else None

    def destroy_node(self) -> None:
        self._journal.close()
        super().destroy_node()

    # --- restart ------------------------------------------------------------------------------
    def _restore(self) -> int:
        st = self._journal.state
        now = steady_s()
        for key, at in st.cleared.items():
            self._lc(key[0]).restore(None, cleared_key=key, cleared_at_s=at)
        for key, rec in st.holds.items():
            self._policy.restore_hold(key, rec["state"])
            self._hold_saved[key] = rec["state"]
        latest: dict[str, float] = {}
        for key, rec in st.in_force.items():
            try:
                life = Life(key[0], key[1], str(rec.get("source", "")), float(rec["reported_s"]), float(rec["eta_s"]),
                            float(rec["train_speed_mps"]), int(rec["direction"]), float(rec["length_m"]),
                            float(rec["section_m"]), self._margin, now)
                d = Decision(int(rec["level"]), float(rec["predicted_ratio"]), float(rec["limit_ratio"]),
                             float(rec["recommended_speed_limit_mps"]), str(rec["reason"]), bool(rec["fail_safe"]),
                             str(rec["policy"]), float(rec.get("held_until_s", 0.0)))
                tr = _Train(d, float(rec["stamp_s"]), float(rec["level_since_s"]), None, bool(rec["fail_safe"]))
            except (KeyError, TypeError, ValueError) as exc:
                self._journal.state.corrupt += 1
                self.get_logger().error(f"journal record for {key[0]}/{key[1]} unusable ({exc}); skipped")
                continue
            self._lc(key[0]).restore(life)
            self._trains[key] = tr
            latest[key[0]] = max(latest.get(key[0], 0.0), tr.stamp_s)
        for site_id, t in latest.items():
            self._lc(site_id).observe(t, now, passes=False)
        for key in list(self._trains):
            self._send(key, resend=True)  # the decision in force, with its own stamp: published before the restart
        return len(self._trains)

    # --- inputs ---------------------------------------------------------------------------------
    def _on_train(self, m: TrainApproach) -> None:
        key = (m.site_id, m.train_id)
        if m.site_id not in self._sections:
            return
        t = stamp_s(m.header.stamp)
        lc = self._lc(m.site_id)
        if m.passed:
            # cleared once this site's predictions have gone past the report's stamp (lifecycle.py)
            if lc.passed(key, self._clear_stamp(key, t), steady_s=steady_s()) is not None:
                self._clear(key)
            return
        reported = Life(m.site_id, m.train_id, m.header.frame_id, t, m.eta_s, m.speed_mps, m.direction,
                        train_length_m(m.length_m, _car_length(m.vehicle_type)), self._sections[m.site_id],
                        self._margin, steady_s())
        status, life = lc.report(reported)
        if status == "ignored":
            return
        if status == "new":
            self._policy.forget(*key)
            self._trains[key] = _Train()
            if life is not None and life.skew_s:
                self.get_logger().warning(f"{key[0]}/{key[1]}: report stamp {life.skew_s:+.0f} s from the data clock "
                                          "(clock skew): passage timed from the data clock")

    def _observe(self, site_id: str, t: float, now: float, *, passes: bool = True) -> None:
        for life in self._lc(site_id).observe(t, now, passes=passes):
            # a train reported before any data, off the data clock: its fail-safe was stamped with the
            # report's clock, the only one known then; from now on it follows the data clock
            tr0 = self._trains.get(life.key)
            if tr0 is not None:
                tr0.stamp_s, tr0.level_since_s = min(tr0.stamp_s, t), min(tr0.level_since_s, t)
        self._due(site_id, now)

    def _on_prediction(self, p: WheelUnloadingPrediction) -> None:
        key = (p.site_id, p.train_id)
        if p.site_id not in self._sections:
            return
        t = stamp_s(p.header.stamp)
        now = steady_s()
        self._site_pred[p.site_id] = (now, max(t, self._site_pred.get(p.site_id, (0.0, 0.0))[1]))
        self._observe(p.site_id, t, now)
        lc = self._lc(p.site_id)
        if lc.late(key, "prediction", t):  # cleared, or decided on data after its passed report
            return
        if key not in lc.active:
            # its report has not reached this node yet (the topics race): carry it from the prediction
            life = Life(p.site_id, p.train_id, "", t, 0.0, p.train_speed_mps, 0,
                        train_length_m(math.nan, _car_length(p.vehicle_type)), self._sections.get(p.site_id, 0.0),
                        self._margin, now)
            status, _ = lc.report(life)
            if status == "ignored":
                return
            self._policy.forget(*key)
            self._trains[key] = _Train()
        tr = self._trains[key]
        tr.last_pred_steady_s, tr.watchdog_fired = now, False
        ratio = p.d_dynamic if math.isnan(p.d_multibody) else max(p.d_dynamic, p.d_multibody)
        a = Assessment(t_s=max(t, tr.stamp_s), site_id=p.site_id, train_id=p.train_id, gust_mps=p.wind_speed_mps,
                       gust_quality=p.gust_quality, predicted_ratio=ratio, safe_speed_mps=p.safe_speed_mps,
                       train_speed_mps=p.train_speed_mps)
        self._apply(key, a)

    # --- decisions ------------------------------------------------------------------------------
    def _apply(self, key: Key, a: Assessment, reason: str | None = None) -> None:
        tr = self._trains[key]
        d = self._policy.decide(a)
        if reason is not None:
            d = Decision(d.level, d.predicted_ratio, d.limit_ratio, d.recommended_speed_limit_mps, reason, True,
                         d.policy, d.held_until_s)
        prev = tr.decision
        changed = prev is None or (prev.level, prev.recommended_speed_limit_mps, prev.fail_safe) != (
            d.level, d.recommended_speed_limit_mps, d.fail_safe)
        if prev is None or prev.level != d.level:
            tr.level_since_s = a.t_s
        tr.decision, tr.stamp_s = d, a.t_s
        if changed or self._publish_all:
            self._journal_hold(key)
            self._send(key, journal=True)
        else:
            self._journal_hold(key, lazy_data_s=a.t_s)

    def _send(self, key: Key, *, journal: bool = False, cleared: bool = False, resend: bool = False) -> None:
        tr = self._trains[key]
        d = tr.decision
        life = self._active(key)
        m = WheelUnloadingWarning()
        set_stamp(tr.stamp_s, m.header.stamp)
        m.header.frame_id = key[0]
        m.site_id, m.train_id = key
        if cleared:
            m.level, m.predicted_ratio = NORMAL, math.nan
            m.limit_ratio = d.limit_ratio if d else math.nan
            m.recommended_speed_limit_mps = math.inf
            m.reason = "cleared: train passed" if d else "cleared: train passed, never warned (no prediction came)"
            m.fail_safe, m.policy, m.cleared = False, self._policy.name, True
        else:
            assert d is not None  # only a train with a decision is sent uncleared
            m.level = d.level
            m.predicted_ratio, m.limit_ratio = d.predicted_ratio, d.limit_ratio
            m.recommended_speed_limit_mps = d.recommended_speed_limit_mps
            m.reason, m.fail_safe, m.policy = d.reason, d.fail_safe, d.policy
            set_stamp(tr.level_since_s, m.level_since)
            if d.held_until_s > 0:
                set_stamp(d.held_until_s, m.held_until)
        m.train_speed_mps = life.speed_mps if life else math.nan
        m.direction = life.direction if life and life.direction in (-1, 1) else 0
        if life and life.eta_s > 0:
            set_stamp(life.arrival_s, m.arrival)
        if journal:
            self._journal_write(m, life, tr)
        m.resend = resend
        tr.sent = m
        self._pub.publish(m)
        if journal:
            self.counts[LEVEL_NAMES[m.level]] += 1

    def _journal_write(self, m: WheelUnloadingWarning, life: Life | None, tr: _Train) -> None:
        rec = {"k": "w", "site": m.site_id, "train": m.train_id, "stamp_s": tr.stamp_s, "cleared": m.cleared,
               "level": int(m.level), "predicted_ratio": m.predicted_ratio, "limit_ratio": m.limit_ratio,
               "recommended_speed_limit_mps": m.recommended_speed_limit_mps, "reason": m.reason,
               "fail_safe": m.fail_safe, "policy": m.policy, "level_since_s": tr.level_since_s,
               "held_until_s": tr.decision.held_until_s if tr.decision else 0.0}
        if life is not None:
            rec.update(source=life.source, reported_s=life.reported_s, eta_s=life.eta_s, train_speed_mps=life.speed_mps,
                       direction=life.direction, length_m=life.length_m, section_m=life.section_m)
        self._journal_append(rec)

    def _journal_hold(self, key: Key, lazy_data_s: float | None = None) -> None:
        """Journal the policy's hold state of ``key`` if it changed; ``lazy_data_s``: only if it also
        moved on by HOLD_JOURNAL_S of data time or a second of the steady clock (bounded fsync rate)."""
        hk = self._policy.hold_key(*key)
        st = self._policy.hold_state(hk)
        if st is None or self._hold_saved.get(hk) == st:
            return
        if lazy_data_s is not None:
            last = self._hold_saved.get(hk)
            last_steady = self._hold_steady.get(hk, -math.inf)
            if (last is not None and last["level"] == st["level"] and st["since_s"] - last["since_s"] < HOLD_JOURNAL_S
                    and steady_s() - last_steady < 1.0):
                return
        self._hold_saved[hk] = dict(st)
        self._hold_steady[hk] = steady_s()
        self._journal_append({"k": "h", "site": hk[0], "train": hk[1], "state": st})

    def _journal_append(self, rec: dict) -> None:
        try:
            self._journal.append(rec)
        except JournalError as exc:  # the warning is still published: a disk fault never silences an alert
            self.journal_errors += 1
            self.get_logger().error(str(exc))

    def _clear_stamp(self, key: Key, t: float) -> float:
        """Stamp of a clear: the passed report's time when it agrees with the data clock, never before the last
        warning."""
        lc = self._lc(key[0])
        data = lc.data_s
        if data is not None and not (-lc.skew_behind_s <= t - data <= lc.skew_ahead_s):
            t = data
        if t <= 0:
            t = data or 0.0
        tr = self._trains.get(key)
        return max(t, tr.stamp_s if tr else 0.0)

    def _clear(self, key: Key) -> None:
        tr = self._trains.get(key)
        if tr is None:
            return
        tr.stamp_s = max(self._lc(key[0]).cleared.get(key, tr.stamp_s), tr.stamp_s)
        if tr.decision is None:
            self.cleared_unwarned += 1
            self.get_logger().warning(f"{key[0]}/{key[1]} cleared without ever being warned: no prediction came")
        self._send(key, journal=True, cleared=True)
        del self._trains[key]
        self._policy.forget(*key)
        self._hold_saved.pop(self._policy.hold_key(*key), None)
        self._hold_steady.pop(self._policy.hold_key(*key), None)
        self.cleared += 1

    def _due(self, site_id: str, now: float) -> None:
        lc = self._lc(site_id)
        for life, why in lc.due(now):
            if why == "expired":
                # stamped with real data time (never the steady extrapolation), never before its last warning
                tr = self._trains.get(life.key)
                lc.cleared[life.key] = max(lc.data_s or 0.0, tr.stamp_s if tr else 0.0)
            self._clear(life.key)

    # --- watchdog and re-sends (steady clock) --------------------------------------------------------
    def _watchdog(self) -> None:
        now = steady_s()
        self._ticks += 1
        try:
            self._journal.sync()  # a failed background group commit is raised here
        except JournalError as exc:
            self.journal_errors += 1
            self.get_logger().error(str(exc))
        if not self._guard.ok(now):
            return
        for site_id in list(self._lives):
            self._due(site_id, now)
        for key, tr in list(self._trains.items()):
            life = self._active(key)
            if life is None or self._lives[key[0]].passing_at(key) is not None:
                continue  # passed: its clear waits for the data clock, no watchdog meanwhile
            since = tr.last_pred_steady_s if tr.last_pred_steady_s is not None else life.report_steady_s
            silent = now - since
            site_steady, site_stamp = self._site_pred.get(key[0], (-math.inf, 0.0))
            behind = tr.stamp_s if tr.last_pred_steady_s is not None else life.reported_s
            lost = now - site_steady > self._timeout or site_stamp > behind + 1.0
            lagging = silent > self._timeout + self._lag_wait
            if silent > self._timeout and (lost or lagging) and not tr.watchdog_fired:
                tr.watchdog_fired = True
                if not lost:
                    self.lag_fail_safes += 1
                t = max(self._lives[key[0]].data_s or life.reported_s, tr.stamp_s)
                a = Assessment(t_s=t, site_id=key[0], train_id=key[1], gust_mps=math.nan, gust_quality=QUALITY_INVALID,
                               predicted_ratio=math.nan, safe_speed_mps=math.nan, train_speed_mps=life.speed_mps)
                why = "" if lost else " (the predictor is alive but behind)"
                self._apply(key, a, reason=f"fail-safe: no prediction for {silent:.1f} s{why}")
        if self._ticks % round(RESEND_S / WATCHDOG_S) == 0:
            for tr in self._trains.values():
                if tr.sent is not None:
                    tr.sent.resend = True  # the same message, its decision's stamp
                    self._pub.publish(tr.sent)

    def _diagnostics(self) -> list[object]:
        live = [tr.decision for tr in self._trains.values() if tr.decision is not None]
        worst = max((d.level for d in live), default=0)
        fail = sum(1 for d in live if d.fail_safe)
        ignored_by: dict[str, int] = {}
        for lc in self._lives.values():
            for k, v in lc.ignored.items():
                ignored_by[k] = ignored_by.get(k, 0) + v
        ignored = sum(ignored_by.values())
        skews = sum(lc.skews for lc in self._lives.values())
        max_skew = max((lc.max_skew_s for lc in self._lives.values()), key=abs, default=0.0)
        level = 2 if self.journal_errors else (1 if fail or worst >= 2 or self.cleared_unwarned else 0)
        msg = f"{len(self._trains)} trains, worst {LEVEL_NAMES[worst]}, {fail} fail-safe"
        if self.cleared_unwarned:
            msg += f"; {self.cleared_unwarned} trains cleared without ever being warned"
        if skews:
            msg += f"; clock skew: {skews} train reports off the data clock (largest {max_skew:+.0f} s)"
        values = {"trains_count": len(self._trains), "fail_safe_count": fail, "cleared_count": self.cleared,
                  "cleared_unwarned_count": self.cleared_unwarned,
                  "predictor_lag_fail_safes_count": self.lag_fail_safes,
                  "late_ignored_count": ignored, **{f"late_{k}_count": v for k, v in ignored_by.items()},
                  "clock_skews_count": skews, "max_clock_skew_s": max_skew,
                  # full precision (diagnostics print floats to 4 digits): `railwind demo` waits on it
                  "data_time_s": f"{max((lc.pass_clock_s or 0.0 for lc in self._lives.values()), default=0.0):.3f}",
                  "journal_records_count": self._journal.state.records,
                  "journal_corrupt_lines_count": self._journal.state.corrupt,
                  "journal_errors_count": self.journal_errors, "watchdog_stalls_count": self._guard.stalls,
                  "policy": self._policy.name,
                  **{f"published_{k.lower()}_count": v for k, v in self.counts.items()}}
        # ERROR only for railwind's own fault (the journal); a train in fail-safe is the world's (WARN)
        return [diag.status("railwind warning", self._policy.name, level, msg, values)]


_CAR_LENGTHS: dict[str, float | None] = {}


def _car_length(vehicle_type: str) -> float | None:
    """The car-body length of a vehicle file (cached), None if unknown."""
    if vehicle_type not in _CAR_LENGTHS:
        from railwind_ros.physics.vehicle import available_vehicles, load_vehicle

        _CAR_LENGTHS[vehicle_type] = (
            load_vehicle(vehicle_type).body_length_m if vehicle_type in available_vehicles() else None
        )
    return _CAR_LENGTHS[vehicle_type]


def main(args: list[str] | None = None) -> int:
    return run_node(WarningNode, args)


if __name__ == "__main__":
    sys.exit(main())
