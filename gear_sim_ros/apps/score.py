"""``gear-sim score``: a detector against the ground truth of a dataset (no rclpy).

The protocol (README, "Scoring a detector"; every parameter is a
:class:`Protocol` field and a command-line option, printed at the top of
every report):

* **Windows**: each case is cut into windows of ``window_s`` every ``hop_s``
  (default: the diagnostics node's), from sample 0; a detector sees each window
  once, in order. Labels, delay and false alarms follow
  :mod:`gear_sim_ros.analysis.scoring`.
* **Onset**: the first scheduled change of a case (its manifest's
  ``onset_sample``); a case broken from its first sample is faulty throughout;
  a case with no fault has no onset.
* **Splits**: the cases are split by their id (a hash of their spec row) into a
  calibration split (``calibration_fraction`` of them) and an evaluation split.
  Thresholds are calibrated on the *healthy windows of the calibration split
  only* for ``false_alarms_per_hour`` (never on faulty data); every metric is
  computed on the evaluation split.
* **Detectors**: the built-in indicators (``fm4``, ``ser_1``, ``na4``,
  ``kurtosis``, ``rms`` on ``channel``) as baselines, and user detectors named
  ``module:function`` (``f(window, fs, start) -> score | alarm | (score, alarm)
  | {"score": .., "alarm": ..}``) or ``module:Class`` (an instance per case,
  ``reset(info)`` then ``update(window, fs, start)`` per window, so state is
  allowed). ``window`` is a dict of the channels plus ``pinion_angle`` and
  ``gear_angle`` (rad), ``start`` the window's first sample index; ``info`` holds
  what a monitoring system knows of its machine (:data:`INFO_KEYS`): the gears
  (``teeth_pinion``, ``teeth_gear``), ``sample_rate_hz``, the protocol's
  ``channel``, the ``channels`` a window holds, and the operating point set at
  the start of the case (``speed_rpm``, the drive's set point, and
  ``load_torque_nm``), never the case's file, its id, its fault, onset or
  severity. A detector
  that gives alarms is scored on its own alarms; one that gives only scores
  alarms when its score reaches the calibrated threshold.
* **NAB**: one window per faulty case, from the onset, ``nab_window_s`` long
  (NAB's default, 10 % of the data, is shorter than one analysis window here);
  detections are alarm onsets, at the end of their window.

Cases run on the engine of :mod:`.engine` (a local Dask cluster by default):
a user detector's module must be importable on every worker: installed, or on
``PYTHONPATH`` (the local cluster's workers inherit it; the command adds the
current folder to it).
"""

from __future__ import annotations

import csv
import hashlib
import importlib
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from ..analysis.indicators import GearSpec, IndicatorEngine
from ..analysis.kernels import shaft_rate_hz
from ..analysis.scoring import (
    FAULTY,
    HEALTHY,
    NAB_PROFILES,
    alarm_events,
    auc,
    auc_standard_error,
    calibrate_threshold,
    detection_delay,
    false_alarm_events,
    nab_score,
    poisson_interval,
    roc_curve,
    window_labels,
)
from ..errors import GearSimError, ParameterError
from ..parameters import DETECTOR, DIAGNOSTICS_BY_NAME, ParamSpec
from ..table import ACC_COLUMNS

#: the built-in indicators offered as baselines (their names in IndicatorEngine)
BASELINES = ("fm4", "ser_1", "na4", "kurtosis", "rms")
#: what a detector's reset(info) receives: what a monitoring system knows of its machine
INFO_KEYS = ("teeth_pinion", "teeth_gear", "sample_rate_hz", "channel", "channels",
             "speed_rpm", "load_torque_nm")
#: the columns of every window a detector sees
WINDOW_CHANNELS = tuple(sorted(set(ACC_COLUMNS) | {"pinion_angle", "gear_angle"}))


class ScoreError(GearSimError):
    """A detector cannot be loaded or misbehaves; the message names it (and the case)."""


#: the protocol's numbers and their ranges (the windows: the example detector's table)
PROTOCOL_SPECS = (
    next(s for s in DETECTOR if s.name == "window_s"),
    next(s for s in DETECTOR if s.name == "hop_s"),
    ParamSpec("false_alarms_per_hour", float, "calibration target", 1e-6, 1e6),
    ParamSpec("calibration_fraction", float, "share of the cases held out", 0.05, 0.95),
    ParamSpec("nab_window_s", float, "NAB window from each onset, s", 0.01, 3600.0),
)


@dataclass(frozen=True)
class Protocol:
    window_s: float = float(cast(float, DIAGNOSTICS_BY_NAME["window_s"].default))
    hop_s: float = float(cast(float, DIAGNOSTICS_BY_NAME["hop_s"].default))
    channel: str = "pinion_y"
    false_alarms_per_hour: float = 1.0
    calibration_fraction: float = 0.5
    nab_window_s: float = 5.0

    def check(self) -> "Protocol":
        for spec in PROTOCOL_SPECS:
            spec.check(getattr(self, spec.name))
        if self.channel not in ACC_COLUMNS:
            raise ParameterError("channel", self.channel, "one of " + ", ".join(ACC_COLUMNS))
        return self

    def lines(self) -> list[str]:
        return [
            "Scoring protocol (gear-sim score; README, 'Scoring a detector'):",
            f"  windows: {self.window_s:g} s every {self.hop_s:g} s from sample 0; faulty "
            "when a window starts at or after the onset, healthy when it ends before; "
            "straddling windows count for the delay only",
            f"  thresholds: calibrated on the healthy windows of the calibration split "
            f"({self.calibration_fraction:.0%} of the cases with and of those without a "
            "fault, by the hash of their id) for "
            f"{self.false_alarms_per_hour:g} false alarm(s) per hour; metrics on the rest",
            "  delay: from the end of the first window wholly after the onset; false "
            "alarms: alarm onsets in healthy stretches",
            f"  NAB (Lavin and Ahmad 2015): one window per faulty case from its onset, "
            f"{self.nab_window_s:g} s long; profiles " + ", ".join(NAB_PROFILES),
        ]


# --- detectors ------------------------------------------------------------------------------
def load_detector(name: str) -> Callable[[], Any]:
    """A factory of per-case detector objects for ``module:attr`` (or a baseline)."""
    if name in BASELINES:
        return lambda: _Baseline(name)
    mod, sep, attr = name.partition(":")
    if not sep or not mod or not attr:
        raise ScoreError(f"detector {name!r}: expected module:function, module:Class, or a "
                         "baseline (" + ", ".join(BASELINES) + ")")
    try:
        obj = getattr(importlib.import_module(mod), attr)
    except ImportError as e:
        raise ScoreError(f"detector {name}: cannot import {mod} ({e}); it must be importable "
                         "here and on every worker (installed, or on PYTHONPATH)") from None
    except AttributeError:
        raise ScoreError(f"detector {name}: {mod} has no {attr}") from None
    if isinstance(obj, type):
        if not (callable(getattr(obj, "update", None)) and callable(getattr(obj, "reset", None))):
            raise ScoreError(f"detector {name}: a class needs reset(info) and "
                             "update(window, fs, start) methods")
        return obj
    if not callable(obj):
        raise ScoreError(f"detector {name}: {attr} is not callable")
    return lambda: _Function(obj)


class _Function:
    def __init__(self, fn: Callable[..., Any]) -> None:
        self.fn = fn

    def reset(self, info: dict) -> None:
        pass

    def update(self, window: dict, fs: float, start: int) -> Any:
        return self.fn(window, fs, start)


class _Baseline:
    """A built-in indicator on the protocol's channel, as a detector (scores only)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.engine: IndicatorEngine | None = None

    def reset(self, info: dict) -> None:
        self.engine = IndicatorEngine(GearSpec(info["teeth_pinion"], info["teeth_gear"]))
        self.channel = info["channel"]

    def update(self, window: dict, fs: float, start: int) -> Any:
        assert self.engine is not None
        angle = window["pinion_angle"]
        shaft_hz = shaft_rate_hz(angle, fs)
        v = self.engine.compute(window[self.channel][None, :], fs, shaft_hz, angle)
        return float(v[self.name][0])


def _as_score_alarm(out: Any, detector: str, case: str) -> tuple[float, bool | None]:
    """A detector's output as (score, alarm or None)."""
    score: Any = math.nan
    alarm: Any = None
    if isinstance(out, dict):
        score, alarm = out.get("score", math.nan), out.get("alarm")
        if "score" not in out and "alarm" not in out:
            raise ScoreError(f"{case}: detector {detector} returned a dict without 'score' "
                             "or 'alarm'")
    elif isinstance(out, tuple) and len(out) == 2:
        score, alarm = out
    elif isinstance(out, (bool, np.bool_)):
        alarm = bool(out)
    elif isinstance(out, (int, float, np.integer, np.floating)):
        score = float(out)
    else:
        raise ScoreError(f"{case}: detector {detector} returned {type(out).__name__}; "
                         "expected a score, an alarm, (score, alarm) or a dict")
    try:
        score = float(score)
    except (TypeError, ValueError):
        raise ScoreError(f"{case}: detector {detector} returned score {score!r}, not a "
                         "number") from None
    return score, None if alarm is None else bool(alarm)


# --- one case (runs on a worker) -----------------------------------------------------------
def windows_of(samples: int, fs: float, proto: Protocol) -> tuple[np.ndarray, np.ndarray]:
    n = int(round(proto.window_s * fs))
    hop = int(round(proto.hop_s * fs))
    starts = np.arange(0, max(samples - n + 1, 0), hop, dtype=np.int64)
    return starts, starts + n


def score_case(job: dict) -> dict:
    """Every detector over the windows of one case: scores and alarms per window."""
    from ..dataset import read_case_columns
    proto = Protocol(**job["protocol"])
    fs = float(job["sample_rate_hz"])
    cols = read_case_columns(job["path"], WINDOW_CHANNELS)
    n = cols["pinion_angle"].size
    starts, ends = windows_of(n, fs, proto)
    info = {k: job[k] for k in ("teeth_pinion", "teeth_gear", "speed_rpm", "load_torque_nm")}
    info.update(channel=proto.channel, sample_rate_hz=fs, channels=list(WINDOW_CHANNELS))
    assert set(info) == set(INFO_KEYS)
    out: dict[str, Any] = {"starts": starts.tolist(), "ends": ends.tolist(), "detectors": {}}
    for name in job["detectors"]:
        det = load_detector(name)()
        try:
            det.reset(dict(info))
            scores, alarms = [], []
            for a, b in zip(starts, ends):
                w = {c: np.asarray(v[a:b], dtype=float) for c, v in cols.items()}
                s, al = _as_score_alarm(det.update(w, fs, int(a)), name, job["case_id"])
                scores.append(s)
                alarms.append(al)
        except ScoreError as e:
            out["detectors"][name] = {"error": str(e)}
            continue
        except Exception as e:      # a detector's own failure: reported, others go on
            text = str(e).strip().splitlines()
            out["detectors"][name] = {"error": f"{job['case_id']}: detector {name} raised "
                                      f"{type(e).__name__}: {text[0] if text else ''}"}
            continue
        has_alarm = [a is not None for a in alarms]
        if any(has_alarm) and not all(has_alarm):
            out["detectors"][name] = {"error": f"{job['case_id']}: detector {name} gave an "
                                      "alarm for some windows and not for others"}
            continue
        if all(has_alarm) and all(math.isnan(v) for v in scores):
            scores = [float(bool(v)) for v in alarms]   # an alarm-only detector: 0/1 scores
        out["detectors"][name] = {"scores": scores,
                                  "alarms": alarms if all(has_alarm) else None}
    return out


# --- the harness -----------------------------------------------------------------------------
def _hash_unit(case_id: str) -> float:
    return int(hashlib.sha256(case_id.encode()).hexdigest()[:12], 16) / float(1 << 48)


def splits(rows: Sequence[dict], fraction: float) -> dict[str, str]:
    """case id -> ``calibration`` or ``evaluation``: in each stratum (cases with a
    fault, cases without) the ``fraction`` of cases lowest in the hash of their id
    (stable across runs and machines), at least one case left for evaluation."""
    out: dict[str, str] = {}
    for faulty in (False, True):
        ids = sorted((r["case_id"] for r in rows if (case_onset(r) is not None) == faulty),
                     key=_hash_unit)
        k = min(int(round(fraction * len(ids))), max(len(ids) - 1, 0))
        out.update({cid: "calibration" if i < k else "evaluation" for i, cid in enumerate(ids)})
    return out


def case_onset(row: dict) -> int | None:
    if int(row.get("onset_sample", -1)) >= 0:
        return int(row["onset_sample"])
    return 0 if float(row.get("severity", 0.0)) > 0 else None


def fault_severity(row: dict) -> float:
    sev = row.get("onset_severities") or []
    return float(sev[0]) if len(sev) else float(row.get("severity", 0.0))


@dataclass
class CaseScore:
    row: dict
    split: str
    onset: int | None
    starts: np.ndarray
    ends: np.ndarray
    labels: np.ndarray
    result: dict = field(default_factory=dict)     # detector -> {scores, alarms} or {error}


def run_scoring(dataset_dir: str | os.PathLike, detectors: Sequence[str], out_dir: str,
                proto: Protocol = Protocol(), *, workers: int | None = None,
                scheduler: str | None = None,
                say: Callable[[str], object] = lambda m: None) -> dict:
    """Score ``detectors`` over a dataset; writes the report into ``out_dir``."""
    from ..dataset import load
    from .engine import Engine
    proto.check()
    if not detectors:
        raise ScoreError("no detector to score")
    for d in detectors:                      # unknown names fail before anything runs
        load_detector(d)
    # absolute: a worker of an existing cluster runs in another folder
    dataset_dir = Path(dataset_dir).absolute()
    ds = load(dataset_dir)
    rows = [r for r in ds.rows() if r["status"] == "ok"]
    if not rows:
        raise ScoreError(f"{dataset_dir}: no complete case to score")
    teeth = _teeth(ds, rows[0])
    jobs = []
    for r in rows:
        jobs.append({"path": str(dataset_dir / r["file"]), "case_id": r["case_id"],
                     "sample_rate_hz": r["sample_rate_hz"], "speed_rpm": r["speed_rpm"],
                     "load_torque_nm": r["load_torque_nm"],
                     "protocol": asdict(proto), "detectors": list(detectors), **teeth})
    for line in proto.lines():
        say(line)
    cwd = os.getcwd()
    if cwd not in os.environ.get("PYTHONPATH", "").split(os.pathsep):
        os.environ["PYTHONPATH"] = os.pathsep.join(
            p for p in (cwd, os.environ.get("PYTHONPATH", "")) if p)
    if cwd not in sys.path:
        sys.path.insert(0, cwd)
    split = splits(rows, proto.calibration_fraction)
    cases: list[CaseScore | None] = [None] * len(rows)
    with Engine(workers=workers, scheduler=scheduler) as engine:
        say(f"scoring {len(rows)} cases x {len(detectors)} detector(s) on "
            f"{engine.describe()}")
        done = 0
        for o in engine.map(score_case, jobs, keys=[j["case_id"] for j in jobs]):
            done += 1
            if not o.ok:
                raise ScoreError(f"{jobs[o.index]['case_id']}: {o.error}")
            r = rows[o.index]
            res: Any = o.result
            starts, ends = np.array(res["starts"]), np.array(res["ends"])
            onset = case_onset(r)
            cases[o.index] = CaseScore(r, split[r["case_id"]],
                                       onset, starts, ends, window_labels(starts, ends, onset),
                                       res["detectors"])
            say(f"[{done}/{len(rows)}] {r['case_id']}")
    report = _report([c for c in cases if c is not None], list(detectors), proto)
    _write(report, Path(out_dir), proto)
    return report


def _teeth(ds: Any, row: dict) -> dict:
    """The gears of the dataset's cases, from the first case's spec row (every case of a
    spec shares the parameters file)."""
    geo = ds.spec_row(int(row["case"]))["parameters"]["geometry"]
    return {"teeth_pinion": int(geo["teeth_pinion"]), "teeth_gear": int(geo["teeth_gear"])}


def _finite(x: float) -> float | None:
    return x if isinstance(x, (int, float)) and math.isfinite(x) else None


#: the splits of the AUC: by these case parameters (a continuous one in quantile bins)
SPLITS = ("severity", "friction_model", "speed_rpm", "sensor_noise_ms2")
CONTINUOUS = ("speed_rpm", "sensor_noise_ms2")
#: quantile bins of a continuous split (fewer distinct values: one group each)
BINS = 4


def bin_edges(values: Sequence[float | None], bins: int = BINS) -> list[float] | None:
    """Quantile bin edges of ``values`` (None when they take at most ``bins`` values,
    which are then grouped by value)."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if np.unique(v).size <= bins:
        return None
    return [float(e) for e in np.unique(np.quantile(v, np.linspace(0.0, 1.0, bins + 1)))]


def group_of(value: Any, edges: list[float] | None) -> str:
    """A case's group in a split: its value, or its bin ``[low, high)`` (the last one
    closed) between ``edges``."""
    if edges is None:
        return str(value)
    i = int(np.clip(np.searchsorted(edges, float(value), side="right") - 1, 0,
                    len(edges) - 2))
    close = "]" if i == len(edges) - 2 else ")"
    return f"[{edges[i]:.4g}, {edges[i + 1]:.4g}{close}"


def _report(cases: list[CaseScore], detectors: list[str], proto: Protocol) -> dict:
    fs = float(cases[0].row["sample_rate_hz"])
    hop_h = proto.hop_s / 3600.0
    det_reports, per_case_rows, errors = {}, [], []
    evaluated = [c.row for c in cases if c.split == "evaluation"]
    edges = {k: bin_edges([r.get(k) for r in evaluated]) for k in CONTINUOUS}
    for name in detectors:
        ok = [c for c in cases if "error" not in c.result.get(name, {"error": "missing"})]
        errors += [c.result[name]["error"] for c in cases if "error" in c.result.get(name, {})]
        calib = [c for c in ok if c.split == "calibration"]
        evalc = [c for c in ok if c.split == "evaluation"]
        uses_alarms = bool(ok) and ok[0].result[name]["alarms"] is not None
        threshold = None
        if not uses_alarms:
            healthy = np.concatenate([np.asarray(c.result[name]["scores"])[c.labels == HEALTHY]
                                      for c in calib] or [np.zeros(0)])
            healthy = healthy[np.isfinite(healthy)]
            if healthy.size == 0:
                errors.append(f"detector {name}: no healthy calibration window with a finite "
                              "score; not scored")
                continue
            threshold = calibrate_threshold(healthy, proto.hop_s, proto.false_alarms_per_hour)

        def alarms_of(c: CaseScore) -> np.ndarray:
            r = c.result[name]
            if r["alarms"] is not None:
                return np.asarray(r["alarms"], dtype=bool)
            s = np.asarray(r["scores"], dtype=float)
            return np.nan_to_num(s, nan=-np.inf) >= threshold
        pos, neg, delays, delays_rev, missed, fa_events, healthy_windows = [], [], [], [], 0, 0, 0
        nab_cases = []
        # faulty windows' scores of each value of each split (the negatives: all healthy)
        groups: dict[str, dict[str, list]] = {}
        for c in evalc:
            s = np.asarray(c.result[name]["scores"], dtype=float)
            al = alarms_of(c)
            fa = false_alarm_events(al, c.labels)
            fa_events += fa
            healthy_windows += int(np.sum(c.labels == HEALTHY))
            p_s, n_s = s[c.labels == FAULTY], s[c.labels == HEALTHY]
            pos.append(p_s)
            neg.append(n_s)
            row = {"case_id": c.row["case_id"], "detector": name, "split": c.split,
                   "severity": fault_severity(c.row), "friction_model": c.row.get("friction_model"),
                   "breakage_shape": c.row.get("breakage_shape"),
                   "speed_rpm": c.row.get("speed_rpm"),
                   "sensor_noise_ms2": c.row.get("sensor_noise_ms2"),
                   "onset_s": None if c.onset is None else c.onset / fs,
                   "false_alarm_events": fa, "healthy_windows": int(np.sum(c.labels == HEALTHY)),
                   "faulty_windows": int(np.sum(c.labels == FAULTY)),
                   "threshold": threshold, "detected": None, "delay_s": None,
                   "delay_revs": None, "minimum_delay_s": None}
            if c.onset is not None:
                d = detection_delay(c.starts, c.ends, al, c.onset)
                shaft_hz = float(c.row.get("speed_rpm", 1500.0)) / 60.0
                row["minimum_delay_s"] = d.minimum_seconds(fs)
                sec = d.seconds(fs)
                row["detected"] = sec is not None
                if sec is None:
                    missed += 1
                else:
                    delays.append(sec)
                    delays_rev.append(sec * shaft_hz)
                    row["delay_s"], row["delay_revs"] = sec, sec * shaft_hz
                # NAB: detections are alarm onsets at the end of their window
                det_t = [c.ends[i] / fs for i in alarm_events(al)]
                win = [(c.onset / fs, c.onset / fs + proto.nab_window_s)]
                nab_cases.append((det_t, win))
            else:
                det_t = [c.ends[i] / fs for i in alarm_events(al)]
                nab_cases.append((det_t, []))
            for key in SPLITS:
                g = groups.setdefault(key, {})
                if c.onset is None:
                    continue            # a healthy case's windows join every group's negatives
                g.setdefault(group_of(row[key], edges.get(key)), []).append(p_s)
            per_case_rows.append(row)
        all_pos = np.concatenate(pos) if pos else np.zeros(0)
        all_neg = np.concatenate(neg) if neg else np.zeros(0)
        a = auc(all_pos[np.isfinite(all_pos)], all_neg[np.isfinite(all_neg)]) \
            if not uses_alarms else auc(all_pos, all_neg)
        by: dict[str, dict] = {}
        roc_by_severity = {}
        for val, pl in sorted(groups.get("severity", {}).items()):
            pv = np.concatenate(pl) if pl else np.zeros(0)
            roc_by_severity[val] = _roc_points(pv, all_neg)
        for key, g in groups.items():
            by[key] = {}
            order = sorted(g, key=lambda v: float(v.strip("[").split(",")[0])
                           if edges.get(key) else v)
            for val in order:
                pl = g[val]
                pv = np.concatenate(pl) if pl else np.zeros(0)
                by[key][val] = _finite(auc(pv[np.isfinite(pv)], all_neg[np.isfinite(all_neg)]))
        hours = healthy_windows * hop_h
        lo, hi = poisson_interval(fa_events, hours)
        fa_curve: dict[str, list] = {"threshold": [], "per_hour": []}
        if not uses_alarms and hours > 0 and all_neg.size:
            finite_neg = all_neg[np.isfinite(all_neg)]
            for t in np.unique(np.quantile(finite_neg, np.linspace(0.5, 1.0, 26))):
                ev = sum(false_alarm_events(np.nan_to_num(np.asarray(c.result[name]["scores"],
                                                                    dtype=float),
                                                          nan=-np.inf) >= t, c.labels)
                         for c in evalc)
                fa_curve["threshold"].append(float(t))
                fa_curve["per_hour"].append(ev / hours)
        nab = {p: _finite(nab_score(nab_cases, p)) for p in NAB_PROFILES}
        det_reports[name] = {
            "kind": "alarms" if uses_alarms else "scores (threshold calibrated)",
            "threshold": threshold, "evaluation_cases": len(evalc),
            "calibration_cases": len(calib),
            "auc": _finite(a),
            "auc_standard_error": _finite(auc_standard_error(a, all_pos.size, all_neg.size))
            if math.isfinite(a) and all_pos.size and all_neg.size else None,
            "auc_by": by,
            "delay_median_s": _finite(float(np.median(delays))) if delays else None,
            "delay_p90_s": _finite(float(np.percentile(delays, 90))) if delays else None,
            "delay_median_revs": _finite(float(np.median(delays_rev))) if delays_rev else None,
            "missed": missed, "faulty_cases": sum(1 for c in evalc if c.onset is not None),
            "false_alarm_events": fa_events, "healthy_hours": hours,
            "false_alarms_per_hour": _finite(fa_events / hours) if hours > 0 else None,
            "false_alarms_per_hour_95ci": [_finite(lo), _finite(hi)],
            "nab": nab,
            "roc": _roc_points(all_pos, all_neg),
            "false_alarms_against_threshold": fa_curve,
            "roc_by_severity": roc_by_severity,
        }
    return {"protocol": asdict(proto), "protocol_text": proto.lines(),
            "detectors": det_reports, "cases": per_case_rows, "errors": errors,
            "sample_rate_hz": fs, "auc_by_bin_edges": {k: v for k, v in edges.items() if v}}


def _roc_points(pos: np.ndarray, neg: np.ndarray) -> dict:
    pos, neg = pos[np.isfinite(pos)], neg[np.isfinite(neg)]
    if not pos.size or not neg.size:
        return {"fpr": [], "tpr": []}
    fpr, tpr, _t = roc_curve(pos, neg)
    keep = np.unique(np.linspace(0, fpr.size - 1, min(fpr.size, 200)).astype(int))
    return {"fpr": fpr[keep].tolist(), "tpr": tpr[keep].tolist()}


def _write(report: dict, out: Path, proto: Protocol) -> None:
    out.mkdir(parents=True, exist_ok=True)
    rows = report["cases"]
    if rows:
        with open(out / "scores.csv", "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    with open(out / "summary.json", "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1, allow_nan=False, default=_json_default)
    (out / "summary.md").write_text(markdown(report), encoding="utf-8")
    _plots(report, out)


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return _finite(float(o))
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(type(o).__name__)


def _fmt(v: Any, spec: str = ".3f") -> str:
    return "-" if v is None else format(v, spec)


def markdown(report: dict) -> str:
    lines = ["# Detector scores", ""] + [f"    {t}" for t in report["protocol_text"]] + [""]
    det = report["detectors"]
    order = sorted(det, key=lambda n: -(det[n]["nab"]["standard"] or -1e9))
    lines += ["| rank | detector | AUC | delay median (s) | delay p90 (s) | missed | "
              "false alarms / h (95 % CI) | healthy h | NAB standard | NAB low FP | "
              "NAB low FN |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for i, n in enumerate(order, 1):
        d = det[n]
        ci = d["false_alarms_per_hour_95ci"]
        lines.append(
            f"| {i} | `{n}` | {_fmt(d['auc'])} | {_fmt(d['delay_median_s'], '.2f')} | "
            f"{_fmt(d['delay_p90_s'], '.2f')} | {d['missed']}/{d['faulty_cases']} | "
            f"{_fmt(d['false_alarms_per_hour'], '.1f')} ({_fmt(ci[0], '.1f')}-"
            f"{_fmt(ci[1], '.1f')}) | {d['healthy_hours']:.3f} | "
            f"{_fmt(d['nab']['standard'], '.1f')} | {_fmt(d['nab']['reward_low_fp'], '.1f')} | "
            f"{_fmt(d['nab']['reward_low_fn'], '.1f')} |")
    lines += _auc_by_lines(report, order)
    if report["errors"]:
        lines += ["", "Errors:"] + [f"- {e}" for e in report["errors"]]
    return "\n".join(lines) + "\n"


def _auc_by_lines(report: dict, order: list[str]) -> list[str]:
    """The AUC of each detector by split: a table per case parameter, its groups the
    parameter's values (or quantile bins, with their edges said)."""
    det = report["detectors"]
    lines: list[str] = []
    for key in SPLITS:
        groups = list(dict.fromkeys(g for n in order for g in det[n]["auc_by"].get(key, {})))
        if not groups:
            continue
        edges = report.get("auc_by_bin_edges", {}).get(key)
        how = (f"quantile bins, edges {', '.join(f'{e:.4g}' for e in edges)}" if edges
               else "by value")
        lines += ["", f"AUC by {key} ({how}; negatives: every healthy window):", "",
                  "| detector | " + " | ".join(groups) + " |",
                  "|---|" + "---|" * len(groups)]
        for n in order:
            by = det[n]["auc_by"].get(key, {})
            lines.append(f"| `{n}` | " + " | ".join(_fmt(by.get(g)) for g in groups) + " |")
    return lines


def _plots(report: dict, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    det = report["detectors"]
    if not det:
        return
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for n, d in det.items():
        axes[0].plot(d["roc"]["fpr"], d["roc"]["tpr"], label=f"{n} (AUC {_fmt(d['auc'], '.2f')})")
    axes[0].plot([0, 1], [0, 1], "k:", lw=0.8)
    axes[0].set(xlabel="false-positive rate (healthy windows)",
                ylabel="true-positive rate (faulty windows)", title="ROC, evaluation split")
    axes[0].legend(fontsize=8, loc="lower right")
    for n in det:
        pts = [(r["severity"], r["delay_s"]) for r in report["cases"]
               if r["detector"] == n and r["delay_s"] is not None]
        if pts:
            x, y = zip(*pts)
            axes[1].plot(x, y, "o", ms=4, alpha=0.7, label=n)
    axes[1].set(xlabel="severity after the onset", ylabel="detection delay, s",
                title="delay from the first window wholly after the onset")
    axes[1].axhline(0, color="k", lw=0.6)
    if axes[1].get_legend_handles_labels()[0]:
        axes[1].legend(fontsize=8)
    for n, d in det.items():
        c = d["false_alarms_against_threshold"]
        if c["threshold"]:
            axes[2].semilogy(c["threshold"], np.maximum(c["per_hour"], 1e-3), ".-", label=n)
            if d["threshold"] is not None:
                axes[2].axvline(d["threshold"], lw=0.6, ls="--", color="k")
    axes[2].set(xlabel="threshold (score units of each detector)",
                ylabel="false-alarm events per hour (evaluation)",
                title="false alarms against threshold (dashed: calibrated)")
    if axes[2].get_legend_handles_labels()[0]:
        axes[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "scores.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(1, len(det), figsize=(3.6 * len(det), 3.6), squeeze=False)
    for ax, (n, d) in zip(axes[0], det.items()):
        for sev, r in d["roc_by_severity"].items():
            auc_s = d["auc_by"]["severity"].get(sev)
            ax.plot(r["fpr"], r["tpr"], label=f"{float(sev):.0%} (AUC {_fmt(auc_s, '.2f')})")
        ax.plot([0, 1], [0, 1], "k:", lw=0.8)
        ax.set(title=n, xlabel="false-positive rate")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="lower right", title="severity", title_fontsize=7)
    axes[0][0].set_ylabel("true-positive rate")
    fig.tight_layout()
    fig.savefig(out / "roc_by_severity.png", dpi=110)
    plt.close(fig)
