"""Offline analysis of a recording: indicators, spectra, gaps (no rclpy, no ROS graph).

Reads the vibration and condition topics of an MCAP file and runs the same
:class:`~gear_sim_ros.analysis.monitor.WindowedMonitor` as the diagnostics
node (same windows, same values); :func:`read_header`, :func:`read_recording`
and :func:`spectra` return records, from which
:func:`gear_sim_ros.apps.reports.analyze.analyze_recording` writes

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from .. import topics as T
from ..analysis.indicators import GearSpec, minimum_window
from ..analysis.monitor import ACC_CHANNELS, WindowedMonitor, WindowResult
from ..analysis.spectrum import welch_amplitude_spectrum
from ..errors import ParameterError
from ..parameters import DIAGNOSTICS_BY_NAME
from ..recording.errors import RecordingError
from ..recording.reader import iter_messages, made_by, topics
from ..table import read_columns, stamp_to_ns

#: the spectrogram's segment, samples
SPECTROGRAM_NPERSEG = 4096


@dataclass
class Header:
    """What a recording says about itself before its samples are read."""

    vibration_topic: str
    condition_topic: str | None
    conditions: list             # condition rows (read_columns of each message)
    made_by: str
    format_version: int
    teeth: tuple[int, int]
    teeth_from: str
    units: dict
    note: str | None = None      # said once every check has passed (an old recording)

    @property
    def channels(self) -> tuple[str, ...]:
        """The vibration channels the recording holds: the bodies' six, and the sensor
        chain's housing channels its units name (stream format 8 on; the tacho is not a
        vibration channel)."""
        cols = self.units.get(T.VIBRATION.name, {})
        return ACC_CHANNELS + tuple(c for c in cols if c.startswith("housing_"))


@dataclass
class Recording:
    """A recording read and windowed: the monitor's results, the contiguous stretches
    of the channel's samples (first stamp in s, samples) and what lies between them."""

    header: Header
    channel: str
    sample_rate: float
    results: list = field(default_factory=list)
    gaps: list = field(default_factory=list)           # (stamp ns, missing samples)
    runs: list = field(default_factory=list)           # (t0 s, samples)
    run_blocks: list = field(default_factory=list)     # blocks of each run
    conditions: list = field(default_factory=list)     # {column: value} per change
    blocks: int = 0
    monitor_shaft_hz: float | None = None   # the monitor's last rate (its condition's)

    @property
    def shaft_hz(self) -> float:
        """The shaft rate [Hz] the spectra are sized for: the last window's, else the
        monitor's (from the condition topic), else 25 Hz."""
        if self.results:
            return float(self.results[-1].shaft_hz)
        return self.monitor_shaft_hz or 25.0

    def segments(self) -> list[dict]:
        """The contiguous stretches: ``{t_start_s, t_end_s, samples, blocks}``."""
        fs = self.sample_rate
        # stamps are integer ns: rounding there drops float noise (1.2000000000000002)
        return [{"t_start_s": round(t0, 9), "t_end_s": round(t0 + x.size / fs, 9),
                 "samples": int(x.size), "blocks": n}
                for (t0, x), n in zip(self.runs, self.run_blocks, strict=True)]

    def gap_rows(self) -> list[dict]:
        """What lies between the stretches: ``{t_start_s, t_end_s, missing_samples}``."""
        seg = self.segments()
        # between consecutive stretches: one gap fewer than stretches
        return [{"t_start_s": a["t_end_s"], "t_end_s": b["t_start_s"], "missing_samples": int(n)}
                for a, b, (_s, n) in zip(seg, seg[1:], self.gaps, strict=False)]


def read_header(path: str | os.PathLike[str], teeth: tuple[int, int] | None) -> Header:
    """The recording's topics, condition rows, maker, format, gears and units (the
    condition topic is a handful of messages: read first, so that a bad window fails
    before the vibration is read)."""
    available = topics(path)
    vib = T.find(available, T.VIBRATION)
    if vib is None:
        raise RecordingError(f"{path}: none of the expected topics (.../{T.VIBRATION.name}) "
                             "is in the recording; it has " + (", ".join(sorted(available))
                                                               or "no topics"))
    cond_topic = T.find(available, T.CONDITION_TOPIC)
    rows = [read_columns(m) for *_x, m in iter_messages(path, [cond_topic])] \
        if cond_topic else []
    writer = made_by(path)
    # the stream's format: its condition rows say since 0.3; 0.2 carried the teeth
    # without saying; 0.1 neither
    fmt = int(rows[0]["format_version"][0]) if rows and "format_version" in rows[0] else \
        (2 if rows and "teeth_pinion" in rows[0] else 1)
    if fmt > T.FORMAT_VERSION:
        raise RecordingError(f"{path}: made by {writer} in stream format {fmt}; this "
                             f"gear_sim_ros reads formats 1 to {T.FORMAT_VERSION}: upgrade it")
    note, source = None, "argument"
    if teeth is None:
        own = [r for r in rows if "teeth_pinion" in r]
        if own:
            teeth, source = (int(own[0]["teeth_pinion"][0]), int(own[0]["teeth_gear"][0])), \
                "recording"
        else:
            from ..config import read_parameters
            geo = read_parameters(None)[0]["geometry"]
            teeth = (int(geo["teeth_pinion"]), int(geo["teeth_gear"]))
            source = ("shipped parameters file: the recording (stream format 1, "
                      "gear_sim_ros 0.1) does not carry its tooth counts")
            note = (f"{path}: made by gear_sim_ros 0.1 (no tooth counts in its condition "
                    f"topic): reading the lines for the shipped gears {teeth[0]}/{teeth[1]}")
    units_topic = T.find(available, T.UNITS)
    units: dict = {}
    if units_topic:
        for *_x, m in iter_messages(path, [units_topic]):
            units = json.loads(m.data).get("units", {})
    return Header(vib, cond_topic, rows, writer, fmt, teeth, source, units, note)


def read_recording(path: str | os.PathLike[str], header: Header, channel: str,
                   window_s: float, hop_s: float,
                   say: Callable[[str], object] = lambda m: None) -> Recording:
    """Every block of the recording through the windowed monitor (as the diagnostics
    node sees them), the channel's samples kept in contiguous stretches."""
    wanted = [header.vibration_topic] + ([header.condition_topic] if header.condition_topic
                                          else [])
    monitor = WindowedMonitor(GearSpec(*header.teeth), None, window_s, hop_s,
                              channels=header.channels)
    rec = Recording(header, channel, 0.0)
    stretches: list[tuple[int, list[np.ndarray]]] = []
    for topic, _type, _log, _pub, msg in iter_messages(path, wanted):
        if topic == header.condition_topic:
            c = read_columns(msg)
            rec.conditions.append({k: float(v[0]) for k, v in c.items()})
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
        rec.results += ev.results
        rec.gaps += ev.gaps
        # the monitor's gap decision, so stretches and windows split at the same blocks
        if not stretches or ev.gaps:
            stretches.append((stamp, []))
        stretches[-1][1].append(cols[channel])
        rec.blocks += 1
        if rec.blocks % 2000 == 0:
            say(f"{rec.blocks} blocks read, {len(rec.results)} windows")
    if rec.blocks == 0:
        raise RecordingError(f"{path}: the topic {header.vibration_topic} holds no messages")
    if monitor.sample_rate is None:
        raise RecordingError(f"{path}: one block and no condition topic: the sample rate is "
                             "unknown")
    rec.sample_rate = monitor.sample_rate
    rec.monitor_shaft_hz = monitor.shaft_hz
    rec.runs = [(t0 / 1e9, np.concatenate(b).astype(float)) for t0, b in stretches]
    rec.run_blocks = [len(b) for _t, b in stretches]
    return rec


@dataclass
class Spectra:
    """The channel's Welch spectrum (None when no stretch is long enough, said in
    ``note``) and its spectrogram, tile by contiguous stretch."""

    nperseg: int
    freqs: np.ndarray | None
    amplitudes: np.ndarray | None
    segments_averaged: int
    segments_used: list
    note: str | None
    tiles: list                  # (times s, freqs Hz, power dB) per stretch long enough
    tiled: list                  # indices of the stretches with a tile
    fmax: float

    def summary(self, runs: int, fs: float) -> dict:
        """The ``spectrum`` and ``spectrogram`` entries of ``summary.json``."""
        spec: dict[str, Any] = {"nperseg": self.nperseg, "resolution_hz": fs / self.nperseg,
                                "welch_segments_averaged": self.segments_averaged,
                                "segments_used": self.segments_used}
        if self.note:
            spec["note"] = self.note
        sgram: dict[str, Any] = {"nperseg": SPECTROGRAM_NPERSEG, "segments_used": self.tiled}
        if len(self.tiles) < runs:
            sgram["note"] = (f"spectrogram: {runs - len(self.tiles)} contiguous stretch(es) "
                             f"shorter than {SPECTROGRAM_NPERSEG} samples left blank")
        return {"spectrum": spec, "spectrogram": sgram}


def spectra(rec: Recording) -> Spectra:
    """Welch over the stretches long enough (12 shaft turns a segment, so the sidebands
    resolve) and a spectrogram of each stretch up to 4.2 mesh harmonics."""
    from scipy.signal import spectrogram
    fs, shaft_hz = rec.sample_rate, rec.shaft_hz
    fm = rec.header.teeth[0] * shaft_hz
    nper = int(2 ** math.ceil(math.log2(max(fs * 12 / shaft_hz, 256))))
    f, a, n_avg, used = contiguous_welch([x for _t, x in rec.runs], fs, nper, 0.5, "hann")
    note = None
    if f is None:
        longest = max(x.size for _t, x in rec.runs)
        note = (f"no spectrum: no contiguous stretch holds the {nper} samples "
                f"({nper / fs:.3f} s) that resolve the sidebands; the longest holds "
                f"{longest} ({longest / fs:.3f} s)")
    fmax, nsg = min(fs / 2, 4.2 * fm), SPECTROGRAM_NPERSEG
    tiles, tiled = [], []
    for i, (t0, x) in enumerate(rec.runs):
        if x.size >= nsg:
            tiled.append(i)
            f2, t2, s2 = spectrogram(x, fs, window="hann", nperseg=nsg, noverlap=nsg // 2,
                                     scaling="spectrum")
            sel = f2 <= fmax
            tiles.append((t0 + t2, f2[sel], 10 * np.log10(np.maximum(s2[sel], 1e-14))))
    return Spectra(nper, f, a, n_avg, used, note, tiles, tiled, fmax)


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


def write_csv(path: Path, results: Sequence[WindowResult]) -> None:
    """``indicators.csv``: a row per window, its times, rate, flags and every value."""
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
