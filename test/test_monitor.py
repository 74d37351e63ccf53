import numpy as np
import pytest

from gear_sim_ros.analysis.gaps import GapDetector
from gear_sim_ros.analysis.indicators import GearSpec, IndicatorEngine
from gear_sim_ros.analysis.monitor import ACC_CHANNELS, WindowedMonitor
from gear_sim_ros.physics.simulator import GearboxSimulator
from gear_sim_ros.table import stamp_ns

FS = 51200.0


def blocks(cfg, n_blocks, size=512, drop=(), **cond):
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(**cond))
    for i in range(n_blocks):
        b = sim.advance(size)
        if i in drop:
            continue
        cols = {c: b.acc[:, j] for j, c in enumerate(ACC_CHANNELS)}
        cols["pinion_angle"] = b.column("pinion_angle")
        yield stamp_ns(b.start_index, FS), cols, b


def test_windows_every_hop_and_same_values_as_the_engine_on_the_array(cfg):
    mon = WindowedMonitor(GearSpec(58, 47), None, window_s=1.0, hop_s=0.5)
    results, acc, ang = [], [], []
    for stamp, cols, b in blocks(cfg, 250, severity=0.5):
        results += mon.feed(stamp, cols).results
        acc.append(b.acc)
        ang.append(b.column("pinion_angle"))
    assert [round(r.t_start_s, 6) for r in results] == [0.0, 0.5, 1.0, 1.5]
    # offline: the same engine on the same samples gives the same values
    x = np.concatenate(acc).T
    a = np.concatenate(ang)
    eng = IndicatorEngine(GearSpec(58, 47))
    for r in results:
        i0 = int(round(r.t_start_s * FS))
        ref = eng.compute(x[:, i0:i0 + 51200], FS, r.shaft_hz, a[i0:i0 + 51200])
        for name in ("ser_1", "mesh_2", "fm4", "rms", "kurtosis"):
            assert np.allclose(r.values[name], ref[name], rtol=1e-12), name


def test_speed_comes_from_the_angle_column(cfg):
    mon = WindowedMonitor(GearSpec(58, 47), FS, window_s=0.5, hop_s=0.5)
    out = []
    for stamp, cols, _ in blocks(cfg, 60, speed=1200 * 2 * np.pi / 60):
        out += mon.feed(stamp, cols).results
    assert out and out[0].shaft_hz == pytest.approx(20.0, rel=1e-4)


def test_a_gap_is_reported_and_no_window_spans_it(cfg):
    mon = WindowedMonitor(GearSpec(58, 47), FS, window_s=0.5, hop_s=0.25)
    results, gaps = [], []
    for stamp, cols, _ in blocks(cfg, 200, drop={60}):
        ev = mon.feed(stamp, cols)
        results += ev.results
        gaps += ev.gaps
    gap_t = 61 * 512 / FS
    assert gaps == [(stamp_ns(61 * 512, FS), 512)]
    for r in results:
        assert r.t_end_s <= 60 * 512 / FS + 1e-9 or r.t_start_s >= gap_t - 1e-9


def test_gap_detector_estimates_the_rate_from_stamps():
    g = GapDetector()
    for k in range(5):
        assert g.check(stamp_ns(k * 1024, FS), 1024) == 0
    assert g.sample_rate == pytest.approx(FS)
    assert g.check(stamp_ns(7 * 1024, FS), 1024) == 2 * 1024
    assert g.gaps == 1


def test_automatic_window_holds_whole_turns_of_both_shafts(cfg):
    from gear_sim_ros.analysis.spectrum import line_amplitudes
    mon = WindowedMonitor(GearSpec(58, 47), FS, window_s=0.0, hop_s=1.0, window="rect")
    out, acc = [], []
    for stamp, cols, b in blocks(cfg, 400, severity=1.0):
        out += mon.feed(stamp, cols).results
        acc.append(b.acc[:, 1])
    assert out
    r = out[0]
    # 47 pinion turns = 58 gear turns = 1.88 s at 1500 rpm
    assert (r.t_end_s - r.t_start_s) == pytest.approx(1.88)
    # every order falls on a bin: the rect-window reading equals the exact DFT at
    # the mesh frequency and at its sidebands (no leakage, no scalloping)
    x = np.concatenate(acc)[:int(1.88 * FS)]
    exact = line_amplitudes(x, FS, [1425.0, 1450.0, 1475.0])
    got = [r.values["lsb_1_1"][1], r.values["mesh_1"][1], r.values["usb_1_1"][1]]
    assert np.allclose(got, exact, rtol=1e-9)


@pytest.mark.parametrize("shaft", ["pinion", "gear"])
def test_the_angle_from_the_tacho_gives_the_exact_angles_indicators(cfg, shaft):
    """``tacho=(pulses, shaft)`` (the diagnostics node's ``angle_source: tacho``): each
    window's angle comes from the stream's tacho column, a tacho on either shaft; FM4
    and NA4 of a housing channel are those of the exact angle over the same span (the
    window's first to last tacho edge) within 3 %, and the shaft rate within 1e-4."""
    from gear_sim_ros.analysis.kernels import shaft_rate_hz
    from gear_sim_ros.analysis.order_tracking import angle_from_tacho
    from gear_sim_ros.physics.sensors import SensorChainParams, Tacho
    sim = GearboxSimulator(cfg.params, cfg.condition.with_(severity=0.5),
                           sensors=SensorChainParams(tacho=Tacho(shaft=shaft)))
    mon = WindowedMonitor(GearSpec(58, 47), None, window_s=0.5, hop_s=0.5,
                          channels=("housing_output_y",), tacho=(10, shaft))
    results, x, exact, tacho = [], [], [], []
    for _ in range(200):
        b = sim.advance(512)
        cols = {c: b.column(c) for c in ("housing_output_y", "tacho")}
        results += mon.feed(stamp_ns(b.start_index, FS), cols).results
        x.append(b.column("housing_output_y"))
        exact.append(b.column("pinion_angle"))
        tacho.append(b.column("tacho"))
    x, exact, tacho = (np.concatenate(v) for v in (x, exact, tacho))
    eng = IndicatorEngine(GearSpec(58, 47))
    assert len(results) >= 3
    for k, r in enumerate(results):
        a = k * 25600
        est = angle_from_tacho(tacho[a:a + 25600], FS, 10)
        s = slice(a + est.start, a + est.stop)
        f = shaft_rate_hz(exact[s], FS)
        want = eng.compute(x[None, s], FS, f, exact[s])
        assert r.shaft_hz == pytest.approx(f, rel=1e-4)
        for name in ("fm4", "na4"):
            assert r.values[name][0] == pytest.approx(want[name][0], rel=0.03), (k, name)
    mon_none = WindowedMonitor(GearSpec(58, 47), None, channels=("housing_output_y",),
                               tacho=(10, shaft))
    with pytest.raises(ValueError, match="the stream has no tacho column"):
        for i in range(3):
            mon_none.feed(stamp_ns(512 * i, FS), {"housing_output_y": np.zeros(512)})
