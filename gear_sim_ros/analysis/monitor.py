"""Rolling-window monitoring of a block stream (no rclpy).

:class:`WindowedMonitor` is fed the blocks of a vibration stream (stamp and
columns, as :func:`gear_sim_ros.table.read_columns` gives them) and returns
an indicator set every ``hop`` samples over the last ``window`` samples. It
checks contiguity from the stamps alone: a gap (a dropped block) is reported
and the window restarts after it, so no window is ever computed across one.
The diagnostics node and the offline analysis both use it, so they give the
same values on the same data. Each window carries its shaft rate (from the
angle column) and its speed variation across the window; one that varies by
more than :data:`NONSTATIONARY_FRACTION` is marked ``nonstationary``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..table import ACC_COLUMNS
from .gaps import GapDetector
from .indicators import GearSpec, IndicatorEngine, minimum_window, synchronous_window
from .kernels import shaft_rate_hz, unwrapped_span

#: the channels analysed by default: every accelerometer column of the stream
ACC_CHANNELS = ACC_COLUMNS

#: a window whose shaft rate changes by more than this fraction across it is marked
#: ``nonstationary``: above 1/z1 (1.7 % for 58 teeth) the first mesh harmonic
#: sweeps more than one shaft order (f_r) during the window, so its line smears over
#: its own first sidebands and the sideband indicators (si, ser) of that window mix
#: the two; the 3rd harmonic smears from 1/(3 z1) = 0.6 % on. 2 % flags every
#: window whose first mesh line is smeared, and none of a steady stream (its
#: variation is of order 1e-5).
NONSTATIONARY_FRACTION = 0.02
#: the part of a window at each end over which its start and end rates are taken
SPEED_VARIATION_PART = 0.2


def speed_variation(angle: np.ndarray, part: float = SPEED_VARIATION_PART) -> float:
    """Relative change of the shaft rate across a window, from its angle column:
    (rate over the last fifth - rate over the first fifth) / mean rate (signed:
    > 0 speeding up). NaN when the window is too short or does not turn."""
    n = len(angle)
    k = int(n * part)
    if k < 2:
        return math.nan
    mean = abs(unwrapped_span(angle)) / (n - 1)
    if mean == 0.0:
        return math.nan
    first = abs(unwrapped_span(angle[:k])) / (k - 1)
    last = abs(unwrapped_span(angle[n - k:])) / (k - 1)
    return float((last - first) / mean)


@dataclass
class WindowResult:
    """The indicators of one window: its times, the shaft rate used, every value per channel."""
    t_start_s: float                 # s, first sample of the window
    t_end_s: float                   # s, one past the last sample
    shaft_hz: float               # shaft rate used (from the angle column or given)
    channels: tuple
    values: dict                   # indicator -> (channels,) array
    #: relative change of the shaft rate across the window (:func:`speed_variation`;
    #: NaN without an angle column)
    speed_variation: float = math.nan
    #: |speed_variation| > NONSTATIONARY_FRACTION: the line indicators of the window
    #: are smeared by the speed change
    nonstationary: bool = False

    def flat(self) -> dict:
        """``{"<channel>.<indicator>": value}``: one row of the indicator table."""
        out = {}
        for name, v in self.values.items():
            for c, ch in enumerate(self.channels):
                out[f"{ch}.{name}"] = float(v[c])
        return out


@dataclass
class MonitorEvents:
    """What one block fed to the monitor gave: finished windows and gaps found."""
    results: list = field(default_factory=list)
    gaps: list = field(default_factory=list)       # (stamp_ns, missing samples)


class WindowedMonitor:
    """Windows of ``window_s`` every ``hop_s`` over a stream of blocks, their indicators
    computed as the diagnostics node and ``gear-sim analyze`` report them; a gap restarts
    the windows (none spans it)."""
    def __init__(self, gear: GearSpec, sample_rate: float | None, window_s: float = 1.0,
                 hop_s: float = 0.5, channels: Sequence[str] = ACC_CHANNELS,
                 window: str = "hann", n_harmonics: int = 3, n_sidebands: int = 3,
                 shaft_hz: float | None = None, tacho: tuple[int, str] | None = None,
                 envelope: bool = True) -> None:
        if not window_s >= 0:
            raise ValueError(f"window_s = {window_s!r} is not allowed: must be > 0, or 0 for "
                             "automatic")
        from .kernels import warm_up
        warm_up()          # compiled kernels ready before the first window, not in it
        if not hop_s > 0:
            raise ValueError(f"hop_s = {hop_s!r} is not allowed: must be > 0")
        self.engine = IndicatorEngine(gear, n_harmonics, n_sidebands, window)
        #: the envelope indicators when the stream gives its bearings' orders (format 11)
        self.envelope = bool(envelope)
        self.gear = gear
        self.window_s, self.hop_s = float(window_s), float(hop_s)
        self.channels = tuple(channels)
        self.shaft_hz = shaft_hz
        #: (pulses per revolution, shaft): the angle from the stream's tacho column, as a
        #: test rig has it (computed order tracking per window), not its exact angle
        self.tacho = tacho
        self.gaps = GapDetector(sample_rate)
        self._pending: tuple[int, dict] | None = None   # first block, while the rate is unknown
        self._synchronous = False      # the automatic window holds whole turns
        self.windows = 0
        self.reset()

    @property
    def sample_rate(self) -> float | None:
        return self.gaps.sample_rate

    def window_samples(self, fs: float, shaft_hz: float | None) -> int:
        """Samples per window. ``window_s = 0`` (automatic): the shortest window
        holding whole turns of both shafts that resolves the sidebands, so every
        order falls on a bin; if no whole number of samples does, the minimum
        that resolves them."""
        if self.window_s > 0:
            return int(round(self.window_s * fs))
        if shaft_hz is None:
            raise ValueError("window_s = 0 (automatic) needs the shaft speed")
        z1, z2 = self.gear.teeth_pinion, self.gear.teeth_gear
        need = minimum_window(self.gear.slower_shaft_hz(shaft_hz))
        n = synchronous_window(fs, shaft_hz, z1, z2, need)
        if n is None or n > 8 * need * fs:
            self._synchronous = False
            return int(math.ceil(need * fs))
        self._synchronous = True
        return n

    def set_condition(self, row: dict) -> None:
        """Take the speed and sample rate from a condition-topic row (the columns
        of :func:`gear_sim_ros.table.read_columns`); the rate only if the stream
        has not given one yet."""
        self.shaft_hz = float(row["speed_rpm"][0]) / 60.0
        if self.gaps.sample_rate is None:
            self.gaps.sample_rate = float(row["sample_rate_hz"][0])
        if "teeth_pinion" in row:      # the stream says which gears it comes from
            orders = None
            if "bearing_bpfo_order" in row and self.envelope:
                o = [float(row[f"bearing_{k}_order"][0]) for k in ("ftf", "bpfo", "bpfi", "bsf")]
                orders = (o[0], o[1], o[2], o[3])
            gear = GearSpec(int(row["teeth_pinion"][0]), int(row["teeth_gear"][0]), orders)
            if gear != self.gear:
                self.gear = gear
                self.engine.gear = gear
                self.reset()

    def reset(self) -> None:
        """Forget the buffered samples (after a gap): the next window starts afresh."""
        self._buf: np.ndarray | None = None
        self._fill = 0
        self._base = 0          # samples since the reset at buffer position 0
        self._next_end: int | None = None   # end (samples since reset) of the next window
        self._t0_ns: int | None = None      # stamp of sample 0 since the reset
        self._win: int | None = None        # samples per window in use

    def feed(self, stamp_ns: int, columns: dict) -> MonitorEvents:
        """Add one block; returns the windows it completes and any gap before it."""
        ev = MonitorEvents()
        n = len(columns[self.channels[0]])
        missing = self.gaps.check(stamp_ns, n)
        if missing != 0:
            ev.gaps.append((stamp_ns, missing))
            self.reset()
            self._pending = None
        if self.sample_rate is None:   # rate not known yet: wait for the second block
            self._pending = (stamp_ns, columns)
            return ev
        if self._pending is not None:
            ev.results += self._feed(*self._pending)
            self._pending = None
        ev.results += self._feed(stamp_ns, columns)
        return ev

    def _feed(self, stamp_ns: int, columns: dict) -> list:
        fs = self.sample_rate
        assert fs is not None           # feed() holds the blocks until the rate is known
        if self.tacho is not None:
            angle = columns.get("tacho")        # the windows estimate the angle from it
            if angle is None:
                raise ValueError("the stream has no tacho column (the angle is to come from "
                                 "the tacho: run the simulator's sensor chain)")
            win = self.window_samples(fs, self.shaft_hz)
        else:
            angle = columns.get("pinion_angle")
            win = self.window_samples(fs, self._speed_of(angle, fs))
        hop = max(1, int(round(self.hop_s * fs)))
        data = np.stack([np.asarray(columns[c], dtype=float) for c in self.channels])
        rows = len(self.channels) + (angle is not None)
        if angle is not None:
            data = np.vstack([data, np.asarray(angle, dtype=float)[None, :]])
        n = data.shape[1]
        if self._buf is None or self._buf.shape[0] != rows or win != self._win:
            # first block, or the automatic window changed with the speed: restart
            self._buf = np.empty((rows, 2 * win + n))
            self._fill, self._base, self._next_end = 0, 0, win
            self._t0_ns = stamp_ns
            self._win = win
        if self._buf.shape[1] - self._fill < n:
            # keep the last window's worth, drop the rest (amortised: once per window)
            keep = min(win, self._fill)
            self._buf[:, :keep] = self._buf[:, self._fill - keep:self._fill]
            self._base += self._fill - keep
            self._fill = keep
            if self._buf.shape[1] - self._fill < n:
                self._buf = np.concatenate(
                    [self._buf[:, :self._fill], np.empty((rows, win + n))], axis=1)
        self._buf[:, self._fill:self._fill + n] = data
        self._fill += n
        out = []
        assert self._next_end is not None     # set along with the buffer
        while self._next_end <= self._base + self._fill:
            b = self._next_end - self._base
            out.append(self._compute(b - win, b, fs, angle is not None))
            self._next_end += hop
            self.windows += 1
        return out

    def _from_tacho(self, x: np.ndarray, tacho: np.ndarray,
                    fs: float) -> tuple[np.ndarray, np.ndarray]:
        """The window's channels between its first and last tacho edge, and the pinion's
        angle there estimated from the edges
        (:func:`~gear_sim_ros.analysis.order_tracking.angle_from_tacho`)."""
        from .errors import AnalysisError
        from .order_tracking import pinion_angle_from_tacho
        assert self.tacho is not None
        try:
            est = pinion_angle_from_tacho(tacho, fs, *self.tacho, (self.gear.teeth_pinion,
                                                                   self.gear.teeth_gear))
        except AnalysisError as e:
            raise ValueError(f"no angle from the tacho in this window: {e}") from None
        return x[:, est.start:est.stop], est.angle

    def _speed_of(self, angle: np.ndarray | None, fs: float) -> float | None:
        """Pinion rate [Hz] from a block's angle column (rounded to 1e-3 Hz, so the
        automatic window stays put at a steady speed), else the given speed."""
        if self.window_s > 0:
            return self.shaft_hz
        if angle is not None and len(angle) > 1:
            span = unwrapped_span(np.asarray(angle, dtype=float))
            return round(abs(span) / (2 * math.pi) * fs / (len(angle) - 1), 3)
        return self.shaft_hz

    def _compute(self, a: int, b: int, fs: float, have_angle: bool) -> WindowResult:
        assert self._buf is not None and self._t0_ns is not None   # _feed set them
        nch = len(self.channels)
        x = self._buf[:nch, a:b]
        angle = self._buf[nch, a:b] if have_angle else None
        synchronous = self.window_s == 0 and self._synchronous
        if self.tacho is not None and angle is not None:
            x, angle = self._from_tacho(x, angle, fs)
            synchronous = False
        shaft_hz = shaft_rate_hz(angle, fs) if angle is not None else self.shaft_hz
        if shaft_hz is None:
            raise ValueError("no shaft speed: the stream has no pinion_angle column and no "
                             "speed was given")
        values = self.engine.compute(x, fs, shaft_hz, angle, synchronous=synchronous)
        t_start_s = self._t0_ns / 1e9 + (self._base + a) / fs
        variation = speed_variation(angle) if angle is not None else math.nan
        return WindowResult(t_start_s, t_start_s + (b - a) / fs, shaft_hz, self.channels, values,
                            variation, bool(abs(variation) > NONSTATIONARY_FRACTION))
