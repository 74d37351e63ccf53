"""Diagnostics node: windowed-FFT gear indicators from the vibration stream.

Subscribes ``gearbox/vibration`` (table convention) and ``gearbox/condition``;
for every window (``window_s`` long, every ``hop_s``) publishes

* ``/diagnostics`` (REP 107): one DiagnosticStatus per channel, named
  ``"<node name>: <channel>"``, level from the thresholds, a one-line message
  and every indicator as a KeyValue; plus ``"<node name>: stream"``, which
  reports gaps and turns STALE when the stream stops;
* ``gearbox/indicators``: the same values typed, one-row table with columns
  ``t_start_s``, ``t_end_s`` (s), ``shaft_hz``, ``speed_variation`` (relative
  change of the shaft rate across the window), ``nonstationary`` (uint8: 1 when
  it exceeds :data:`~gear_sim_ros.analysis.monitor.NONSTATIONARY_FRACTION`) and
  ``<channel>.<indicator>``, stamped with the window's first sample.

The work is done by :class:`gear_sim_ros.analysis.monitor.WindowedMonitor`.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2

from .. import topics as T
from ..analysis.indicators import ENVELOPE_INDICATORS, GearSpec, IndicatorEngine, minimum_window
from ..analysis.monitor import ACC_CHANNELS, WindowedMonitor, WindowResult
from ..analysis.spectrum import WINDOWS
from ..config import read_parameters
from ..errors import ParameterError
from ..parameters import DIAGNOSTICS
from ..table import read_columns, stamp_to_ns
from .bus import LocalBus, TeePublisher
from .flow import FlowConsumer
from .messages import diagnostic_array, status, table_msg
from .params import declare
from .qos import qos_of
from .runner import announce, node_main

if TYPE_CHECKING:
    from rclpy.parameter import Parameter

#: parameters checked together, at start-up and at every live change
LIVE_CHECKED = ("window_s", "hop_s", "window", "n_harmonics", "n_sidebands", "threshold_names",
                "threshold_warn", "threshold_error")


class DiagnosticsNode(Node):
    def __init__(self, name: str = "gear_diagnostics", bus: LocalBus | None = None,
                 **kwargs: Any) -> None:
        """``bus``: the pipeline's LocalBus; the stream then comes from the
        simulator in this process directly (lossless), not from DDS."""
        super().__init__(name, **kwargs)
        defaults, _ = read_parameters(None)
        tacho = defaults["sensors"]["tacho"]
        own = {"teeth_pinion": int(defaults["geometry"]["teeth_pinion"]),
               "teeth_gear": int(defaults["geometry"]["teeth_gear"]),
               "speed_rpm": float(defaults["speed_rpm"]),
               "tacho_pulses_per_rev": int(tacho["pulses_per_rev"]),
               "tacho_shaft": str(tacho["shaft"])}
        declare(self, DIAGNOSTICS, own)

        g = lambda n: self.get_parameter(n).value  # noqa: E731
        self.gear = GearSpec(int(g("teeth_pinion")), int(g("teeth_gear")))
        self.channels = tuple(g("channels"))
        # the bodies' channels, or the sensor chain's housing channels (their names are
        # the simulator's parameters; a block without one is said in the log)
        unknown = [c for c in self.channels
                   if c not in ACC_CHANNELS and not c.startswith("housing_")]
        if unknown:
            raise ParameterError("channels", list(self.channels),
                                 "columns of the vibration stream: " + ", ".join(ACC_CHANNELS)
                                 + ", or the sensor chain's housing_* channels")
        self.shaft_hz = float(g("speed_rpm")) / 60.0
        self.tacho = (int(g("tacho_pulses_per_rev")), str(g("tacho_shaft"))) \
            if g("angle_source") == "tacho" else None
        # the same checks as a live change, before anything runs (one line, exit 2)
        reason = self._check({n: g(n) for n in LIVE_CHECKED})
        if reason:
            raise ParameterError.from_reason(reason)
        self.thresholds = self._thresholds(g("threshold_names"), g("threshold_warn"),
                                           g("threshold_error"))
        self.sample_rate: float | None = None
        self.monitor = self._make_monitor(g("window_s"), g("hop_s"), g("window"),
                                          g("n_harmonics"), g("n_sidebands"))
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)

        vib, cond = (self.resolve_topic_name(t.name) for t in (T.VIBRATION,
                                                               T.CONDITION_TOPIC))
        self.flow: FlowConsumer | None = None
        if bus is not None and bus.serves(self, vib):
            bus.subscribe(vib, lambda m, _pub, _data: self._on_block(m))
            bus.subscribe(cond, lambda m, _pub, _data: self._on_condition(m))
        else:
            self.create_subscription(PointCloud2, vib, self._on_block, qos_of(T.VIBRATION))
            self.create_subscription(PointCloud2, cond, self._on_condition,
                                     qos_of(T.CONDITION_TOPIC))
            # the simulator (or a replay) waits for this node instead of overrunning it
            self.flow = FlowConsumer(self, vib)
        self.pub_diag = TeePublisher(self, DiagnosticArray, T.DIAGNOSTICS.name,
                                     qos_of(T.DIAGNOSTICS), bus)
        self.pub_ind = TeePublisher(self, PointCloud2, T.INDICATORS.name, qos_of(T.INDICATORS),
                                    bus)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.last_data: float | None = None
        self.gap_count = 0
        self.missing_samples = 0
        self.blocks = 0
        self.windows = 0
        self.last_window_ms = float("nan")
        self.create_timer(1.0, self._stream_status, clock=self.steady)
        announce(self, f"analysing {', '.join(self.channels)} of {vib}"
                 + (" (handed over in this process)" if self.flow is None else "")
                 + f": {g('window_s'):g} s {g('window')} windows every {g('hop_s'):g} s"
                 + (f", the angle from the tacho ({self.tacho[0]} pulses per revolution of "
                    f"the {self.tacho[1]})" if self.tacho else "")
                 + "; indicators on gearbox/indicators and /diagnostics")

    def abandon(self) -> int:
        """Another node refused its input before anything ran: nothing to report."""
        return 2

    def close(self) -> int:
        """On shutdown: what was analysed (the counterpart of the recorder's line)."""
        print(f"diagnostics: {self.blocks} blocks, {self.windows} windows, {self.gap_count} "
              f"gap(s) ({self.missing_samples} samples missing)", file=sys.stderr)
        return 0

    # --- parameters -------------------------------------------------------------
    def _make_monitor(self, window_s: float, hop_s: float, win: str, n_h: int,
                      n_sb: int) -> WindowedMonitor:
        m = WindowedMonitor(self.gear, self.sample_rate, window_s, hop_s, self.channels, win,
                            n_h, n_sb, shaft_hz=self.shaft_hz, tacho=self.tacho,
                            envelope=bool(self.get_parameter("envelope").value))
        return m

    def _thresholds(self, names: Sequence[str], warn: Sequence[float],
                    error: Sequence[float]) -> dict[str, tuple[float, float]]:
        if not (len(names) == len(warn) == len(error)):
            raise ValueError(f"threshold_names ({len(names)}), threshold_warn ({len(warn)}) "
                             f"and threshold_error ({len(error)}) must have equal lengths")
        return {n: (float(w), float(e)) for n, w, e in zip(names, warn, error, strict=True)}

    def _check(self, cur: dict) -> str | None:
        """None if these values of LIVE_CHECKED work together, else why not."""
        if cur["window"] not in WINDOWS:
            return f"window = {cur['window']!r} is not allowed: one of {', '.join(WINDOWS)}"
        slow = self.gear.slower_shaft_hz(self.shaft_hz)
        need = minimum_window(slow)
        if 0 < cur["window_s"] < need or cur["window_s"] < 0:
            return (f"window_s = {cur['window_s']:g} is not allowed: too short to resolve "
                    f"sidebands at {slow:.2f} Hz, it needs at least {need:.3f} s (or 0: "
                    "automatic)")
        try:
            self._thresholds(cur["threshold_names"], cur["threshold_warn"],
                             cur["threshold_error"])
        except ValueError as e:
            return str(e)
        # the envelope indicators come when the stream gives the bearings' orders
        known = IndicatorEngine(self.gear, int(cur["n_harmonics"]),
                                int(cur["n_sidebands"])).names() + list(ENVELOPE_INDICATORS)
        unknown = [n for n in cur["threshold_names"] if n not in known]
        if unknown:
            return (f"threshold_names = {list(cur['threshold_names'])!r} is not allowed: "
                    f"{unknown[0]!r} is not an indicator; they are " + ", ".join(known))
        return None

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        cur = {n: self.get_parameter(n).value for n in LIVE_CHECKED}
        cur.update({p.name: p.value for p in params})
        reason = self._check(cur)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        g = lambda n: self.get_parameter(n).value  # noqa: E731
        names = {p.name for p in params}
        if names & {"threshold_names", "threshold_warn", "threshold_error"}:
            self.thresholds = self._thresholds(g("threshold_names"), g("threshold_warn"),
                                               g("threshold_error"))
        if names & {"window_s", "hop_s", "window", "n_harmonics", "n_sidebands"}:
            self.monitor = self._make_monitor(g("window_s"), g("hop_s"), g("window"),
                                              g("n_harmonics"), g("n_sidebands"))
            self.get_logger().info(f"analysis restarted: {sorted(names)} changed")
        if "speed_rpm" in names:
            self.shaft_hz = float(g("speed_rpm")) / 60.0
            self.monitor.shaft_hz = self.shaft_hz

    # --- data --------------------------------------------------------------------
    def _on_condition(self, msg: Any) -> None:
        self.monitor.set_condition(read_columns(msg))
        self.gear = self.monitor.gear          # the stream's own tooth counts
        assert self.monitor.shaft_hz is not None   # set_condition sets it
        self.shaft_hz = self.monitor.shaft_hz
        self.sample_rate = self.monitor.sample_rate

    def _on_block(self, msg: Any) -> None:
        self._handle_block(msg)
        if self.flow is not None:
            self.flow.processed(stamp_to_ns(msg.header.stamp))

    def _handle_block(self, msg: Any) -> None:
        self.last_data = time.monotonic()
        self.blocks += 1
        cols = read_columns(msg)
        missing = [c for c in self.channels if c not in cols]
        if missing:
            self.get_logger().error(f"vibration stream has no column {missing[0]!r}; "
                                    f"columns: {', '.join(cols)}", throttle_duration_sec=10.0)
            return
        t0 = time.perf_counter()
        try:
            ev = self.monitor.feed(stamp_to_ns(msg.header.stamp), cols)
        except ValueError as e:
            # e.g. the stream's speed makes the window too short: say so, and start
            # the window afresh rather than compute on a half-updated buffer
            self.get_logger().error(str(e), throttle_duration_sec=10.0)
            self.monitor.reset()
            return
        for stamp, n in ev.gaps:
            self.gap_count += 1
            self.missing_samples += n
            self.get_logger().warning(
                f"gap in the vibration stream at t = {stamp / 1e9:.4f} s: {n} samples missing;"
                " the window restarts after it")
        for r in ev.results:
            self.windows += 1
            self.publish_result(r, msg.header.frame_id)
        if ev.results:
            self.last_window_ms = (time.perf_counter() - t0) * 1e3 / len(ev.results)

    def level_of(self, values: dict, c: int) -> tuple[str, list]:
        level, hits = "OK", []
        for name, (warn, err) in self.thresholds.items():
            if name not in values:
                continue
            v = float(values[name][c])
            if v >= err:
                level = "ERROR"
                hits.append(f"{name} {v:.3g} >= {err:g}")
            elif v >= warn:
                level = "WARN" if level == "OK" else level
                hits.append(f"{name} {v:.3g} >= {warn:g}")
        return level, hits

    def publish_result(self, r: WindowResult, frame_id: str) -> None:
        row = {"t_start_s": np.array([r.t_start_s]), "t_end_s": np.array([r.t_end_s]),
               "shaft_hz": np.array([r.shaft_hz]),
               "speed_variation": np.array([r.speed_variation]),
               "nonstationary": np.array([r.nonstationary], np.uint8)}
        row.update({k: np.array([v]) for k, v in r.flat().items()})
        stamp = int(round(r.t_start_s * 1e9))
        self.pub_ind.publish(table_msg(row, stamp, frame_id))
        name = self.get_name()
        hw = self.get_parameter("hardware_id").value
        statuses = []
        for c, ch in enumerate(r.channels):
            level, hits = self.level_of(r.values, c)
            v = r.values
            summary = (f"SER1 {v['ser_1'][c]:.3g}, SI1 {v['si_1'][c]:.3g} m/s^2"
                       + (f", FM4 {v['fm4'][c]:.3g}" if "fm4" in v else "")
                       + f", RMS {v['rms'][c]:.3g} m/s^2"
                       + (f", BPFO/BPFI/BSF (pinion) {v['bpfo_pinion'][c]:.3g}/"
                          f"{v['bpfi_pinion'][c]:.3g}/{v['bsf_pinion'][c]:.3g}"
                          if "bpfo_pinion" in v else ""))
            if r.nonstationary:
                hits = hits + [f"non-stationary window: the speed varies "
                               f"{r.speed_variation:+.1%} across it"]
            msg = summary + (" - " + "; ".join(hits) if hits else "")
            values = {"t_start_s": r.t_start_s, "t_end_s": r.t_end_s, "shaft_hz": r.shaft_hz,
                      "speed_variation": r.speed_variation,
                      "nonstationary": r.nonstationary}
            values.update({k: float(arr[c]) for k, arr in v.items()})
            statuses.append(status(f"{name}: {ch}", hw, level, msg, values))
        self.pub_diag.publish(diagnostic_array(self, statuses))

    def _stream_status(self) -> None:
        name = self.get_name()
        hw = self.get_parameter("hardware_id").value
        timeout = self.get_parameter("stale_timeout_s").value
        idle = None if self.last_data is None else time.monotonic() - self.last_data
        values = {"blocks": self.blocks, "windows": self.windows, "gaps": self.gap_count,
                  "missing_samples": self.missing_samples,
                  "window_processing_ms": self.last_window_ms,
                  "sample_rate_hz": self.monitor.sample_rate or float("nan")}
        if idle is None or idle > timeout:
            level, text = "STALE", ("no vibration data yet" if idle is None else
                                    f"no vibration data for {idle:.1f} s")
        elif self.gap_count:
            level, text = "WARN", (f"{self.gap_count} gap(s) in the stream, "
                                   f"{self.missing_samples} samples missing")
        else:
            level, text = "OK", "receiving a contiguous stream"
        self.pub_diag.publish(diagnostic_array(
            self, [status(f"{name}: stream", hw, level, text, values)]))


def main(argv: Sequence[str] | None = None) -> int:
    return node_main("diagnostics", [DiagnosticsNode], argv)


if __name__ == "__main__":
    sys.exit(main())
