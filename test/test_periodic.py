"""The fast path: the periodic steady state, replayed, against RK4 throughout."""

import math

import numpy as np
import pytest

from gear_sim_ros.physics.fastpath import TOLERANCE, OrbitWatch, Snapshot, period_samples
from gear_sim_ros.physics.simulator import BLOCK_TRUTH_COLUMNS, GearboxSimulator

FS = 51200
#: replay against RK4: 100 times the switching tolerance, far below a 1 % line error
BOUND = 100 * 1e-8


def _pair(cfg, cond, n):
    fast = GearboxSimulator(cfg.params, cond)
    slow = GearboxSimulator(cfg.params, cond, fast_path=False)
    return fast, fast.advance(n), slow, slow.advance(n)


def _rel(a, b):
    """Largest difference of each column, relative to that column's range."""
    return np.max(np.abs(a - b), axis=0) / np.maximum(np.ptp(b, axis=0), 1e-300)


def test_period_of_whole_samples():
    rpm = 2 * math.pi / 60
    assert period_samples(FS, 1500 * rpm) == (2048, 1)
    assert period_samples(FS, 1000 * rpm) == (3072, 1)
    assert period_samples(FS, 1280 * rpm)[0] % 1 == 0      # 2400 samples
    # 7/3 of a sample short of whole per turn: three turns are whole
    assert period_samples(FS, 51200 * 60 / (2400 + 1 / 3) * rpm) == (7201, 3)
    assert period_samples(FS, 1234 * rpm) is None


@pytest.mark.parametrize("friction, severity", [("ehl", 1.0), ("coulomb", 0.5)])
def test_the_replayed_steady_state_is_what_rk4_gives(cfg, friction, severity):
    cond = cfg.condition.with_(friction_model=friction, severity=severity)
    fast, f, slow, s = _pair(cfg, cond, 4 * FS)
    assert fast.path == "periodic" and slow.path == "rk4"
    assert fast.replay_from is not None and fast.replay_from < 3 * FS
    # before the switch the two runs are the same computation
    k = fast.replay_from
    assert np.array_equal(f.acc[:k], s.acc[:k])
    # after it, the replay stays within a few tolerances of RK4 (the transient left
    # at the switch is below the tolerance and still decays)
    assert np.all(_rel(f.acc, s.acc) < BOUND)
    for c in (0, 2, 3, 4, 5, 6, 7):          # all truth columns but the gear angle
        assert _rel(f.truth[:, c:c + 1], s.truth[:, c:c + 1])[0] < BOUND
    # the gear angle does not repeat with the pinion: it must still be continuous
    dg = np.angle(np.exp(1j * (f.truth[:, 1] - s.truth[:, 1])))
    assert np.max(np.abs(dg)) < 1e-8


def test_blocks_joined_end_to_end_are_one_long_run_on_the_fast_path(cfg):
    one = GearboxSimulator(cfg.params, cfg.condition).advance(3 * FS)
    sim = GearboxSimulator(cfg.params, cfg.condition)
    parts = [sim.advance(k) for k in (1000, 77777, FS, 3 * FS - 1000 - 77777 - FS)]
    assert sim.path == "periodic"
    assert np.array_equal(np.concatenate([p.acc for p in parts]), one.acc)
    assert np.array_equal(np.concatenate([p.truth for p in parts]), one.truth)


def test_a_change_during_the_replay_continues_from_the_right_state(cfg):
    """The state is integrated from the orbit's first sample to the change: the run
    after the change matches RK4 throughout (a change at an odd sample of a period)."""
    fast, _f, slow, _s = _pair(cfg, cfg.condition, 2 * FS + 777)
    assert fast.path == "periodic"
    assert np.allclose(fast.state, slow.state, rtol=0,
                       atol=BOUND * np.max(np.abs(slow.state)))
    assert fast.path == "periodic"            # asking for the state does not end it
    for sim in (fast, slow):
        sim.set_condition(severity=0.7, friction_model="coulomb")
    assert fast.path == "rk4"
    f, s = fast.advance(FS // 2), slow.advance(FS // 2)
    assert np.all(_rel(f.acc, s.acc) < BOUND)
    dg = np.angle(np.exp(1j * (f.truth[:, 1] - s.truth[:, 1])))
    assert np.max(np.abs(dg)) < 1e-8


def test_no_whole_period_stays_on_rk4_and_says_why(cfg):
    cond = cfg.condition.with_(speed=1234 * 2 * math.pi / 60)
    sim = GearboxSimulator(cfg.params, cond)
    sim.advance(2 * FS)
    assert sim.path == "rk4" and "1234 rpm" in sim.path_reason


def _period_change(cur, prev):
    """The documented switching measure, written again: the largest change of any
    column from one period to the next, relative to that column's range."""
    d = np.max(np.abs(cur - prev), axis=0)
    rng = np.ptp(cur, axis=0)
    return float(np.max(np.where(d == 0, 0.0, d / np.where(rng > 0, rng, np.nan))))


@pytest.mark.parametrize("friction, severity", [("ehl", 0.0), ("none", 0.5)])
def test_the_switch_is_at_the_first_period_that_repeats_the_one_before(cfg, friction,
                                                                       severity):
    """From the RK4 run alone: the first boundary (counted from sample 0) after which
    the last period differs from the one before by at most TOLERANCE of its range,
    in the six accelerations and every truth column but the gear angle; the fast
    path must switch exactly there, neither before (a transient replayed) nor after."""
    cond = cfg.condition.with_(friction_model=friction, severity=severity)
    fast, _f, _slow, s = _pair(cfg, cond, 3 * FS)
    p = period_samples(FS, cond.speed)[0]
    cols = np.hstack([s.acc, s.truth[:, [0, 2, 3, 4, 5, 6, 7]]])
    want = None
    for k in range(2, s.n // p + 1):
        cur, prev = cols[(k - 1) * p:k * p], cols[(k - 2) * p:(k - 1) * p]
        if _period_change(cur, prev) <= TOLERANCE:
            want = k * p
            break
    assert want is not None and fast.replay_from == want, (fast.replay_from, want)


def _watch_two_periods(force):
    """An OrbitWatch fed the same period twice, with the mesh force ``force``."""
    p = 64
    w = OrbitWatch(origin=0, period=p, turns=1, gear_ratio=0.5)
    t = np.linspace(0, 2 * np.pi, p, endpoint=False)
    acc = np.outer(np.sin(t), np.ones(6))
    truth = np.outer(np.cos(t), np.ones(len(BLOCK_TRUTH_COLUMNS)))
    truth[:, 4] = force
    snap = Snapshot(p, np.zeros(20), np.zeros(3), np.zeros(1))
    for k in (1, 2):
        w.record((k - 1) * p, acc, truth)
        orbit = w.boundary(Snapshot(k * p, snap.y, snap.clock, snap.hist))
    return w, orbit


def test_a_steady_state_that_loses_contact_is_not_replayed():
    """Contact loss is outside the model, so such an orbit is not replayed (the
    simulator stays on RK4 and says why). Within the parameter ranges the model's
    steady state keeps contact (at 0.5 N m with a missing tooth the mesh force
    stays above 0.94 of its mean at every speed tried), so the rule is checked on
    the watch itself: the same period twice, once with a sample of negative force."""
    w, orbit = _watch_two_periods(np.full(64, 100.0))
    assert orbit is not None and not w.contact_lost
    force = np.full(64, 100.0)
    force[17] = -1.0
    w, orbit = _watch_two_periods(force)
    assert orbit is None and w.contact_lost
