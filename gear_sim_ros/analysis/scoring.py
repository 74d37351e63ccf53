"""Scoring a detector against the known fault onset (no rclpy).

The scoring protocol of ``gear-sim score`` (docs: scoring a detector), as
plain functions over windows. A window is ``[start, end)`` in samples; a case
has at most one onset (sample index, ``None`` for a healthy case).

* labels: a window is *faulty* when it starts at or after the onset, *healthy*
  when it ends at or before it (its last sample precedes the onset), and
  *straddling* otherwise; straddling windows are left out of ROC/AUC and
  count only for the delay;
* delay: from the end of the first window that lies wholly after the onset
  (the earliest moment an alarm on faulty data alone could be raised) to the
  end of the first alarming window that holds any sample at or after the
  onset. It is negative when a straddling window alarms;
* false alarms: alarm *events* (a rising edge of the alarm sequence) in the
  healthy windows, not alarming windows;
* NAB: Lavin and Ahmad, "Evaluating Real-time Anomaly Detection Algorithms -
  the Numenta Anomaly Benchmark", IEEE ICMLA 2015 (arXiv:1510.03336),
  implemented here from the published definition (the reference code's
  licence does not allow copying), with the adapted window described at
  :func:`nab_score`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import AnalysisError

FAULTY, HEALTHY, STRADDLING = 1, 0, -1


def window_labels(starts: np.ndarray, ends: np.ndarray, onset: int | None) -> np.ndarray:
    """FAULTY (1), HEALTHY (0) or STRADDLING (-1) per window ``[start, end)``."""
    starts = np.asarray(starts, dtype=np.int64)
    ends = np.asarray(ends, dtype=np.int64)
    if onset is None:
        return np.zeros(starts.size, dtype=np.int8)
    out = np.full(starts.size, STRADDLING, dtype=np.int8)
    out[starts >= onset] = FAULTY
    out[ends <= onset] = HEALTHY
    return out


def alarm_events(alarms: Sequence[bool] | np.ndarray) -> np.ndarray:
    """Indices where an alarm sequence rises (an alarm on the first window is an event)."""
    a = np.asarray(alarms, dtype=bool)
    if a.size == 0:
        return np.zeros(0, dtype=np.int64)
    rising = a & ~np.concatenate([[False], a[:-1]])
    return np.flatnonzero(rising)


def false_alarm_events(alarms: np.ndarray, labels: np.ndarray) -> int:
    """Alarm events within the healthy stretches of one case: each maximal run of
    consecutive healthy windows is a stretch, and an alarm already on at the
    start of a stretch is one event."""
    alarms = np.asarray(alarms, dtype=bool)
    healthy = np.asarray(labels) == HEALTHY
    events = 0
    i, n = 0, alarms.size
    while i < n:
        if not healthy[i]:
            i += 1
            continue
        j = i
        while j < n and healthy[j]:
            j += 1
        events += alarm_events(alarms[i:j]).size
        i = j
    return events


@dataclass(frozen=True)
class Delay:
    """Detection delay of one faulty case (None fields: not detected)."""

    earliest_end: int | None       # sample: end of the first window wholly after the onset
    detected_end: int | None       # sample: end of the first alarming window past the onset
    minimum_end: int | None        # sample: end of the first window holding a faulty sample

    def seconds(self, fs: float) -> float | None:
        """The delay in s at ``fs`` (None: not detected)."""
        if self.detected_end is None or self.earliest_end is None:
            return None
        return (self.detected_end - self.earliest_end) / fs

    def minimum_seconds(self, fs: float) -> float | None:
        """The smallest delay any detector can have on these windows."""
        if self.minimum_end is None or self.earliest_end is None:
            return None
        return (self.minimum_end - self.earliest_end) / fs


def detection_delay(starts: np.ndarray, ends: np.ndarray, alarms: np.ndarray,
                    onset: int) -> Delay:
    """The delay from the end of the first window wholly after ``onset`` to the end of the
    first window that alarms at or after it (windows ``starts`` to ``ends``, sample
    indices)."""
    starts = np.asarray(starts, dtype=np.int64)
    ends = np.asarray(ends, dtype=np.int64)
    alarms = np.asarray(alarms, dtype=bool)
    full = np.flatnonzero(starts >= onset)
    past = ends > onset                      # the window holds a sample at or after onset
    earliest = int(ends[full[0]]) if full.size else None
    cand = np.flatnonzero(past)
    minimum = int(ends[cand[0]]) if cand.size else None
    hit = np.flatnonzero(past & alarms)
    return Delay(earliest, int(ends[hit[0]]) if hit.size else None, minimum)


def auc(positive: np.ndarray, negative: np.ndarray) -> float:
    """Area under the ROC curve: P(score of a faulty window > a healthy one), ties
    counting one half (the Mann-Whitney statistic). NaN without both classes."""
    pos = np.asarray(positive, dtype=float)
    neg = np.asarray(negative, dtype=float)
    if pos.size == 0 or neg.size == 0:
        return float("nan")
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(neg))):
        raise AnalysisError("scores must be finite to compute an AUC")
    allv = np.concatenate([pos, neg])
    order = np.argsort(allv, kind="mergesort")
    ranks = np.empty(allv.size)
    sorted_v = allv[order]
    # average ranks over ties
    i = 0
    while i < allv.size:
        j = i
        while j + 1 < allv.size and sorted_v[j + 1] == sorted_v[i]:
            j += 1
        ranks[order[i:j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    r_pos = ranks[:pos.size].sum()
    return float((r_pos - pos.size * (pos.size + 1) / 2) / (pos.size * neg.size))


def auc_standard_error(a: float, n_pos: int, n_neg: int) -> float:
    """Hanley and McNeil (1982) standard error of an AUC estimate."""
    q1 = a / (2 - a)
    q2 = 2 * a * a / (1 + a)
    var = (a * (1 - a) + (n_pos - 1) * (q1 - a * a) + (n_neg - 1) * (q2 - a * a)) \
        / (n_pos * n_neg)
    return math.sqrt(max(var, 0.0))


def roc_curve(positive: np.ndarray, negative: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                      np.ndarray]:
    """(false-positive rate, true-positive rate, threshold) for ``score >= threshold``."""
    pos = np.asarray(positive, dtype=float)
    neg = np.asarray(negative, dtype=float)
    th = np.unique(np.concatenate([pos, neg]))[::-1]
    th = np.concatenate([[np.inf], th])
    tpr = np.array([(pos >= t).mean() if pos.size else np.nan for t in th])
    fpr = np.array([(neg >= t).mean() if neg.size else np.nan for t in th])
    return fpr, tpr, th


def poisson_interval(events: int, exposure: float, level: float = 0.95) -> tuple[float, float]:
    """Exact (Garwood) confidence interval of a rate from ``events`` over ``exposure``."""
    from scipy.stats import chi2
    if exposure <= 0:
        return (float("nan"), float("nan"))
    a = 1 - level
    lo = 0.0 if events == 0 else chi2.ppf(a / 2, 2 * events) / 2
    hi = chi2.ppf(1 - a / 2, 2 * events + 2) / 2
    return (float(lo / exposure), float(hi / exposure))


def calibrate_threshold(healthy_scores: np.ndarray, hop_s: float,
                        false_alarms_per_hour: float) -> float:
    """Threshold (alarm when ``score >= threshold``) from held-out healthy windows.

    The fraction of healthy windows at or above it is at most the target rate
    times the hop over an hour. Alarm events are never more than alarming
    windows, so the event rate on the same data is at most the target. When
    the held-out data are too short to resolve the target (fewer than
    1/fraction windows), the threshold lies just above the largest healthy
    score: no held-out window alarms.
    """
    s = np.sort(np.asarray(healthy_scores, dtype=float))
    if s.size == 0:
        raise AnalysisError("no healthy windows to calibrate a threshold on")
    if not np.all(np.isfinite(s)):
        raise AnalysisError("healthy scores must be finite to calibrate a threshold")
    allowed = int(math.floor(false_alarms_per_hour * hop_s / 3600.0 * s.size))
    above = s[-1] if allowed == 0 else s[s.size - allowed]
    if allowed == 0:
        return float(np.nextafter(above, np.inf))
    # the smallest threshold with at most `allowed` windows at or above it
    t = float(above)
    if allowed < s.size and s[s.size - allowed - 1] == t:
        t = float(np.nextafter(t, np.inf))
    return t


# --- NAB ---------------------------------------------------------------------------------
#: application profiles of NAB (Lavin and Ahmad 2015, Table 1): weights of a true
#: positive, a false positive and a false negative
NAB_PROFILES = {
    "standard": {"tp": 1.0, "fp": 0.11, "fn": 1.0},
    "reward_low_fp": {"tp": 1.0, "fp": 0.22, "fn": 1.0},
    "reward_low_fn": {"tp": 1.0, "fp": 0.11, "fn": 2.0},
}


def nab_sigmoid(y: float) -> float:
    """NAB's scaled sigmoid of the relative position ``y`` of a detection: -1 at the
    window's start, 0 at its end, > 0 after it (in window lengths). It is
    about +0.987 at the start, 0 at the end and tends to -1 long after."""
    return 2.0 / (1.0 + math.exp(5.0 * y)) - 1.0


def nab_raw(detections: Sequence[float], windows: Sequence[tuple[float, float]],
            profile: dict) -> float:
    """Raw NAB score of one case: detections (times) against anomaly windows
    ``[begin, end]`` (sorted, disjoint), with a profile's weights.

    * the first detection inside a window scores ``tp * sigmoid(y)``; later
      ones in the same window count nothing;
    * a window without a detection costs ``fn``;
    * a detection outside every window is a false positive: after a window it
      scores ``fp * sigmoid(y)`` with y measured from that window's end (the
      penalty grows with the distance, up to ``fp``); with no window before it,
      ``-fp``.
    """
    score = 0.0
    windows = sorted(windows)
    hit = [False] * len(windows)
    for t in sorted(detections):
        inside = [k for k, (a, b) in enumerate(windows) if a <= t <= b]
        if inside:
            k = inside[0]
            if not hit[k]:
                a, b = windows[k]
                y = (t - b) / (b - a) if b > a else 0.0
                score += profile["tp"] * nab_sigmoid(y)
                hit[k] = True
            continue
        before = [k for k, (a, b) in enumerate(windows) if b < t]
        if before:
            a, b = windows[before[-1]]
            y = (t - b) / (b - a) if b > a else 1e9
            score += profile["fp"] * nab_sigmoid(y)      # sigmoid < 0 after the window
        else:
            score -= profile["fp"]
    score -= profile["fn"] * hit.count(False)
    return score


def nab_score(cases: Sequence[tuple[Sequence[float], Sequence[tuple[float, float]]]],
              profile: str = "standard") -> float:
    """Normalised NAB score over cases (detections, windows): 100 for the perfect
    detector (one detection at the start of every window), 0 for the null one
    (no detection).

    Adapted window (declared by the harness): it starts at the onset (the onset
    is known to the sample; NAB centres its windows on a labelled point) and
    lasts the declared length; NAB's default of 10 % of the data is shorter
    than one analysis window here.
    """
    if profile not in NAB_PROFILES:
        raise AnalysisError(f"NAB profile {profile!r} is not allowed: one of "
                            + ", ".join(NAB_PROFILES))
    w = NAB_PROFILES[profile]
    raw = sum(nab_raw(d, win, w) for d, win in cases)
    null = sum(nab_raw([], win, w) for _d, win in cases)
    perfect = sum(nab_raw([a for a, _b in win], win, w) for _d, win in cases)
    if perfect == null:
        return float("nan")
    return 100.0 * (raw - null) / (perfect - null)
