"""A detector as a ROS 2 node: ``gearbox/vibration`` in, ``gearbox/alarm`` out.

:class:`DetectorNode` does the ROS side of a live detector: it subscribes to the
vibration stream (and acknowledges blocks, so a replay or the simulator never
runs ahead of it: nothing is lost, see the docs, guarantees), cuts the stream
into windows of ``window_s`` every ``hop_s``, calls :meth:`DetectorNode.detect`
on each, and publishes one row per window on ``gearbox/alarm`` in the table
convention: ``t_start_s``, ``t_end_s`` (stream time of the window), ``score``
and ``alarm`` (0 or 1), stamped with the window's end. A user's detector
subclasses it and overrides ``detect(window, fs, start) -> (score, alarm)``;
``gear-sim detector`` runs the example below (the RMS of one channel against a
threshold). ``gear-sim score --live CMD`` starts such a process per case and
replays the case into it.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2

from .. import topics as T
from ..parameters import DETECTOR
from ..table import read_columns, stamp_to_ns
from .flow import FlowConsumer
from .messages import table_msg
from .params import declare
from .qos import qos_of
from .runner import announce, node_main


class DetectorNode(Node):
    """Windows of the vibration stream to :meth:`detect`, results to ``gearbox/alarm``."""

    def __init__(self, name: str = "gear_detector", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        declare(self, DETECTOR, {})
        g = lambda n: self.get_parameter(n).value  # noqa: E731
        self.window_s, self.hop_s = float(g("window_s")), float(g("hop_s"))
        self.channel = str(g("channel"))
        self.pub = self.create_publisher(PointCloud2, T.ALARM.name, qos_of(T.ALARM))
        self.create_subscription(PointCloud2, T.VIBRATION.name, self._on_block,
                                 qos_of(T.VIBRATION))
        self.flow = FlowConsumer(self, T.VIBRATION.name)
        self._buf: dict[str, list] = {}
        self._first: int | None = None  # stamp [ns] of the first buffered sample
        self._fs: float | None = None
        self._next: int | None = None   # sample index (from the stream's start) of the next window
        self._base = 0              # sample index of the first buffered sample
        announce(self, f"detector on {self.channel}: windows of {self.window_s:g} s every "
                 f"{self.hop_s:g} s -> {T.ALARM.name}")

    def detect(self, window: dict, fs: float, start: int) -> tuple[float, bool]:
        raise NotImplementedError

    def _on_block(self, msg: Any) -> None:
        cols = read_columns(msg)
        stamp = stamp_to_ns(msg.header.stamp)
        n = int(msg.width)
        if self._fs is None:
            if self._first is None:
                self._first = stamp
                self._pending_width = n
            else:
                self._fs = self._pending_width * 1e9 / (stamp - self._first)
        for k, v in cols.items():
            self._buf.setdefault(k, []).append(np.asarray(v, dtype=float))
        if self._fs is not None:
            self._windows()
        self.flow.processed(stamp)

    def _windows(self) -> None:
        fs = self._fs
        assert fs is not None and self._first is not None   # called once the rate is known
        first_index = int(round(self._first * fs / 1e9))
        nwin, hop = int(round(self.window_s * fs)), int(round(self.hop_s * fs))
        data = {k: np.concatenate(v) for k, v in self._buf.items()}
        self._buf = {k: [v] for k, v in data.items()}
        have = next(iter(data.values())).size
        if self._next is None:
            self._next = first_index
        while self._next + nwin <= first_index + self._base + have:
            a = self._next - first_index - self._base
            w = {k: v[a:a + nwin] for k, v in data.items()}
            score, alarm = self.detect(w, fs, self._next)
            t0 = self._next / fs
            row = {"t_start_s": np.array([t0]), "t_end_s": np.array([t0 + nwin / fs]),
                   "score": np.array([float(score)]), "alarm": np.array([1.0 if alarm else 0.0])}
            self.pub.publish(table_msg(row, int(round((self._next + nwin) * 1e9 / fs)),
                                       self.channel))
            self._next += hop
        # keep what later windows need
        drop = self._next - first_index - self._base
        if drop > 0:
            self._buf = {k: [v[0][drop:]] for k, v in self._buf.items()}
            self._base += drop


class RmsDetector(DetectorNode):
    """The example: the window's RMS of one channel; alarm at the threshold."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("gear_detector", **kwargs)
        self.threshold = float(self.get_parameter("threshold").value)

    def detect(self, window: dict, fs: float, start: int) -> tuple[float, bool]:
        x = window[self.channel]
        rms = float(math.sqrt(np.mean((x - x.mean()) ** 2)))
        return rms, rms >= self.threshold


def main(argv: Sequence[str] | None = None) -> int:
    return node_main("detector", [RmsDetector], argv)


if __name__ == "__main__":
    sys.exit(main())
