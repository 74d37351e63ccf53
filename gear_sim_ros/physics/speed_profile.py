"""The drive's set point as a function of the sample index (:class:`SpeedProfile`): a
ramp plus a sinusoid, and the knots where the simulator splits its kernel calls so that
the set point is linear within each (:mod:`.simulator` says how they act)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .model import Condition

#: at most this many samples between two knots of the set point's trajectory
KNOT_SAMPLES = 256
#: at least this many knots per period of the set point's fluctuation
KNOTS_PER_FLUCTUATION = 64


@dataclass(frozen=True)
class SpeedProfile:
    """The drive's set point [rad/s] as a function of the sample index.

    A ramp from ``w_from`` at sample ``ramp_start`` to ``w_to`` over
    ``ramp_samples`` samples (0: ``w_to`` throughout), plus
    ``amp`` sin(``phase0`` + 2 pi (i - origin) / ``period``), ``period`` in
    samples. Knots (where the simulator splits its kernel calls) lie every
    ``knot_step`` samples from ``origin`` and at the ramp's end.
    """

    origin: int
    w_to: float
    ramp_start: int = 0
    ramp_samples: int = 0
    w_from: float = 0.0
    amp: float = 0.0
    period: float = 1.0
    phase0: float = 0.0
    knot_step: int = KNOT_SAMPLES

    @property
    def ramp_end(self) -> int:
        return self.ramp_start + self.ramp_samples

    def ramping(self, i: int) -> bool:
        """True while the set point ramps at sample ``i``."""
        return self.ramp_samples > 0 and i < self.ramp_end

    def ramp_value(self, i: int) -> float:
        """The ramp's part of the set point at sample ``i`` [rad/s]."""
        if not self.ramping(i):
            return self.w_to
        return self.w_from + (self.w_to - self.w_from) * ((i - self.ramp_start)
                                                          / self.ramp_samples)

    def phase(self, i: int) -> float:
        """The phase of the set point's fluctuation at sample ``i`` [rad]."""
        return self.phase0 + 2.0 * math.pi * (i - self.origin) / self.period

    def value(self, i: int) -> float:
        """The set point at sample ``i`` [rad/s]."""
        w = self.ramp_value(i)
        return w + self.amp * math.sin(self.phase(i)) if self.amp else w

    def constant_from(self, i: int) -> bool:
        """True if the set point stays constant from sample ``i`` on (no oscillation, no ramp)."""
        return not self.amp and not self.ramping(i)

    def next_knot(self, i: int) -> int | None:
        """The first knot after sample ``i`` (None: the set point is constant)."""
        if self.constant_from(i):
            return None
        k = self.origin + self.knot_step * ((i - self.origin) // self.knot_step + 1)
        return min(k, self.ramp_end) if self.ramping(i) else k

    @classmethod
    def plan(cls, cond: Condition, i: int, fs: float, old: SpeedProfile | None = None,
             old_cond: Condition | None = None) -> SpeedProfile:
        """The profile after ``cond`` is installed at sample ``i``."""
        ramp: dict = {}
        amp = cond.speed_fluctuation
        period = cond.speed_fluctuation_period * fs
        phase0 = math.fmod(old.phase(i), 2 * math.pi) if old is not None and old.amp else 0.0
        if old is None or old_cond is None:
            pass
        elif cond.speed != old_cond.speed or amp != old.amp or (
                old.ramping(i) and cond.speed_ramp != old_cond.speed_ramp):
            # the set point moves to its new trajectory: over speed_ramp (from where it
            # is now: the ramp's base takes up the change of the fluctuation's term), or
            # in a step
            n = int(round(cond.speed_ramp * fs))
            if n > 0:
                ramp = {"ramp_start": i, "ramp_samples": n,
                        "w_from": old.value(i) - amp * math.sin(phase0)}
        elif old.ramping(i):
            ramp = {"ramp_start": old.ramp_start, "ramp_samples": old.ramp_samples,
                    "w_from": old.w_from}
        step = KNOT_SAMPLES if not amp else \
            max(1, min(KNOT_SAMPLES, int(period // KNOTS_PER_FLUCTUATION)))
        return cls(origin=i, w_to=cond.speed, amp=amp, period=period, phase0=phase0,
                   knot_step=step, **ramp)
