"""The fast path at a constant operating point: replaying the periodic steady state.

At a constant operating point the model is autonomous in the pinion's angle:
the mesh and friction tables depend on the pinion angle only (the broken
tooth is on the pinion; nothing depends on the gear's angle), the drive holds
the mean speed, and every mode is damped. Its solution therefore converges to
a periodic orbit of one pinion revolution, and once it is there, integrating
further only reproduces that revolution (to round-off). This module decides
when the RK4 solution has reached its orbit and then replays it.

* **When it applies**: a revolution (or ``q`` of them, q <= :data:`MAX_TURNS`)
  must be a whole number of samples, so that sample times repeat; a speed of
  1500 rpm at 51.2 kHz gives 2048 samples. Otherwise the simulator stays on
  RK4 (and says so).
* **When it switches**: the simulator integrates with RK4 and compares
  every period with the one before, column by column (the six accelerations,
  the mesh force, transmission error, speed deviations, mesh stiffness,
  friction force and the pinion angle). When no sample differs by more than
  :data:`TOLERANCE` times that column's range over the period (and the mesh
  force stays positive: contact loss is not modelled, so such an orbit is not
  replayed), the last period is the orbit. Periods are counted from the
  sample at which the condition was installed, so the switch happens at the
  same sample whatever the block sizes, and blocks joined end to end remain
  one long run.
* **The error of the choice**: at the switch the remaining transient is below
  the tolerance and still decaying; RK4 would go on reproducing it to that
  size. ``gear-sim bench integrator`` measures both paths on the same cases.
* **Leaving it**: a condition change (or a request for the state) needs the
  state at the current sample: it is integrated from the orbit's first sample,
  at most one period of RK4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: relative tolerance of the period-to-period comparison (of each column's range)
TOLERANCE = 1e-8
#: at most this many times the base period (one pinion revolution; with tooth
#: deviations the hunting period) in a period of whole samples
MAX_TURNS = 8
#: at most this many samples in a period (memory: 14 doubles a sample)
MAX_PERIOD_SAMPLES = 1 << 20
#: truth columns compared (kernel order): all but the gear angle, which does
#: not repeat with the pinion (its nominal part is added on replay)
_TRUTH_COMPARED = (0, 2, 3, 4, 5, 6, 7, 8)


def period_samples(sample_rate: float, pinion_speed: float,
                   turns: int = 1) -> tuple[int, int] | None:
    """(samples, revolutions) of the shortest period of whole samples, or None.

    ``turns``: the pinion revolutions after which the model repeats (1 for ideal
    gears; with tooth deviations the hunting period z2 / gcd(z1, z2), after which
    the same teeth meet again); the period is a multiple of it."""
    per_rev = sample_rate * 2.0 * math.pi / pinion_speed
    for k in range(1, MAX_TURNS + 1):
        q = k * turns
        n = q * per_rev
        m = round(n)
        if m >= 1 and abs(n - m) <= 1e-9 * n and m <= MAX_PERIOD_SAMPLES:
            return int(m), q
    return None


@dataclass
class Snapshot:
    """Integrator state at a sample: y (20), clock (3), filter history."""

    index: int
    y: np.ndarray
    clock: np.ndarray
    hist: np.ndarray


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    """Largest period-to-period change of any column, relative to its range."""
    worst = 0.0
    for c in range(a.shape[1]):
        rng = float(np.ptp(a[:, c]))
        d = float(np.max(np.abs(a[:, c] - b[:, c])))
        if d == 0.0:
            continue
        worst = max(worst, d / rng if rng > 0 else math.inf)
    return worst


class OrbitWatch:
    """Watches the RK4 output of one condition for its periodic steady state."""

    def __init__(self, origin: int, period: int, turns: int, gear_ratio: float,
                 separation_modelled: bool = False, substeps: int = 0):
        self.origin = origin
        self.period = period
        self.turns = turns
        # gear revolutions per period, modulo whole turns
        self.gear_step = math.fmod(turns * gear_ratio, 1.0)
        self._acc = np.empty((2 * period, 6))
        self._truth = np.empty((2 * period, len(_TRUTH_COMPARED) + 1))
        #: the sensor chain's substep input (substeps > 0): recorded and replayed with
        #: the rest (a periodic state gives periodic forces; not compared)
        self.substeps = substeps
        self._forces = np.empty((2 * period * substeps, 8)) if substeps else None
        #: with tooth deviations a zero mesh force is a modelled separation, not a loss
        #: of the model's validity
        self.separation_modelled = separation_modelled
        self._filled = 0            # samples of the current period recorded
        self._have_previous = False
        self.last_change = math.inf  # relative change at the last boundary
        #: the last period repeated but lost contact (mesh force <= 0): not replayed
        self.contact_lost = False

    def next_boundary(self, index: int) -> int:
        k = (index - self.origin) // self.period
        return self.origin + (k + 1) * self.period

    def record(self, index: int, acc: np.ndarray, truth: np.ndarray,
               forces: np.ndarray | None = None) -> None:
        """Samples ``index ..`` of RK4 output (never across a boundary); ``forces`` their
        substep rows when the watch keeps them."""
        n = acc.shape[0]
        at = self.period + self._filled
        self._acc[at:at + n] = acc
        self._truth[at:at + n] = truth
        if self._forces is not None and forces is not None:
            ss = self.substeps
            self._forces[at * ss:(at + n) * ss] = forces
        self._filled += n

    def boundary(self, snap: Snapshot) -> Orbit | None:
        """At a period boundary: the orbit if the last period repeated the one before."""
        p = self.period
        orbit = None
        if self._filled == p and self._have_previous:
            cur_a, prev_a = self._acc[p:], self._acc[:p]
            cur_t = self._truth[p:][:, _TRUTH_COMPARED]
            prev_t = self._truth[:p][:, _TRUTH_COMPARED]
            self.last_change = max(_changed(cur_a, prev_a), _changed(cur_t, prev_t))
            repeated = self.last_change <= TOLERANCE
            self.contact_lost = repeated and not self.separation_modelled and \
                not np.all(self._truth[p:, 4] > 0)
            if repeated and not self.contact_lost:
                forces = None if self._forces is None else \
                    self._forces[p * self.substeps:].copy()
                orbit = Orbit(snap, self._acc[p:].copy(), self._truth[p:].copy(),
                              self.gear_step, self.last_change, forces)
        complete = self._filled == p
        self._acc[:p] = self._acc[p:]
        self._truth[:p] = self._truth[p:]
        if self._forces is not None:
            self._forces[:p * self.substeps] = self._forces[p * self.substeps:]
        self._have_previous = complete
        self._filled = 0
        return orbit


class Orbit:
    """One period of output, replayed from sample ``start.index`` on."""

    def __init__(self, start: Snapshot, acc: np.ndarray, truth: np.ndarray,
                 gear_step: float, change: float, forces: np.ndarray | None = None):
        self.start = start
        #: the sensor chain's substep input over the period (None: no chain)
        self.forces = forces
        self.acc = acc
        self.truth = truth
        self.gear_step = gear_step
        self.change = change
        self.period = acc.shape[0]

    def fill(self, index: int, acc: np.ndarray, truth: np.ndarray,
             forces: np.ndarray | None = None) -> None:
        """Samples ``index ..`` of the steady state into ``acc`` and ``truth`` (and their
        substep rows into ``forces``, if given and kept)."""
        n, p = acc.shape[0], self.period
        ss = 0 if forces is None or self.forces is None else self.forces.shape[0] // p
        done = 0
        while done < n:                         # one run of whole period samples at a time
            rel = index - self.start.index + done
            k, j = rel % p, rel // p
            m = min(n - done, p - k)
            acc[done:done + m] = self.acc[k:k + m]
            truth[done:done + m] = self.truth[k:k + m]
            # the recorded period is the one before start.index, so the gear has turned
            # gear_step revolutions more by the first replayed period, and so on
            turned = np.mod(np.float64((j + 1) * self.gear_step), 1.0)
            truth[done:done + m, 1] = np.mod(self.truth[k:k + m, 1] + turned * (2.0 * math.pi),
                                             2.0 * math.pi)
            if ss:
                assert forces is not None and self.forces is not None
                rows = forces[done * ss:(done + m) * ss]
                rows[:] = self.forces[k * ss:(k + m) * ss]
                # the gear's turns: the same shift (the chain reads turns modulo whole ones)
                rows[:, 7] += turned
            done += m

    def where(self, index: int) -> tuple[int, float]:
        """(samples into the current period, gear revolutions to add to the clock)."""
        rel = index - self.start.index
        return rel % self.period, math.fmod((rel // self.period) * self.gear_step, 1.0)
