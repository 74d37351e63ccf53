"""The figures and tables of docs/model/bearings.md.

Run from the project root: ``python docs/bearing_figures.py`` (about a minute on a 2-core
VM).

1. ``img/bearing_signature.png``: for a healthy gearbox and a 0.5 mm outer-race,
   inner-race and rolling-element defect on bearing pinion_a (100 um deep): pinion_y's
   time signal (50 ms), its spectrum, and the squared envelope spectrum in the band the
   kurtogram chooses, with the defect frequencies (BPFO, BPFI, 2 BSF, the shaft rate
   and FTF) marked. 1500 rpm, 20 N m, EHL friction, 1 m/s^2 of sensor noise, 4 s after
   the start, exact angle.
2. ``img/bearing_housing.png``: the same outer-race defect at the sensor chain's
   housing_input_y (the shipped housing, accelerometer, DAQ) against healthy: the
   impacts ring at the housing's modes.

It prints the defect frequencies of the shipped bearings at 1500 rpm, the envelope
indicators and the kurtogram's band per case (markdown tables), and the simulator's
speed with each defect against healthy. Computed as it comes: nothing tuned.
"""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gear_sim_ros.analysis.envelope import kurtogram, squared_envelope_spectrum  # noqa: E402
from gear_sim_ros.analysis.indicators import GearSpec, IndicatorEngine  # noqa: E402
from gear_sim_ros.config.files import load_config  # noqa: E402
from gear_sim_ros.physics.simulator import GearboxSimulator  # noqa: E402

IMG = Path(__file__).parent / "img"
FS = 51200.0
SECONDS = 4.0
CASES = {"healthy": {}, "outer race": {"outer_race_width_mm": 0.5},
         "inner race": {"inner_race_width_mm": 0.5},
         "rolling element": {"element_defect_width_mm": 0.5}}


def run(cfg, sensors=None, **changes):
    cond = cfg.condition.with_engineering(sensor_noise_ms2=1.0, **changes)
    sim = GearboxSimulator(cfg.params, cond, sensors=sensors)
    t = time.perf_counter()
    b = sim.advance(int(SECONDS * FS))
    return b, time.perf_counter() - t


def frequencies_table(cfg) -> str:
    g = cfg.params.bearing_geometry
    ratio = cfg.params.geometry.ratio
    rows = ["| shaft | f_r (Hz) | FTF | BPFO | BPFI | BSF |", "|---|---|---|---|---|---|"]
    for shaft, fr in (("pinion (input)", 25.0), ("gear (output)", 25.0 * ratio)):
        f = g.frequencies(fr)
        rows.append(f"| {shaft} | {fr:.2f} | {f['ftf']:.2f} | {f['bpfo']:.2f} | "
                    f"{f['bpfi']:.2f} | {f['bsf']:.2f} |")
    return "\n".join(rows)


def main() -> None:
    cfg = load_config()
    g = cfg.params.bearing_geometry
    f = g.frequencies(25.0)
    print(frequencies_table(cfg))
    eng = IndicatorEngine(GearSpec(58, 47, g.order_tuple()))
    marks = {"outer race": [f["bpfo"] * k for k in (1, 2, 3)],
             "inner race": [f["bpfi"] * k for k in (1, 2, 3)] + [25.0],
             "rolling element": [2 * f["bsf"] * k for k in (1, 2, 3)] + [f["ftf"]]}
    fig, ax = plt.subplots(len(CASES), 3, figsize=(13, 9), constrained_layout=True)
    rows = ["| case | band centre (kHz) | SK | bpfo_pinion | bpfi_pinion | bsf_pinion | RK4 s "
            "per simulated s |", "|---|---|---|---|---|---|---|"]
    for i, (name, ch) in enumerate(CASES.items()):
        b, wall = run(cfg, **ch)
        x = b.acc[:, 1]
        # the diagnostics' view of the second second (past the start's transient), with
        # the exact angle (the pinion's synchronous part off before the envelope)
        w = slice(int(FS), int(2 * FS))
        v = eng.compute(x[None, w], FS, 25.0, b.column("pinion_angle")[w])
        band = kurtogram(x[:16384], FS, low_hz=1000.0)
        rows.append(f"| {name} | {v['envelope_hz'][0] / 1e3:.1f} | "
                    f"{v['sk'][0]:.2f} | {v['bpfo_pinion'][0]:.1f} | "
                    f"{v['bpfi_pinion'][0]:.1f} | {v['bsf_pinion'][0]:.1f} | "
                    f"{wall / SECONDS:.3f} |")
        t = np.arange(x.size) / FS
        m = (t >= 1.0) & (t < 1.05)
        ax[i, 0].plot(t[m] * 1e3, x[m], lw=0.6)
        ax[i, 0].set_ylabel(f"{name}\npinion_y (m/s$^2$)")
        spec = np.abs(np.fft.rfft(x * np.hanning(x.size))) * 2 / np.hanning(x.size).sum()
        ff = np.fft.rfftfreq(x.size, 1 / FS)
        ax[i, 1].semilogy(ff / 1e3, spec, lw=0.4)
        ax[i, 1].axvspan(band.low / 1e3, band.high / 1e3, color="C1", alpha=0.2)
        fe, S = squared_envelope_spectrum(x, FS, (band.low, band.high))
        keep = fe <= 450
        ax[i, 2].plot(fe[keep], S[keep], lw=0.7)
        for k, at in enumerate(marks.get(name, [])):
            ax[i, 2].axvline(at, color="C3", ls=":", lw=0.9,
                             label="defect lines" if k == 0 else None)
        if name in marks:
            ax[i, 2].legend(loc="upper right", fontsize=7)
    ax[0, 0].set_title("time signal (50 ms)")
    ax[0, 1].set_title("spectrum (shaded: the kurtogram's band)")
    ax[0, 2].set_title("squared envelope spectrum")
    ax[-1, 0].set_xlabel("time (ms)")
    ax[-1, 1].set_xlabel("frequency (kHz)")
    ax[-1, 2].set_xlabel("frequency (Hz)")
    fig.savefig(IMG / "bearing_signature.png", dpi=110)
    print("\n" + "\n".join(rows))
    housing(cfg, f)


def housing(cfg, f) -> None:
    """The outer-race defect at the housing accelerometer against healthy."""
    fig, ax = plt.subplots(1, 2, figsize=(12, 3.6), constrained_layout=True)
    for name, ch in (("healthy", {}), ("outer race 0.5 mm", {"outer_race_width_mm": 0.5})):
        b, _ = run(cfg, sensors=cfg.sensors, **ch)
        x = np.asarray(b.sensors[:, b.sensor_columns.index("housing_input_y")], dtype=float)
        band = kurtogram(x[:16384], FS, low_hz=1000.0)
        fe, S = squared_envelope_spectrum(x, FS, (band.low, band.high))
        keep = fe <= 450
        t = np.arange(x.size) / FS
        m = (t >= 1.0) & (t < 1.05)
        ax[0].plot(t[m] * 1e3, x[m], lw=0.6, label=name)
        ax[1].plot(fe[keep], S[keep], lw=0.7,
                   label=f"{name} (band {band.low / 1e3:.1f}-{band.high / 1e3:.1f} kHz)")
    for k in (1, 2, 3):
        ax[1].axvline(k * f["bpfo"], color="C3", ls=":", lw=0.9)
    ax[0].set_xlabel("time (ms)")
    ax[0].set_ylabel("housing_input_y (m/s$^2$)")
    ax[1].set_xlabel("frequency (Hz)")
    ax[1].set_title("squared envelope spectrum (dotted: BPFO, 2, 3 x)")
    for a in ax:
        a.legend(fontsize=7)
    fig.savefig(IMG / "bearing_housing.png", dpi=110)


if __name__ == "__main__":
    main()
