"""Offline analysis of a recording: indicators, spectra, trends (no rclpy, no ROS graph).

Reads the vibration and condition topics of an MCAP file, runs the same
:class:`~gear_sim_ros.analysis.monitor.WindowedMonitor` as the diagnostics
node (same windows, same values), and writes

* ``indicators.csv``   one row per window: its times, shaft rate, speed variation
  and ``nonstationary`` flag (see :mod:`~gear_sim_ros.analysis.monitor`), every
  channel and indicator;
* ``spectrum.png``     Welch amplitude spectrum of a channel around the first
  three mesh harmonics (sidebands marked);
* ``spectrogram.png``  the channel's spectrogram up to 4 mesh harmonics;
* ``trends.png``       indicator trends over time with the ground-truth
  condition (severity, friction model) shaded;
* ``summary.json``     what was read and found.

A recording may have gaps (blocks lost): every time axis is the stream's
(from the block stamps), no window and no spectrum segment spans a gap, the
spectrogram is blank and the trend lines broken across one, and the summary
lists the gaps and the contiguous segments.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ..analysis.indicators import GearSpec, minimum_window
from ..analysis.monitor import ACC_CHANNELS, WindowedMonitor, WindowResult
from ..analysis.spectrum import welch_amplitude_spectrum
from ..errors import ParameterError
from ..parameters import DIAGNOSTICS_BY_NAME
from ..physics.friction import FRICTION_MODELS
from ..recording.errors import RecordingError
from ..recording.reader import iter_messages, made_by, topics
from ..table import FORMAT_VERSION, read_columns, stamp_to_ns

if TYPE_CHECKING:
    from matplotlib.axes import Axes

TREND_INDICATORS = ("ser_1", "si_1", "fm4", "na4", "kurtosis", "rms")


def find_topic(available: Iterable[str], suffix: str) -> str | None:
    hits = [t for t in available if t.rstrip("/").endswith(suffix)]
    return hits[0] if hits else None


def analyze_recording(path: str | os.PathLike[str], out_dir: str | os.PathLike[str],
                      channel: str = "pinion_y", window_s: float = 1.0, hop_s: float = 0.5,
                      teeth: tuple[int, int] | None = None,
                      progress: Callable[[str], object] | None = None) -> dict:
    """``teeth`` (pinion, gear): default the recording's own (its condition topic
    carries them since 0.2), else the shipped parameters file's (a 0.1 recording).

    Every argument is checked before the recording is read through and before
    ``out_dir`` is created; errors are :class:`ParameterError` (named after the
    arguments) or :class:`RecordingError`."""
    say = progress or (lambda m: None)
    if channel not in ACC_CHANNELS:
        raise ParameterError("channel", channel, "one of " + ", ".join(ACC_CHANNELS))
    window_s, hop_s = check_window_and_hop(window_s, hop_s)
    available = topics(path)
    vib = find_topic(available, "gearbox/vibration")
    if vib is None:
        raise RecordingError(f"{path}: none of the expected topics (.../gearbox/vibration) is "
                             "in the recording; it has " + (", ".join(sorted(available))
                                                             or "no topics"))
    cond_topic = find_topic(available, "gearbox/condition")
    # the condition topic is a handful of messages: reading it first gives the
    # gears the recording comes from, and lets a window too short for its
    # slowest speed fail at once, not after the vibration has been read
    rows = [read_columns(m) for *_x, m in iter_messages(path, [cond_topic])] \
        if cond_topic else []
    teeth_source = "argument"
    old_note = None
    writer = made_by(path)
    # the stream's format: its condition rows say since 0.3; 0.2 carried the teeth
    # without saying; 0.1 neither
    fmt = int(rows[0]["format_version"][0]) if rows and "format_version" in rows[0] else \
        (2 if rows and "teeth_pinion" in rows[0] else 1)
    if fmt > FORMAT_VERSION:
        raise RecordingError(f"{path}: made by {writer} in stream format {fmt}; this "
                             f"gear_sim_ros reads formats 1 to {FORMAT_VERSION}: upgrade it")
    if teeth is None:
        own = [r for r in rows if "teeth_pinion" in r]
        if own:
            teeth = (int(own[0]["teeth_pinion"][0]), int(own[0]["teeth_gear"][0]))
            teeth_source = "recording"
        else:
            from ..config import read_parameters
            geo = read_parameters(None)[0]["geometry"]
            teeth = (int(geo["teeth_pinion"]), int(geo["teeth_gear"]))
            teeth_source = ("shipped parameters file: the recording (stream format 1, "
                            "gear_sim_ros 0.1) does not carry its tooth counts")
            old_note = (f"{path}: made by gear_sim_ros 0.1 (no tooth counts in its condition "
                        f"topic): reading the lines for the shipped gears {teeth[0]}/{teeth[1]}")
    units_topic = find_topic(available, "gearbox/units")
    units = {}
    if units_topic:
        for *_x, m in iter_messages(path, [units_topic]):
            units = json.loads(m.data).get("units", {})
    gear = GearSpec(*teeth)
    if rows and window_s > 0:
        check_window_for_speeds(window_s, gear, [float(r["speed_rpm"][0]) / 60.0
                                                 for r in rows])
    if old_note:
        say(old_note)       # after every check: an error stays one line
    wanted = [vib] + ([cond_topic] if cond_topic else [])
    monitor = WindowedMonitor(gear, None, window_s, hop_s)
    results, gaps, conditions = [], [], []
    # (first stamp ns, [channel arrays]): contiguous runs of blocks
    stretches: list[tuple[int, list[np.ndarray]]] = []
    n_blocks = 0
    for topic, _type, _log, _pub, msg in iter_messages(path, wanted):
        if topic == cond_topic:
            c = read_columns(msg)
            conditions.append({k: float(v[0]) for k, v in c.items()})
            monitor.set_condition(c)
            continue
        cols = read_columns(msg)
        stamp = stamp_to_ns(msg.header.stamp)
        try:
            ev = monitor.feed(stamp, cols)
        except ValueError as e:
            # a speed change the condition topic did not announce, stamps that
            # step back, no speed at all: the recording does not fit the options
            raise RecordingError(f"{path}: {e}") from None
        results += ev.results
        gaps += ev.gaps
        # the monitor's gap decision, so stretches and windows split at the same blocks
        if not stretches or ev.gaps:
            stretches.append((stamp, []))
        stretches[-1][1].append(cols[channel])
        n_blocks += 1
        if n_blocks % 2000 == 0:
            say(f"{n_blocks} blocks read, {len(results)} windows")
    if n_blocks == 0:
        raise RecordingError(f"{path}: the topic {vib} holds no messages")
    fs = monitor.sample_rate
    if fs is None:
        raise RecordingError(f"{path}: one block and no condition topic: the sample rate is "
                             "unknown")
    runs = [(t0 / 1e9, np.concatenate(blocks).astype(float)) for t0, blocks in stretches]
    # stamps are integer ns: rounding there drops float noise (1.2000000000000002)
    segments = [{"t_start_s": round(t0, 9), "t_end_s": round(t0 + x.size / fs, 9),
                 "samples": int(x.size), "blocks": len(b)}
                for (t0, x), (_s, b) in zip(runs, stretches)]
    gap_rows = [{"t_start_s": a["t_end_s"], "t_end_s": b["t_start_s"], "missing_samples": int(n)}
                for a, b, (_stamp, n) in zip(segments, segments[1:], gaps)]
    shaft_hz = results[-1].shaft_hz if results else (monitor.shaft_hz or 25.0)
    n_present = sum(sg["samples"] for sg in segments)
    missing = sum(g["missing_samples"] for g in gap_rows)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    say(f"{n_blocks} blocks, {len(results)} windows, {len(gaps)} gap(s) ({missing} samples "
        "missing); writing plots")
    _write_csv(out / "indicators.csv", results)
    plotted = _plots(out, runs, fs, channel, shaft_hz, teeth[0], results, conditions,
                     gap_rows, hop_s)
    for note in (plotted["spectrum"].get("note"), plotted["spectrogram"].get("note")):
        if note:
            say(note)
    summary = {"file": str(path), "vibration_topic": vib, "condition_topic": cond_topic,
               "channel": channel, "sample_rate_hz": fs, "blocks": n_blocks,
               "made_by": writer, "format_version": fmt,
               "teeth_pinion": teeth[0], "teeth_gear": teeth[1], "teeth_from": teeth_source,
               "units": units,
               "samples": n_present, "missing_samples": missing,
               "t_start_s": segments[0]["t_start_s"], "t_end_s": segments[-1]["t_end_s"],
               "window_s": window_s, "hop_s": hop_s, "windows": len(results),
               "gaps": gap_rows, "segments": segments, **plotted,
               "conditions": [_finite_or_none(c) for c in conditions],
               "files": ["indicators.csv", "spectrum.png", "spectrogram.png", "trends.png"]}
    with open(out / "summary.json", "w") as f:
        json.dump(summary, f, indent=1, allow_nan=False)
    return summary


def _finite_or_none(row: dict) -> dict:
    # JSON has no NaN (coulomb_mu is NaN for the other models): null instead
    return {k: v if math.isfinite(v) else None for k, v in row.items()}


def contiguous_welch(runs: Sequence[np.ndarray], fs: float, nperseg: int, overlap: float = 0.5,
                     win: str = "hann"
                     ) -> tuple[np.ndarray | None, np.ndarray | None, int, list[int]]:
    """Welch amplitude spectrum of a stream with gaps: every segment lies within
    one contiguous run (across a splice the signal jumps, and the jump spreads
    over the whole spectrum). Powers are averaged over all segments of all runs
    long enough. Returns ``(freqs, amplitudes, segments averaged, indices of the
    runs used)``; freqs and amplitudes None when no run holds ``nperseg``."""
    hop = max(1, int(round(nperseg * (1 - overlap))))
    power, count, used, freqs = None, 0, [], None
    for i, x in enumerate(runs):
        if x.size < nperseg:
            continue
        freqs, a = welch_amplitude_spectrum(x, fs, nperseg, overlap, win)
        k = len(range(0, x.size - nperseg + 1, hop))
        power = k * a ** 2 if power is None else power + k * a ** 2
        count += k
        used.append(i)
    if not count:
        return None, None, 0, []
    assert power is not None            # count > 0: a run was used
    return freqs, np.sqrt(power / count), count, used


def trend_breaks(results: Sequence[WindowResult], hop_s: float, fs: float,
                 gaps: Iterable[Mapping[str, float]]) -> list:
    """Indices ``i`` of the windows that do not follow window ``i - 1`` by one
    hop (a gap restarted the windows, or the automatic window changed): a
    trend line must not join them."""
    hop = max(1, int(round(hop_s * fs))) / fs
    resumed = [g["t_end_s"] for g in gaps]
    out = []
    for i in range(1, len(results)):
        a, b = results[i - 1].t_start_s, results[i].t_start_s
        if abs(b - a - hop) > 0.5 / fs or any(a < t <= b + 0.5 / fs for t in resumed):
            out.append(i)
    return out


def check_window_and_hop(window_s: Any, hop_s: Any) -> tuple[float, float]:
    """``(window_s, hop_s)`` as floats, or ParameterError; the minimum window
    needs the shaft speed (:func:`check_window_for_speeds`)."""
    window, hop = DIAGNOSTICS_BY_NAME["window_s"], DIAGNOSTICS_BY_NAME["hop_s"]
    try:
        w = float(window_s)
    except (TypeError, ValueError):
        w = math.nan
    if not (math.isfinite(w) and 0 <= w <= cast(float, window.high)):
        raise ParameterError("window_s", window_s, f"a length in s is needed: > 0 (at least "
                             f"10 turns of the slower shaft) and <= {window.high:g}, or 0 "
                             "for automatic")
    return w, hop.check(hop_s)


def check_window_for_speeds(window_s: float, gear: GearSpec, shaft_hz: Iterable[float]) -> None:
    """ParameterError unless ``window_s`` (> 0) resolves the sidebands at every
    pinion speed given (Hz; 0 or negative are ignored)."""
    slow = [gear.slower_shaft_hz(f) for f in shaft_hz if f > 0]
    if window_s <= 0 or not slow:
        return
    need = minimum_window(min(slow))
    if window_s < need * (1 - 1e-9):
        raise ParameterError("window_s", window_s,
                             f"must be >= {need:.3f} s (10 turns of the slower shaft, at "
                             f"{min(slow):.2f} Hz in this recording), or 0 for automatic")


def _write_csv(path: Path, results: Sequence[WindowResult]) -> None:
    with open(path, "w", newline="") as f:
        head = ["t_start_s", "t_end_s", "shaft_hz", "speed_variation", "nonstationary"]
        if not results:
            f.write(",".join(head) + "\n")
            return
        row0 = results[0].flat()
        w = csv.writer(f)
        w.writerow(head + list(row0))
        for r in results:
            w.writerow([f"{r.t_start_s:.6f}", f"{r.t_end_s:.6f}", f"{r.shaft_hz:.6f}",
                        repr(r.speed_variation), int(r.nonstationary)]
                       + [repr(v) for v in r.flat().values()])


#: unit of each trend: si is a mean sideband amplitude; ser, FM4, NA4 and
#: kurtosis are ratios of like quantities
TREND_UNITS = {"ser_1": "-", "si_1": "m/s^2", "fm4": "-", "na4": "-", "kurtosis": "-",
               "rms": "m/s^2"}


def _plots(out: Path, runs: Sequence[tuple[float, np.ndarray]], fs: float, channel: str,
           shaft_hz: float, z1: int, results: Sequence[WindowResult],
           conditions: Sequence[Mapping[str, float]], gaps: Sequence[Mapping[str, float]],
           hop_s: float) -> dict:
    """Writes the three figures; returns what the spectrum and spectrogram were
    computed from (for the summary)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize
    from scipy.signal import spectrogram

    t_first, t_last = runs[0][0], runs[-1][0] + runs[-1][1].size / fs
    fm = z1 * shaft_hz
    nper = int(2 ** math.ceil(math.log2(max(fs * 12 / shaft_hz, 256))))
    f, a, n_avg, used = contiguous_welch([x for _t, x in runs], fs, nper, 0.5, "hann")
    spec: dict[str, Any] = {"nperseg": nper, "resolution_hz": fs / nper,
                            "welch_segments_averaged": n_avg, "segments_used": used}
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    if f is None:
        longest = max(x.size for _t, x in runs)
        spec["note"] = (f"no spectrum: no contiguous stretch holds the {nper} samples "
                        f"({nper / fs:.3f} s) that resolve the sidebands; the longest holds "
                        f"{longest} ({longest / fs:.3f} s)")
    for k, ax in enumerate(axes, 1):
        if f is not None:
            assert a is not None            # amplitudes come with the freqs
            sel = (f > k * fm - 8.5 * shaft_hz) & (f < k * fm + 8.5 * shaft_hz)
            ax.semilogy(f[sel], np.maximum(a[sel], 1e-7), lw=0.8)
        else:
            ax.set_xlim(k * fm - 8.5 * shaft_hz, k * fm + 8.5 * shaft_hz)
        for n in range(-6, 7):
            ax.axvline(k * fm + n * shaft_hz, color="tab:red" if n else "k", lw=0.5,
                       alpha=0.35 if n else 0.6, ls="--" if n else "-")
        ax.set(title=f"{k} x f_m = {k * fm:.0f} Hz, sidebands every {shaft_hz:.2f} Hz",
               xlabel="frequency [Hz]", ylabel=f"{channel} amplitude [m/s^2]")
        ax.grid(alpha=0.3)
    if f is None:
        fig.text(0.5, 0.5, spec["note"], ha="center", va="center", wrap=True,
                 bbox={"facecolor": "white", "edgecolor": "tab:red"})
        fig.suptitle("Welch amplitude spectrum: not computed")
    else:
        within = (f"{len(used)} of the {len(runs)} contiguous stretches (no segment spans a "
                  "gap)" if len(runs) > 1 else "the whole recording")
        fig.suptitle(f"Welch amplitude spectrum (Hann, {nper} samples, {n_avg} segments) "
                     f"of {within}")
    fig.tight_layout()
    fig.savefig(out / "spectrum.png", dpi=110)
    plt.close(fig)

    fmax = min(fs / 2, 4.2 * fm)
    nsg = 4096
    tiles, tiled = [], []
    for i, (t0, x) in enumerate(runs):
        if x.size >= nsg:
            tiled.append(i)
            f2, t2, s2 = spectrogram(x, fs, window="hann", nperseg=nsg, noverlap=nsg // 2,
                                     scaling="spectrum")
            sel = f2 <= fmax
            tiles.append((t0 + t2, f2[sel], 10 * np.log10(np.maximum(s2[sel], 1e-14))))
    sgram = {"nperseg": nsg, "segments_used": tiled}
    if len(tiles) < len(runs):
        sgram["note"] = (f"spectrogram: {len(runs) - len(tiles)} contiguous stretch(es) "
                         f"shorter than {nsg} samples left blank")
    fig, ax = plt.subplots(figsize=(12, 4.5))
    if tiles:
        norm = Normalize(min(d.min() for *_x, d in tiles), max(d.max() for *_x, d in tiles))
        for tt, ff, db in tiles:
            im = ax.pcolormesh(tt, ff, db, shading="auto", cmap="viridis", norm=norm)
        fig.colorbar(im, ax=ax, label="power [dB re 1 (m/s^2)^2]")
    _mark_gaps(ax, gaps, label_y=0.97)
    ax.set(title=f"spectrogram of {channel}" + (f" (blank: {len(gaps)} gap(s))" if gaps else ""),
           xlabel="stream time [s]", ylabel="frequency [Hz]", xlim=(t_first, t_last),
           ylim=(0, fmax))
    fig.tight_layout()
    fig.savefig(out / "spectrogram.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(len(TREND_INDICATORS), 1, figsize=(11, 2.0 * len(TREND_INDICATORS)),
                             sharex=True)
    ch = ACC_CHANNELS.index(channel)
    breaks = set(trend_breaks(results, hop_s, fs, gaps))
    # a NaN between two windows that are not one hop apart breaks the line
    rows: list[WindowResult | None] = []
    for i, r in enumerate(results):
        if i in breaks:
            rows.append(None)
        rows.append(r)
    t = np.array([np.nan if r is None else 0.5 * (r.t_start_s + r.t_end_s) for r in rows])
    for ax, name in zip(axes, TREND_INDICATORS):
        v = [np.nan if r is None or name not in r.values else r.values[name][ch] for r in rows]
        ax.plot(t, v, ".-", lw=0.8)
        ax.set_ylabel(f"{name} [{TREND_UNITS[name]}]")
        ax.grid(alpha=0.3)
        # a steady indicator must look steady: no offset notation (1e-9 + 2.0988)
        # and at least +/- 1 % of its value on the axis, not a zoom into rounding
        ax.ticklabel_format(axis="y", useOffset=False)
        finite = np.asarray(v, dtype=float)[np.isfinite(np.asarray(v, dtype=float))]
        if finite.size:
            lo, hi = float(finite.min()), float(finite.max())
            half = max(hi - lo, 0.02 * max(abs(hi), abs(lo)), 1e-12) / 2
            mid = 0.5 * (lo + hi)
            ax.set_ylim(mid - 1.15 * half, mid + 1.15 * half)
        _shade(ax, conditions, fs, t_last)
        _mark_gaps(ax, gaps, label_y=0.5 if ax is axes[-1] else None)
    axes[0].set_title(f"indicators of {channel} per window; shading: ground-truth severity"
                      + ("; grey: gaps" if gaps else ""))
    axes[-1].set_xlabel("stream time [s] (window centre)")
    axes[-1].set_xlim(t_first, t_last)
    fig.tight_layout()
    fig.savefig(out / "trends.png", dpi=110)
    plt.close(fig)
    return {"spectrum": spec, "spectrogram": sgram}


def _mark_gaps(ax: Axes, gaps: Iterable[Mapping[str, float]], label_y: float | None = None) -> None:
    # a line as well as the span: a 10 ms gap is too narrow to see in a long recording
    for g in gaps:
        ax.axvspan(g["t_start_s"], g["t_end_s"], color="0.6", alpha=0.6, lw=0, zorder=3)
        ax.axvline(g["t_start_s"], color="0.35", lw=0.6, ls=":", zorder=3)
        if label_y is not None:
            ax.text(g["t_end_s"], label_y, f" gap {g['missing_samples']}",
                    transform=ax.get_xaxis_transform(), fontsize=7, va="top", color="0.3")


def _shade(ax: Axes, conditions: Sequence[Mapping[str, float]], fs: float, end: float) -> None:
    if not conditions:
        return
    starts = [c["sample_index"] / c["sample_rate_hz"] for c in conditions]
    for i, c in enumerate(conditions):
        stop = starts[i + 1] if i + 1 < len(conditions) else end
        sev = c["severity"]
        ax.axvspan(starts[i], stop, color=(1.0, 1 - 0.6 * sev, 1 - 0.6 * sev), alpha=0.5, lw=0)
        subplot = ax.get_subplotspec()
        assert subplot is not None          # an Axes of plt.subplots
        if subplot.is_first_row():
            model = FRICTION_MODELS[int(c["friction_model"])]
            ax.text(starts[i], 0.96, f" {sev:.0%} {model}", transform=ax.get_xaxis_transform(),
                    fontsize=8, va="top")
