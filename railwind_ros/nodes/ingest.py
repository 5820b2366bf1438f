"""Ingest node: raw anemometer samples in, validated ``AnemometerReading`` out.

Inputs, per site in ``site_files``:

- ``/<site>/wind/raw`` (``railwind_msgs/AnemometerReading``): sensor drivers or a bag;
- NMEA 0183 ``MWV`` sentences on a serial line (``serial_port``/``serial_baud`` in the site file;
  :mod:`railwind_ros.monitoring.serial_lines`, pyserial), with the same validation and counters as UDP;
- NMEA 0183 ``MWV`` sentences over UDP, one port per anemometer (``udp_port`` in the site file),
  bound on ``udp_host`` (default 127.0.0.1) exclusively (:class:`railwind_ros.monitoring.udp_input.SensorSocket`):
  datagrams read whole, accepted only from the sensor's ``source_host`` (and ``source_port``),
  truncated datagrams and kernel drops counted. A port another process holds is an ERROR in
  diagnostics, logged once, and bound as soon as it is free (retried every ``BIND_RETRY_S``).

Each sample goes through :class:`railwind_ros.monitoring.sensors.SampleValidator` (range, stuck sensor, time
going backwards, duplicate, rate above ``MAX_RATE_FACTOR`` x the site's ``sample_rate``; NMEA also
checksum, framing and strict numbers). Good samples of every site are
republished on ``/railwind/wind/readings``; every rejection is counted by sensor and reason and reported on
``/diagnostics``. Nothing malformed can stop the node: a bad packet is one counted rejection.
"""

from __future__ import annotations

import errno
import functools
import ipaddress
import math
import sys
import threading
from collections.abc import Callable

from railwind_msgs.msg import AnemometerReading
from rclpy.node import Node

from railwind_ros.errors import RailwindError
from railwind_ros.monitoring.sensors import NmeaError, SampleValidator, parse_mwv
from railwind_ros.monitoring.serial_lines import SerialLineReader
from railwind_ros.monitoring.site import READINGS_TOPIC, Anemometer, Site, load_site
from railwind_ros.monitoring.udp_input import BindError, SensorSocket
from railwind_ros.nodes import diagnostics as diag
from railwind_ros.nodes.common import (
    READINGS_QOS,
    READINGS_SUB_QOS,
    DiagnosticsPublisher,
    run_node,
    s_to_stamp,
    stamp_to_s,
)
from railwind_ros.nodes.params import check_site, declare
from railwind_ros.nodes.secure import secure_publisher, secure_subscription

#: How often ingest tries again to bind a sensor's UDP port that another process holds [s].
BIND_RETRY_S = 2.0
#: Window of the rates that set the diagnostic level [s].
DIAG_WINDOW_S = 10.0


class IngestNode(Node):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("ingest")
        params = declare(self, "ingest", {"stuck_count": self._set_validators("stuck_count"),
                                          "max_speed_mps": self._set_validators("max_speed_mps")})
        stuck, vmax = params["stuck_count"], params["max_speed_mps"]
        self._lock = threading.Lock()
        self._sites: dict[str, Site] = {}
        self._validators: dict[tuple[str, str], SampleValidator] = {}
        self._pub = secure_publisher(self, AnemometerReading, READINGS_TOPIC, READINGS_QOS)
        self._unknown = 0
        self._udp: dict[tuple[str, str], SensorSocket] = {}
        self._bind_errors: dict[tuple[str, str], str] = {}
        self._stop = threading.Event()
        for f in params["site_files"]:
            site = load_site(f)
            check_site(site)
            self._sites[site.site_id] = site
            for a in site.anemometers:
                self._validators[(site.site_id, a.sensor_id)] = SampleValidator(
                    max_speed_mps=vmax, stuck_count=stuck, max_rate_hz=a.max_rate_hz)
            secure_subscription(self, AnemometerReading, site.raw_topic,
                                functools.partial(self._on_raw, site.site_id), READINGS_SUB_QOS)
        if params["udp"]:
            self._start_udp(params["udp_host"])
        self._serial: dict[tuple[str, str], SerialLineReader] = {}
        for site in self._sites.values():
            for a in site.anemometers:
                if a.serial_port:
                    key = (site.site_id, a.sensor_id)
                    self._serial[key] = SerialLineReader(
                        a.serial_port, functools.partial(self._on_nmea, site, a, key),
                        baud=a.serial_baud).start()
                    self.get_logger().info(
                        f"{site.site_id}/{a.sensor_id}: NMEA MWV on {a.serial_port} at {a.serial_baud} baud"
                    )
        self._rates = diag.WindowRates(DIAG_WINDOW_S)
        self._diag = DiagnosticsPublisher(self, self._diagnostics)

    def _set_validators(self, attr: str) -> Callable[[object], None]:
        """Live parameter hook: set ``attr`` on every sensor's validator."""
        def apply(value: object) -> None:
            with self._lock:
                for v in self._validators.values():
                    setattr(v, attr, value)
        return apply

    # -- inputs -------------------------------------------------------------------------------
    def _on_raw(self, site_id: str, msg: AnemometerReading) -> None:
        v = self._validators.get((site_id, msg.sensor_id))
        if v is None:
            with self._lock:
                self._unknown += 1
            return
        ok = msg.status in (AnemometerReading.STATUS_OK, AnemometerReading.STATUS_SUSPECT)
        with self._lock:
            reason = v.check(stamp_to_s(msg.header.stamp), msg.speed_mps, msg.direction_from_north_cw_rad, valid=ok)
        if reason is None:
            self._pub.publish(msg)

    def _start_udp(self, host: str) -> None:
        try:
            ipaddress.ip_address(host)
        except ValueError:
            raise RailwindError(f"parameter 'udp_host': {host!r} is not a literal IP address") from None
        for site in self._sites.values():
            for a in site.anemometers:
                if a.udp_port is None:
                    continue
                try:
                    sock = SensorSocket(host, a.udp_port, a.source_host, a.source_port)
                except ValueError as exc:
                    raise RailwindError(f"udp_host / source_host of {site.site_id}/{a.sensor_id}: {exc}") from None
                try:  # a first bind here: an address that is not this host's is a configuration error
                    sock.bind()
                except BindError as exc:
                    if exc.errno != errno.EADDRINUSE:  # a port held by another process is retried (_udp_loop)
                        raise RailwindError(f"parameter 'udp_host' {host!r}: {exc.strerror}") from None
                else:
                    self._log_listening(sock, site, a)
                self._udp[(site.site_id, a.sensor_id)] = sock
                threading.Thread(target=self._udp_loop, args=(sock, site, a), daemon=True,
                                 name=f"udp-{site.site_id}-{a.sensor_id}").start()

    def _log_listening(self, sock: SensorSocket, site: Site, anemometer: Anemometer) -> None:
        """The start-up line of one UDP sensor, once its port is bound (at start-up, or when a port
        held by another process is free at last)."""
        src = f"{anemometer.source_host}:{anemometer.source_port or '*'}"
        self.get_logger().info(f"{site.site_id}/{anemometer.sensor_id}: NMEA MWV on "
                               f"udp://{sock.host}:{sock.port}, only from {src}")

    def _udp_loop(self, sock: SensorSocket, site: Site, anemometer: Anemometer) -> None:
        key = (site.site_id, anemometer.sensor_id)
        while not self._closing:
            if not sock.bound:
                try:
                    sock.bind()
                except BindError as exc:
                    if self._bind_errors.get(key) != exc.strerror:  # one line per new problem, not per retry
                        self.get_logger().error(f"{site.site_id}/{anemometer.sensor_id}: {exc.strerror}; "
                                                f"retrying every {BIND_RETRY_S:.0f} s")
                    self._bind_errors[key] = exc.strerror or str(exc)
                    self._stop.wait(BIND_RETRY_S)
                    continue
                self._bind_errors.pop(key, None)
                self._log_listening(sock, site, anemometer)
            try:
                got = sock.receive()
            except OSError as exc:
                if self._closing:
                    return
                # never let one socket error end the sensor's input: count it, rebind if the socket is gone
                with self._lock:
                    self._validators[key].reject("udp_error")
                self.get_logger().warning(
                    f"{site.site_id}/{anemometer.sensor_id}: UDP receive failed ({exc}): rebinding"
                )
                sock.close()
                self._stop.wait(0.1)
                continue
            if got is None:
                continue
            if not got.accepted:
                with self._lock:
                    self._validators[key].reject("foreign_source")
                continue
            for line in got.lines:
                self._on_nmea(site, anemometer, key, line)

    _closing = False

    def _on_nmea(self, site: Site, anemometer: Anemometer, key: tuple[str, str], line: bytes) -> None:
        now = self.get_clock().now()
        t_s = now.nanoseconds * 1e-9
        v = self._validators[key]
        try:
            s = parse_mwv(line)
        except NmeaError as exc:
            with self._lock:
                v.reject(exc.reason)
            return
        direction = s.angle_rad + (anemometer.north_offset_rad if s.reference == "R" else 0.0)
        direction = math.fmod(direction, 2 * math.pi) if math.isfinite(direction) else math.nan
        with self._lock:
            reason = v.check(t_s, s.speed_mps, direction, valid=s.valid)
        if reason is not None:
            return
        m = AnemometerReading()
        s_to_stamp(t_s, m.header.stamp)
        m.header.frame_id = anemometer.sensor_id
        m.site_id, m.sensor_id = site.site_id, anemometer.sensor_id
        m.speed_mps, m.direction_from_north_cw_rad, m.height_m = s.speed_mps, direction, anemometer.height_m
        m.status = AnemometerReading.STATUS_OK
        self._pub.publish(m)

    # -- diagnostics ----------------------------------------------------------------------------
    def counts(self) -> dict[str, dict[str, int]]:
        """Accepted and rejected samples per ``site/sensor``, and the UDP socket's counters
        (``udp_datagrams``, ``udp_truncated``, ``udp_kernel_drops``; ``udp_foreign_source`` is also
        the rejection reason ``foreign_source``)."""
        with self._lock:
            out = {f"{s}/{a}": {"accepted": v.accepted, **v.rejected} for (s, a), v in self._validators.items()}
        for (s, a), sock in self._udp.items():
            c = sock.counts()
            out[f"{s}/{a}"].update({"udp_datagrams": c["datagrams"], "udp_truncated": c["truncated"],
                                    "udp_kernel_drops": c["kernel_drops"], "udp_bound": int(sock.bound)})
        for (s, a), reader in getattr(self, "_serial", {}).items():
            sc = reader.counters
            out[f"{s}/{a}"].update({"serial_lines": sc.lines, "serial_overlong": sc.overlong,
                                    "serial_reopen": sc.reopen, "serial_connected": int(sc.connected)})
        return out

    def _diagnostics(self) -> list[object]:
        # level from the last DIAG_WINDOW_S of samples (railwind_ros/nodes/diagnostics.py), totals for the
        # record; a port held by another process is ERROR (railwind cannot do its job for that sensor)
        out = []
        for key, c in self.counts().items():
            rej = {k: n for k, n in c.items() if k != "accepted" and not k.startswith(("udp_", "serial_"))}
            udp = {k: n for k, n in c.items() if k.startswith(("udp_", "serial_"))}
            lost = {"udp_truncated": udp.get("udp_truncated", 0), "udp_kernel_drops": udp.get("udp_kernel_drops", 0)}
            r = self._rates.update(key, {"accepted": c["accepted"], **rej, **lost})
            bad = {k: r[k] for k in rej if r.get(k, 0) > 0}
            lost_rate = sum(r[k] for k in lost)
            covered = self._rates.covered_s(key) >= self._rates.window_s
            if bad or lost_rate > 0:
                level = diag.WARN
                msg = f"{sum(bad.values()):.2g} rejected/s ({', '.join(sorted(bad)) or 'none'})"
                if lost_rate > 0:
                    msg += f", {lost_rate:.2g} datagrams/s lost (truncated or dropped by the kernel)"
            elif r.get("accepted", 0) == 0:
                level = diag.WARN if covered else diag.STALE
                msg = f"no sample accepted in the last {self._rates.window_s:.0f} s" if covered else "starting"
            else:
                level, msg = diag.OK, f"{r['accepted']:.2g} samples/s"
            err = self._bind_errors.get(tuple(key.split("/", 1)))  # type: ignore[arg-type]
            if err:
                level, msg = diag.ERROR, f"no UDP input: {err}; {msg}"
            values = {"accepted_per_s": r.get("accepted", 0.0), "rejected_per_s": sum(bad.values()),
                      **{f"rejected_{k}_per_s": v for k, v in bad.items()},
                      "accepted_count": c["accepted"],
                      **{f"rejected_{k}_count": n for k, n in rej.items()},
                      **{f"{k}_count": n for k, n in udp.items()}}
            out.append(diag.status(f"railwind ingest: {key}", key, level, msg, values))
        with self._lock:
            unknown = self._unknown
        r = self._rates.update("unknown sensors", {"unknown": unknown})
        if unknown:
            level = diag.WARN if r["unknown"] > 0 else diag.OK
            out.append(diag.status("railwind ingest: unknown sensors", "", level,
                                   f"{r['unknown']:.2g} samples/s from sensors not in any site file",
                                   {"unknown_per_s": r["unknown"], "unknown_count": unknown}))
        return out

    def destroy_node(self) -> None:
        self._closing = True
        self._stop.set()
        for s in self._udp.values():
            s.close()
        for r in getattr(self, "_serial", {}).values():
            r.stop(0.5)
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(IngestNode, args)


if __name__ == "__main__":
    sys.exit(main())
