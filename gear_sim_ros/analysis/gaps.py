"""Contiguity of a sample stream from its stamps alone (no rclpy).

:class:`GapDetector` checks that consecutive blocks join; :class:`StreamAccount`
is the recorder's completeness bookkeeping on top of it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from .errors import AnalysisError

if TYPE_CHECKING:
    import numpy as np


class GapDetector:
    """Checks that blocks of a sample stream are contiguous, from stamps alone.

    Each block's first-sample stamp must equal the previous block's stamp plus
    its width over the sample rate (to within ``tolerance_ns``). The sample
    rate, when not given, is estimated from the first two blocks and then
    must stay consistent.
    """

    def __init__(self, sample_rate: float | None = None, tolerance_ns: int = 2) -> None:
        self.sample_rate = sample_rate
        self.tolerance_ns = tolerance_ns
        self._last: tuple[int, int] | None = None          # (stamp_ns, width)
        self.gaps = 0
        self.blocks = 0

    def check(self, stamp: int, width: int) -> int:
        """Register a block; returns the number of missing samples (0 when
        contiguous, negative for an overlap or a step back)."""
        missing = 0
        if self._last is not None:
            last_stamp, last_width = self._last
            if self.sample_rate is None:
                dt = stamp - last_stamp
                if dt <= 0:
                    raise AnalysisError("stamps do not increase; cannot estimate the rate")
                self.sample_rate = last_width * 1e9 / dt
            expected = last_stamp + last_width * 1e9 / self.sample_rate
            err = stamp - expected
            if abs(err) > self.tolerance_ns:
                missing = int(round(err * self.sample_rate / 1e9))
                self.gaps += 1
        self._last = (stamp, width)
        self.blocks += 1
        return missing


class StreamAccount:
    """What arrived of a sample stream: blocks, gaps, missing samples, and whether
    the end its producer announced was reached (the recorder's completeness check)."""

    def __init__(self) -> None:
        self.gaps = GapDetector()
        self.missing = 0
        self.blocks = 0
        self.first: int | None = None           # stamp of the first block, ns
        self.end_ns: int | None = None          # end (exclusive) of the last block, ns
        self.announced_end_ns: int | None = None

    def condition(self, cols: Mapping[str, np.ndarray]) -> None:
        """Take the sample rate from a condition row, if it is not known yet."""
        if self.gaps.sample_rate is None and "sample_rate_hz" in cols:
            self.gaps.sample_rate = float(cols["sample_rate_hz"][0])

    def block(self, stamp: int, width: int) -> None:
        """Count one block (its first sample's stamp [ns] and width), and any gap before it."""
        self.blocks += 1
        if self.first is None:
            self.first = stamp
        m = self.gaps.check(stamp, width)
        if m > 0:
            self.missing += m
        if self.gaps.sample_rate:
            self.end_ns = stamp + int(round(width * 1e9 / self.gaps.sample_rate))

    def end(self, cols: Mapping[str, np.ndarray]) -> None:
        """Take the producer's announced end (a ``gearbox/stream_end`` row)."""
        fs = float(cols["sample_rate_hz"][0])
        if self.gaps.sample_rate is None:
            self.gaps.sample_rate = fs
        self.announced_end_ns = int(round(float(cols["end_sample_index"][0]) * 1e9 / fs))

    @property
    def lost_tail(self) -> int:
        """Samples announced but not received after the last block."""
        if self.announced_end_ns is None or self.end_ns is None or not self.gaps.sample_rate:
            return 0
        return max(0, int(round((self.announced_end_ns - self.end_ns) * self.gaps.sample_rate
                                / 1e9)))

    @property
    def complete(self) -> bool:
        return self.gaps.gaps == 0 and self.lost_tail == 0

    def describe(self) -> str:
        """What arrived, in words (blocks, gaps, missing samples, a lost tail)."""
        text = (f"{self.blocks} blocks, {self.gaps.gaps} gap(s) ({self.missing} samples "
                "missing)")
        if self.lost_tail:
            text += f", {self.lost_tail} samples of the announced end missing"
        return text
