"""Wayside anemometer processing: spatial average, 3-s gust, site factors, crosswind component.

Equations of Appendix B of Ishihara, Zhang & Nagumo (tunnel exit winds):

* Eq. (B1): spatial average of N anemometers as the root mean square of their instantaneous speeds,
  ``u_sa = sqrt(sum(u_i^2) / N)`` (:func:`spatial_average`).
* Eq. (B2): the 3-s average gust, the mean of the samples of the last 3 s. The paper writes it for
  2 Hz as the mean of the six samples at ``t - 3 + i/2``, ``i = 1..6``, i.e. the samples in the
  half-open, *trailing* window ``(t - 3 s, t]``. We use that window for any sampling rate and for
  irregular timestamps (:func:`gust_3s` in batch, :class:`StreamingGust3s` sample by sample).
  A sample exactly ``window_s`` older than ``t`` (within :data:`EDGE_TOL_S`) is outside the window,
  so at 2 Hz the window holds exactly six samples, as in the paper.

Site corrections of Section 3.2 (:class:`SiteCorrection`): wind measured at about 5 m is multiplied
by a height factor (0.8 in the paper), and the aerodynamic coefficients for wind from the side with
a different substructure by a coefficient factor (0.7 for the northerly wind in the paper).

Angles: wind direction is the meteorological direction the wind blows *from*, clockwise from
north; the track bearing is the direction of travel, clockwise from north. The angle of attack of
the wind ``beta_w = direction_from - track_bearing`` (wrapped to (-pi, pi]) is 0 for a head wind and
+pi/2 for a wind from the right-hand side of the train; this is the ``beta_w`` of Eqs. (5)-(6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, cast

import numpy as np

from railwind_ros.errors import RailwindError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

#: Window edge tolerance [s]: a sample at or before ``t - window_s + EDGE_TOL_S`` is outside.
EDGE_TOL_S = 1e-6
#: Plausibility limit on a wind speed sample [m/s] (issue 3: "> 90 m/s" is bad input).
MAX_SPEED_MPS = 90.0


class GustError(RailwindError, ValueError):
    """Anemometer samples or gust options are invalid (NaN, negative, too high, time order)."""


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------
def validate_speeds(
    speed_mps: ArrayLike, *, max_speed_mps: float = MAX_SPEED_MPS, name: str = "speed_mps"
) -> NDArray[np.float64]:
    """Return ``speed_mps`` as a float array after checking every sample.

    Raises:
        GustError: a sample is not a number, NaN/inf, negative or above ``max_speed_mps``.
    """
    try:
        arr = np.asarray(speed_mps, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GustError(f"{name}: not numeric ({exc})") from None
    bad = ~np.isfinite(arr)
    if bad.any():
        i = np.flatnonzero(bad.ravel())[0]
        raise GustError(f"{name}: sample {i} is {arr.ravel()[i]} (not a finite number)")
    neg = arr < 0.0
    if neg.any():
        i = np.flatnonzero(neg.ravel())[0]
        raise GustError(f"{name}: sample {i} is negative ({arr.ravel()[i]:.6g} m/s)")
    high = arr > max_speed_mps
    if high.any():
        i = np.flatnonzero(high.ravel())[0]
        raise GustError(
            f"{name}: sample {i} is {arr.ravel()[i]:.6g} m/s, above the plausibility limit "
            f"{max_speed_mps:g} m/s"
        )
    return arr


def validate_times(t_s: ArrayLike, *, name: str = "t_s") -> NDArray[np.float64]:
    """Return ``t_s`` as a 1-D float array after checking it is finite and strictly increasing.

    Raises:
        GustError: not 1-D, empty, non-finite or not strictly increasing.
    """
    try:
        t = np.asarray(t_s, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GustError(f"{name}: not numeric ({exc})") from None
    if t.ndim != 1 or t.size == 0:
        raise GustError(f"{name}: expected a non-empty 1-D array, got shape {t.shape}")
    if not np.isfinite(t).all():
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise GustError(f"{name}: time {i} is {t[i]} (not a finite number)")
    dt = np.diff(t)
    if (dt <= 0.0).any():
        i = int(np.flatnonzero(dt <= 0.0)[0])
        raise GustError(
            f"{name}: time is not strictly increasing at sample {i + 1} "
            f"({t[i]:.9g} s then {t[i + 1]:.9g} s)"
        )
    return t


# --------------------------------------------------------------------------------------------
# Eq. (B1) and Eq. (B2), batch
# --------------------------------------------------------------------------------------------
def spatial_average(speeds_mps: ArrayLike, axis: int = -1) -> NDArray[np.float64]:
    """Spatial average of several anemometers, Eq. (B1): RMS over ``axis``.

    Args:
        speeds_mps: instantaneous speeds [m/s]; ``axis`` runs over the anemometers.
        axis: the anemometer axis.

    Returns:
        ``sqrt(mean(u_i^2))`` over ``axis`` [m/s].

    Raises:
        GustError: a speed is invalid (see :func:`validate_speeds`) or there is no anemometer.
    """
    u = validate_speeds(speeds_mps, name="speeds_mps")
    if u.ndim == 0 or u.shape[axis] == 0:
        raise GustError("speeds_mps: need at least one anemometer along the averaging axis")
    # Eq. (B1): u_sa = sqrt(sum u_i^2 / N)
    return cast("NDArray[np.float64]", np.sqrt(np.mean(u * u, axis=axis)))


def spatial_average_of(speeds_mps: list[float]) -> float:
    """Eq. (B1) for one instant: :func:`spatial_average` of a few plain floats, without numpy's
    per-call cost (the streaming estimator's path, once per estimate). Same checks, same errors."""
    if not speeds_mps or not all(0.0 <= u <= MAX_SPEED_MPS for u in speeds_mps):  # NaN fails too
        return float(spatial_average(np.asarray(speeds_mps, dtype=float)))  # raises the GustError
    return math.sqrt(sum(u * u for u in speeds_mps) / len(speeds_mps))


def window_bounds(t_s: ArrayLike, *, window_s: float = 3.0) -> NDArray[np.intp]:
    """Index of the first sample inside the trailing window ``(t_i - window_s, t_i]`` of each t_i.

    Raises:
        GustError: bad times or window.
    """
    t = validate_times(t_s)
    _check_window(window_s)
    return np.searchsorted(t, t - window_s + EDGE_TOL_S, side="right")


def gust_3s(t_s: ArrayLike, speed_mps: ArrayLike, *, window_s: float = 3.0) -> NDArray[np.float64]:
    """3-s average gust, Eq. (B2), at every sample time (batch form).

    The gust at ``t_i`` is the mean of the samples with ``t_i - window_s < t_j <= t_i``
    (trailing window). At 2 Hz and ``window_s = 3`` that is exactly the six-sample mean of
    Eq. (B2). The first samples of a record have shorter windows (fewer samples); use
    :func:`window_counts` to see how many samples each value used.

    Args:
        t_s: sample times [s], strictly increasing, shape ``(n,)``.
        speed_mps: speeds [m/s], shape ``(..., n)`` (several anemometers along leading axes).
        window_s: window length [s].

    Returns:
        Gust [m/s], same shape as ``speed_mps``.

    Raises:
        GustError: NaN/negative/too-high speed, non-monotone time, shape mismatch, bad window.
    """
    t = validate_times(t_s)
    u = validate_speeds(speed_mps)
    if u.ndim == 0 or u.shape[-1] != t.size:
        raise GustError(
            f"speed_mps: last axis has {u.shape[-1:] or 'no'} samples, t_s has {t.size}"
        )
    _check_window(window_s)
    left = np.searchsorted(t, t - window_s + EDGE_TOL_S, side="right")
    n = t.size
    # Window sums by direct summation of each window (np.add.reduceat over [left_i, i+1)), not a
    # cumulative sum: a cumsum difference loses ~1e-7 m/s on long records, direct sums stay at
    # rounding level and agree with the streaming form to 1e-12.
    padded = np.concatenate([u, np.zeros((*u.shape[:-1], 1))], axis=-1)
    idx = np.empty(2 * n, dtype=np.intp)
    idx[0::2] = left
    idx[1::2] = np.arange(1, n + 1)
    sums = np.add.reduceat(padded, idx, axis=-1)[..., 0::2]
    counts = np.arange(1, n + 1) - left
    # Eq. (B2): mean of the samples of the last window_s seconds
    return cast("NDArray[np.float64]", sums / counts)


def window_counts(t_s: ArrayLike, *, window_s: float = 3.0) -> NDArray[np.intp]:
    """Number of samples inside the trailing window of each sample time."""
    left = window_bounds(t_s, window_s=window_s)
    return np.arange(1, left.size + 1) - left


def _check_window(window_s: float) -> None:
    if not (math.isfinite(window_s) and window_s > 0.0):
        raise GustError(f"window_s must be a positive number of seconds, got {window_s!r}")


# --------------------------------------------------------------------------------------------
# Eq. (B2), streaming
# --------------------------------------------------------------------------------------------
class GustWindow(NamedTuple):
    """What :class:`StreamingGust3s` reports for the current window (immutable; a named tuple, not
    a frozen dataclass, because one is built per sample: 0.6 against 1.7 us a call).

    Attributes:
        gust_mps: mean of the valid samples in the window [m/s] (NaN if there are none; then
            ``degraded`` is True).
        instantaneous_max_mps: largest valid sample in the window [m/s] (NaN if none).
        samples_used: number of valid samples in the window.
        degraded: fewer valid samples than ``min_fraction`` of the nominal count.
    """

    gust_mps: float
    instantaneous_max_mps: float
    samples_used: int
    degraded: bool


class StreamingGust3s:
    """Eq. (B2) sample by sample: a ring buffer of the last ``window_s`` seconds, O(1) per sample.

    The window is the same trailing window ``(t - window_s, t]`` as :func:`gust_3s`; for the same
    accepted samples both give the same gust to rounding (< 1e-12 m/s). Bad samples (NaN/inf,
    negative, above ``max_speed_mps``, time not after the last accepted one) are rejected and
    counted in :attr:`rejected` and :attr:`rejected_by_reason`; they never enter the mean.

    The running sum is re-summed from the buffer every ``capacity`` updates, so rounding error
    does not accumulate over long runs (amortised O(1)). The running maximum uses a monotone
    deque (amortised O(1)).

    Args:
        window_s: window length [s].
        nominal_rate_hz: expected sampling rate; the window is ``degraded`` when it holds fewer
            than ``min_fraction * window_s * nominal_rate_hz`` valid samples. If None, the rate is
            estimated once from the median of the first 8 accepted sample intervals (until then
            every window is degraded).
        min_fraction: fraction of the nominal sample count needed for a non-degraded window.
        max_speed_mps: plausibility limit for a sample.

    Raises:
        GustError: bad options.
    """

    _RATE_PROBE = 8

    def __init__(
        self,
        *,
        window_s: float = 3.0,
        nominal_rate_hz: float | None = None,
        min_fraction: float = 0.8,
        max_speed_mps: float = MAX_SPEED_MPS,
    ) -> None:
        _check_window(window_s)
        if nominal_rate_hz is not None and not (
            math.isfinite(nominal_rate_hz) and nominal_rate_hz > 0
        ):
            raise GustError(f"nominal_rate_hz must be positive, got {nominal_rate_hz!r}")
        if not (0.0 < min_fraction <= 1.0):
            raise GustError(f"min_fraction must be in (0, 1], got {min_fraction!r}")
        self.window_s = float(window_s)
        self.min_fraction = float(min_fraction)
        self.max_speed_mps = float(max_speed_mps)
        self._rate_hz = nominal_rate_hz
        cap = 16 if nominal_rate_hz is None else max(16, int(window_s * nominal_rate_hz * 2) + 2)
        self._t: list[float] = [0.0] * cap
        self._v: list[float] = [0.0] * cap
        self._head = 0  # index of the oldest sample
        self._size = 0
        self._sum = 0.0
        self._updates = 0
        # monotone deque of (t, v) with decreasing v, for the window maximum
        self._max_t: list[float] = []
        self._max_v: list[float] = []
        self._max_head = 0
        self._last_t = -math.inf
        self._probe: list[float] = []
        self.accepted = 0
        self.rejected_by_reason: dict[str, int] = {
            "not_finite": 0,
            "negative": 0,
            "too_high": 0,
            "time_not_increasing": 0,
        }

    @property
    def rejected(self) -> int:
        """Total number of rejected samples."""
        return sum(self.rejected_by_reason.values())

    @property
    def nominal_rate_hz(self) -> float | None:
        """The nominal sampling rate (given, or estimated once enough samples arrived)."""
        return self._rate_hz

    def push(self, t_s: float, speed_mps: float) -> bool:
        """Add one sample; return False (and count it) if it is rejected."""
        try:
            t = float(t_s)
            v = float(speed_mps)
        except (TypeError, ValueError):
            self.rejected_by_reason["not_finite"] += 1
            return False
        if not (math.isfinite(t) and math.isfinite(v)):
            self.rejected_by_reason["not_finite"] += 1
            return False
        if v < 0.0:
            self.rejected_by_reason["negative"] += 1
            return False
        if v > self.max_speed_mps:
            self.rejected_by_reason["too_high"] += 1
            return False
        if t <= self._last_t:
            self.rejected_by_reason["time_not_increasing"] += 1
            return False
        if self._rate_hz is None:
            self._probe_rate(t)
        self._last_t = t
        self._evict(t)
        if self._size == len(self._t):
            self._grow()
        cap = len(self._t)
        j = (self._head + self._size) % cap
        self._t[j] = t
        self._v[j] = v
        self._size += 1
        self._sum += v
        self._tick()
        # monotone deque for the maximum
        mt, mv = self._max_t, self._max_v
        while len(mv) > self._max_head and mv[-1] <= v:
            mv.pop()
            mt.pop()
        mt.append(t)
        mv.append(v)
        self.accepted += 1
        return True

    def current(self, t_s: float | None = None) -> GustWindow:
        """Return the gust of the window ending at ``t_s`` (default: the last accepted sample).

        Raises:
            GustError: ``t_s`` is earlier than the last accepted sample or not finite.
        """
        if t_s is not None:
            t = float(t_s)
            if not math.isfinite(t) or t < self._last_t:
                raise GustError(
                    f"current(t_s={t_s!r}): time must be finite and not before the last sample "
                    f"({self._last_t:.9g} s)"
                )
            self._evict(t)
        n = self._size
        if n == 0:
            return GustWindow(math.nan, math.nan, 0, True)
        gust = self._sum / n
        vmax = self._max_v[self._max_head]
        return GustWindow(gust, vmax, n, self._is_degraded(n))

    # -- internals -----------------------------------------------------------------------------
    def _is_degraded(self, n: int) -> bool:
        if self._rate_hz is None:
            return True
        expected = self.window_s * self._rate_hz
        return n < self.min_fraction * expected - 1e-9

    def _probe_rate(self, t: float) -> None:
        self._probe.append(t)
        if len(self._probe) > self._RATE_PROBE:
            dt = float(np.median(np.diff(self._probe)))
            self._rate_hz = 1.0 / dt
            self._probe = []

    def _evict(self, t: float) -> None:
        edge = t - self.window_s + EDGE_TOL_S
        cap = len(self._t)
        while self._size and self._t[self._head] <= edge:
            self._sum -= self._v[self._head]
            self._head = (self._head + 1) % cap
            self._size -= 1
            self._tick()
        while self._max_head < len(self._max_t) and self._max_t[self._max_head] <= edge:
            self._max_head += 1
        if self._max_head > 64 and self._max_head * 2 > len(self._max_t):
            del self._max_t[: self._max_head]
            del self._max_v[: self._max_head]
            self._max_head = 0

    def _tick(self) -> None:
        self._updates += 1
        if self._updates >= len(self._t):
            self._resum()

    def _resum(self) -> None:
        cap = len(self._t)
        h = self._head
        if h + self._size <= cap:
            self._sum = float(sum(self._v[h : h + self._size]))
        else:
            self._sum = float(sum(self._v[h:]) + sum(self._v[: (h + self._size) - cap]))
        if self._size == 0:
            self._sum = 0.0
        self._updates = 0

    def _grow(self) -> None:
        cap = len(self._t)
        h = self._head
        order = list(range(h, cap)) + list(range(h))
        self._t = [self._t[i] for i in order] + [0.0] * cap
        self._v = [self._v[i] for i in order] + [0.0] * cap
        self._head = 0


# --------------------------------------------------------------------------------------------
# site corrections and crosswind
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SiteCorrection:
    """Site factors of Section 3.2 (field test of the E233 on an embankment).

    Attributes:
        height_factor: multiplies the measured wind speed to get the wind at the vehicle
            (0.8 in the paper, from wind tunnel tests of Imai et al. 2002 and Hibino et al. 2011b).
        coefficient_factor_right: multiplies the aerodynamic coefficients for wind from the right
            of the direction of travel (``sin(beta_w) > 0``).
        coefficient_factor_left: the same for wind from the left (``sin(beta_w) < 0``). The paper
            uses 0.7 for the northerly wind (other substructure on that side) and 1 for the
            southerly wind; which of left/right that is depends on the site's track bearing.
    """

    height_factor: float = 0.8
    coefficient_factor_right: float = 1.0
    coefficient_factor_left: float = 1.0

    def __post_init__(self) -> None:
        for name in ("height_factor", "coefficient_factor_right", "coefficient_factor_left"):
            val = getattr(self, name)
            if not (math.isfinite(val) and val > 0.0):
                raise GustError(f"SiteCorrection.{name} must be a positive number, got {val!r}")

    @classmethod
    def from_mapping(cls, section: dict[str, Any], *, where: str = "site") -> SiteCorrection:
        """Build from a data-file section of ``{value, unit: "1", source}`` entries.

        Keys: ``height_factor``, ``coefficient_factor_right``, ``coefficient_factor_left``
        (each optional; a missing one keeps the default 1.0, except ``height_factor``, required).

        Raises:
            ParameterError: a field is malformed or unsourced.
        """
        from railwind_ros.physics.params import quantity

        kw = {"height_factor": quantity(section, "height_factor", "1", where=where)}
        for key in ("coefficient_factor_right", "coefficient_factor_left"):
            kw[key] = quantity(section, key, "1", where=where) if key in section else 1.0
        return cls(**kw)

    def wind_at_vehicle(self, measured_mps: ArrayLike) -> NDArray[np.float64]:
        """Measured wind speed times the height factor [m/s]."""
        return np.asarray(measured_mps, dtype=float) * self.height_factor

    def coefficient_factor(self, beta_w_rad: ArrayLike) -> NDArray[np.float64]:
        """Coefficient factor for wind angle(s) of attack ``beta_w`` (side chosen by its sign)."""
        s = np.sin(np.asarray(beta_w_rad, dtype=float))
        return np.where(s >= 0.0, self.coefficient_factor_right, self.coefficient_factor_left)


def wrap_angle(angle_rad: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to (-pi, pi]."""
    a = np.asarray(angle_rad, dtype=float)
    w = np.mod(a + np.pi, 2.0 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def wrap_angle_of(angle_rad: float) -> float:
    """:func:`wrap_angle` of one float (the same arithmetic, without numpy)."""
    w = (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


def crosswind_of(speed_mps: float, direction_from_rad: float, track_bearing_rad: float) -> tuple[float, float]:
    """:func:`crosswind` of plain floats, without numpy's per-call cost (the streaming estimator's
    path, once per estimate). Same checks, same errors."""
    if not (0.0 <= speed_mps <= MAX_SPEED_MPS and math.isfinite(direction_from_rad)
            and math.isfinite(track_bearing_rad)):
        cw, beta = crosswind(speed_mps, direction_from_rad, track_bearing_rad)  # raises the GustError
        return float(cw), float(beta)
    beta_w = wrap_angle_of(direction_from_rad - track_bearing_rad)
    return speed_mps * math.sin(beta_w), beta_w


def crosswind(
    speed_mps: ArrayLike, direction_from_rad: ArrayLike, track_bearing_rad: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Crosswind component and angle of attack of the wind ``beta_w``.

    Args:
        speed_mps: wind speed [m/s] (horizontal, non-negative).
        direction_from_rad: direction the wind blows from, clockwise from north [rad].
        track_bearing_rad: direction of travel, clockwise from north [rad].

    Returns:
        ``(crosswind_mps, beta_w_rad)``: the component normal to the track
        ``speed * sin(beta_w)`` [m/s], positive for wind from the right of the direction of
        travel, and ``beta_w = direction_from - track_bearing`` wrapped to (-pi, pi] [rad]
        (0 = head wind, pi/2 = wind from the right), broadcast together.

    Raises:
        GustError: a speed is invalid or an angle is not finite.
    """
    u = validate_speeds(speed_mps)
    d = np.asarray(direction_from_rad, dtype=float)
    b = np.asarray(track_bearing_rad, dtype=float)
    if not (np.isfinite(d).all() and np.isfinite(b).all()):
        raise GustError("crosswind: wind direction and track bearing must be finite angles")
    beta_w = wrap_angle(d - b)
    return u * np.sin(beta_w), np.broadcast_to(
        beta_w, np.broadcast_shapes(u.shape, beta_w.shape)
    ).copy()
