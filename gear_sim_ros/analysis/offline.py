"""Offline analysis of a recording: indicators, spectra, trends (no rclpy, no ROS graph).

Reads the vibration and condition topics of an MCAP file, runs the same
:class:`~gear_sim_ros.analysis.monitor.WindowedMonitor` as the diagnostics
node (same windows, same values), and writes

* ``indicators.csv``   one row per window, every channel and indicator;
* ``spectrum.png``     Welch amplitude spectrum of a channel around the first
  three mesh harmonics (sidebands marked);
* ``spectrogram.png``  the channel's spectrogram up to 4 mesh harmonics;
* ``trends.png``       indicator trends over time with the ground-truth
  condition (severity, friction model) shaded;
* ``summary.json``     what was read and found.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ..errors import ParameterError, check_range
from ..physics.friction import FRICTION_MODELS
from ..recording.errors import RecordingError
from ..recording.reader import iter_messages, topics
from ..table import read_columns, stamp_to_ns
from .indicators import GearSpec, minimum_window
from .monitor import ACC_CHANNELS, WindowedMonitor
from .spectrum import welch_amplitude_spectrum

TREND_INDICATORS = ("ser_1", "si_1", "fm4", "na4", "kurtosis", "rms")


def find_topic(available, suffix: str) -> str | None:
    hits = [t for t in available if t.rstrip("/").endswith(suffix)]
    return hits[0] if hits else None


def analyze_recording(path, out_dir, channel: str = "pinion_y", window_s: float = 1.0,
                      hop_s: float = 0.5, teeth=None, progress=None) -> dict:
    """``teeth`` (pinion, gear): default the shipped parameters file's, as the node's.

    Every argument is checked before the recording is read through and before
    ``out_dir`` is created; errors are :class:`ParameterError` (named after the
    arguments) or :class:`RecordingError`."""
    say = progress or (lambda m: None)
    if channel not in ACC_CHANNELS:
        raise ParameterError("channel", channel, "one of " + ", ".join(ACC_CHANNELS))
    window_s, hop_s = check_window_and_hop(window_s, hop_s)
    if teeth is None:
        from ..config import read_parameters
        geo = read_parameters(None)[0]["geometry"]
        teeth = (int(geo["teeth_pinion"]), int(geo["teeth_gear"]))
    gear = GearSpec(*teeth)
    available = topics(path)
    vib = find_topic(available, "gearbox/vibration")
    if vib is None:
        raise RecordingError(f"{path}: none of the expected topics (.../gearbox/vibration) is "
                             "in the recording; it has " + (", ".join(sorted(available))
                                                             or "no topics"))
    cond_topic = find_topic(available, "gearbox/condition")
    if cond_topic and window_s > 0:
        # the condition topic is a handful of messages: reading it first lets a
        # window too short for the recording's slowest speed fail at once, not
        # after the vibration has been read up to the first window
        speeds = [float(read_columns(m)["speed_rpm"][0]) / 60.0
                  for *_x, m in iter_messages(path, [cond_topic])]
        check_window_for_speeds(window_s, gear, speeds)
    wanted = [vib] + ([cond_topic] if cond_topic else [])
    monitor = WindowedMonitor(gear, None, window_s, hop_s)
    results, gaps, conditions = [], [], []
    samples, first_stamp, fs = [], None, None
    n_blocks = 0
    for topic, _type, _log, _pub, msg in iter_messages(path, wanted):
        if topic == cond_topic:
            c = read_columns(msg)
            conditions.append({k: float(v[0]) for k, v in c.items()})
            monitor.set_condition(c)
            continue
        cols = read_columns(msg)
        stamp = stamp_to_ns(msg.header.stamp)
        if first_stamp is None:
            first_stamp = stamp
        try:
            ev = monitor.feed(stamp, cols)
        except ValueError as e:
            # a speed change the condition topic did not announce, stamps that
            # step back, no speed at all: the recording does not fit the options
            raise RecordingError(f"{path}: {e}") from None
        results += ev.results
        gaps += ev.gaps
        samples.append(cols[channel])
        n_blocks += 1
        if n_blocks % 2000 == 0:
            say(f"{n_blocks} blocks read, {len(results)} windows")
    if n_blocks == 0:
        raise RecordingError(f"{path}: the topic {vib} holds no messages")
    fs = monitor.sample_rate
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _write_csv(out / "indicators.csv", results)
    x = np.concatenate(samples).astype(float)
    pinion_hz = results[-1].pinion_hz if results else (monitor.speed_hz or 25.0)
    say(f"{n_blocks} blocks, {len(results)} windows, {len(gaps)} gap(s); writing plots")
    _plots(out, x, fs, first_stamp / 1e9, channel, pinion_hz, teeth[0], results, conditions)
    summary = {"file": str(path), "vibration_topic": vib, "condition_topic": cond_topic,
               "blocks": n_blocks, "samples": int(x.size), "sample_rate_hz": fs,
               "windows": len(results), "gaps": [{"t_s": s / 1e9, "missing_samples": n}
                                                 for s, n in gaps],
               "conditions": conditions, "channel": channel,
               "files": ["indicators.csv", "spectrum.png", "spectrogram.png", "trends.png"]}
    with open(out / "summary.json", "w") as f:
        json.dump(summary, f, indent=1)
    return summary


def check_window_and_hop(window_s, hop_s) -> tuple[float, float]:
    """``(window_s, hop_s)`` as floats, or ParameterError; the minimum window
    needs the shaft speed (:func:`check_window_for_speeds`)."""
    try:
        w = float(window_s)
    except (TypeError, ValueError):
        w = math.nan
    if not (math.isfinite(w) and w >= 0):
        raise ParameterError("window_s", window_s, "a length in s is needed: > 0 (at least "
                             "10 turns of the slower shaft), or 0 for automatic")
    return w, check_range("hop_s", hop_s, 0, low_open=True)


def check_window_for_speeds(window_s: float, gear: GearSpec, pinion_hz) -> None:
    """ParameterError unless ``window_s`` (> 0) resolves the sidebands at every
    pinion speed given (Hz; 0 or negative are ignored)."""
    slow = [gear.slower_shaft_hz(f) for f in pinion_hz if f > 0]
    if window_s <= 0 or not slow:
        return
    need = minimum_window(min(slow))
    if window_s < need * (1 - 1e-9):
        raise ParameterError("window_s", window_s,
                             f"must be >= {need:.3f} s (10 turns of the slower shaft, at "
                             f"{min(slow):.2f} Hz in this recording), or 0 for automatic")


def _write_csv(path, results):
    with open(path, "w", newline="") as f:
        if not results:
            f.write("t_start,t_end,pinion_hz\n")
            return
        row0 = results[0].flat()
        w = csv.writer(f)
        w.writerow(["t_start", "t_end", "pinion_hz"] + list(row0))
        for r in results:
            w.writerow([f"{r.t_start:.6f}", f"{r.t_end:.6f}", f"{r.pinion_hz:.6f}"]
                       + [repr(v) for v in r.flat().values()])


def _plots(out, x, fs, t0, channel, pinion_hz, z1, results, conditions):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import spectrogram

    fm = z1 * pinion_hz
    nper = min(x.size, int(2 ** math.ceil(math.log2(max(fs * 12 / pinion_hz, 256)))))
    f, a = welch_amplitude_spectrum(x, fs, nper, 0.5, "hann")
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for k, ax in enumerate(axes, 1):
        sel = (f > k * fm - 8.5 * pinion_hz) & (f < k * fm + 8.5 * pinion_hz)
        ax.semilogy(f[sel], np.maximum(a[sel], 1e-7), lw=0.8)
        for n in range(-6, 7):
            ax.axvline(k * fm + n * pinion_hz, color="tab:red" if n else "k", lw=0.5,
                       alpha=0.35 if n else 0.6, ls="--" if n else "-")
        ax.set(title=f"{k} x f_m = {k * fm:.0f} Hz, sidebands every {pinion_hz:.2f} Hz",
               xlabel="frequency [Hz]", ylabel=f"{channel} amplitude [m/s^2]")
        ax.grid(alpha=0.3)
    fig.suptitle(f"Welch amplitude spectrum (Hann, {nper} samples) of the whole recording")
    fig.tight_layout()
    fig.savefig(out / "spectrum.png", dpi=110)
    plt.close(fig)

    fmax = min(fs / 2, 4.2 * fm)
    f2, t2, s2 = spectrogram(x, fs, window="hann", nperseg=min(4096, x.size),
                             noverlap=min(2048, x.size // 2), scaling="spectrum")
    sel = f2 <= fmax
    fig, ax = plt.subplots(figsize=(12, 4.5))
    im = ax.pcolormesh(t0 + t2, f2[sel], 10 * np.log10(np.maximum(s2[sel], 1e-14)),
                       shading="auto", cmap="viridis")
    fig.colorbar(im, ax=ax, label="power [dB re 1 (m/s^2)^2]")
    ax.set(title=f"spectrogram of {channel}", xlabel="simulated time [s]",
           ylabel="frequency [Hz]")
    fig.tight_layout()
    fig.savefig(out / "spectrogram.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(len(TREND_INDICATORS), 1, figsize=(11, 2.0 * len(TREND_INDICATORS)),
                             sharex=True)
    ch = ACC_CHANNELS.index(channel)
    t = np.array([0.5 * (r.t_start + r.t_end) for r in results])
    end = t[-1] + 1 if t.size else t0 + x.size / fs
    for ax, name in zip(axes, TREND_INDICATORS):
        v = [r.values[name][ch] if name in r.values else np.nan for r in results]
        ax.plot(t, v, ".-", lw=0.8)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        _shade(ax, conditions, fs, end)
    axes[0].set_title(f"indicators of {channel} per window; shading: ground-truth severity")
    axes[-1].set_xlabel("simulated time [s] (window centre)")
    fig.tight_layout()
    fig.savefig(out / "trends.png", dpi=110)
    plt.close(fig)


def _shade(ax, conditions, fs, end):
    if not conditions:
        return
    starts = [c["sample_index"] / c["sample_rate_hz"] for c in conditions]
    for i, c in enumerate(conditions):
        stop = starts[i + 1] if i + 1 < len(conditions) else end
        sev = c["severity"]
        ax.axvspan(starts[i], stop, color=(1.0, 1 - 0.6 * sev, 1 - 0.6 * sev), alpha=0.5, lw=0)
        if ax.get_subplotspec().is_first_row():
            model = FRICTION_MODELS[int(c["friction_model"])]
            ax.text(starts[i], 0.96, f" {sev:.0%} {model}", transform=ax.get_xaxis_transform(),
                    fontsize=8, va="top")
