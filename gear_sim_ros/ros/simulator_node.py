"""Simulator node: the gear model in real time, publishing virtual accelerometers.

Topics (relative names, so ``-r __ns:=/rig1`` moves them):

* ``gearbox/vibration``   sensor_msgs/PointCloud2, table convention: one block
  of ``block_size`` samples, columns pinion_x..gear_z (float32 m/s^2),
  pinion_angle, gear_angle (float32 rad; tooth 0 of the pinion enters mesh at
  angle 0); ``header.stamp`` = simulated time of the first sample.
* ``gearbox/ground_truth`` same stamps, columns pinion_speed, gear_speed
  (rad/s), mesh_force (N), transmission_error (m), mesh_stiffness (N/m),
  friction_force (N) (when ``publish_ground_truth``).
* ``gearbox/condition``   one-row table of the operating condition, transient
  local (latched), published at start and at every change, stamped with the
  first sample it holds for.
* ``/clock``              rosgraph_msgs/Clock, simulated time after each block.
* ``/diagnostics``        REP 107, about 1 Hz: stream timing and condition (with the
  drive's set point ``setpoint_rpm`` and ``ramping`` during a speed ramp).

The node paces on the steady (wall) clock; the plain module
:class:`~gear_sim_ros.physics.stream.VibrationStream` does the work.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import String

from .. import __version__
from .. import topics as T
from ..config import NODE, Scenario, SimConfig, parse_parameters, read_parameters
from ..errors import GearSimError
from ..parameters import (
    CONDITION_KEYS,
    RPM,
    STREAM,
    check_value,
    condition_specs,
    fixed_specs,
    nested_set,
)
from ..physics.simulator import GearboxSimulator
from ..physics.stream import VibrationStream, gear_error_columns
from ..table import stamp_ns
from .bus import LocalBus, TeePublisher
from .flow import FlowProducer
from .help import START_GRACE_S, START_WAIT_MAX_S
from .messages import (
    FloatTable,
    condition_columns,
    diagnostic_array,
    status,
    table_msg,
    time_msg,
    units_msg,
)
from .params import declare, declare_model
from .qos import qos_of
from .runner import announce, node_main

if TYPE_CHECKING:
    from rclpy.parameter import Parameter

    from ..physics.model import Condition

#: shortest timer period at real time (a 512-sample block lasts 10 ms, so the
#: default stream goes out in bursts of 5 blocks, as DAQ drivers deliver theirs)
TICK_MIN_S = 0.05
#: wall time one timer callback may spend producing blocks before it lets the
#: executor serve the other callbacks (parameter services, diagnostics)
TICK_BUDGET_S = 0.05


class SimulatorNode(Node):
    """Thin shell: parameters <-> VibrationStream, blocks -> messages.

    ``bus``: the pipeline's :class:`~.bus.LocalBus`; every message is then also
    handed to the consumers in this process, synchronously (lossless).
    """

    def __init__(self, name: str = NODE, bus: LocalBus | None = None, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        cfg = self._declare_parameters()
        scenario_path = self.get_parameter("scenario_file").value
        # a bad scenario file is an error before anything is computed
        scenario = Scenario.load(scenario_path, cfg.condition) if scenario_path else None
        p = cfg.params
        self.get_logger().info(
            "gear pair: " + ("ideal gears (identical teeth, no runout)"
                             if p.gear_errors is None else
                             "the runout and deviations given (load sharing)"
                             if p.accuracy_grade == "ideal" else
                             f"accuracy grade {p.accuracy_grade}, gear_seed {p.gear_seed} "
                             "(tooth deviations and runout, load sharing)")
            + "; loading the compiled integrator (compiled once per install and mesh "
            "model: up to a minute on first use)")
        self.sim = GearboxSimulator(cfg.params, cfg.condition, seed=cfg.seed,
                                    fast_path=bool(self.get_parameter("fast_path").value),
                                    sensors=cfg.sensors)
        self._stream_columns()
        self.sim.warm_up()          # compiled now, not in the first block's timer callback
        self.stream = VibrationStream(self.sim, scenario.steps if scenario else ())
        self.fs = cfg.params.sample_rate
        self.frame_id = self.get_parameter("frame_id").value
        self.rtf = float(self.get_parameter("real_time_factor").value)
        self.block_size = int(self.get_parameter("block_size").value)
        self.publish_truth = bool(self.get_parameter("publish_ground_truth").value)
        self.duration_s = float(self.get_parameter("duration_s").value)
        self.wait_for = int(self.get_parameter("wait_for_subscribers").value)
        self._waiting_since = time.monotonic() if self.wait_for else None
        self._grace_until: float | None = None
        self._said_waiting = False
        self._started = False
        self.finished = False
        # settle (this also loads the compiled kernel now, not in the first tick)
        settle = float(self.get_parameter("settle_s").value)
        self.sim.advance(int(round(settle * self.fs)))
        self._first_index = self.sim.sample_index
        self._end_index = (self.sim.sample_index + int(round(self.duration_s * self.fs))
                           if self.duration_s else None)

        self._make_publishers(bus)
        # consumers in other processes that acknowledge blocks hold the stream back
        self.flow = FlowProducer(self, T.VIBRATION.name)
        self._proposed: tuple[Condition, dict[str, Any]] | None = None
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)

        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._anchor_wall = time.monotonic()
        self._anchor_index = 0
        self.blocks = 0
        self.max_lag_s = 0.0
        self._behind_since: float | None = None
        self._held_by: str | None = None  # consumer that held the stream at the last tick
        self._cpu0 = (time.process_time(), time.monotonic(), 0)
        self._rtf_achieved = float("nan")
        self._cpu = float("nan")
        self._t_start: float | None = None
        self._cpu_start = 0.0
        self._announced = False
        self._said_contact_loss = False
        self._path = ""               # integration path last logged
        self.timer = self.create_timer(self._period(), self._tick, clock=self.steady)
        self.diag_timer = self.create_timer(1.0, self._diagnostics, clock=self.steady)
        c = self.sim.condition.describe()
        announce(
            self, f"simulating at {self.fs:g} Hz, {self.block_size} samples per block, "
            + (f"real_time_factor {self.rtf:g}" if self.rtf else
               "as fast as the consumers allow") + f"; friction {c['friction_model']}, tooth "
            f"{c['broken_tooth']} severity {c['severity']:g}, {c['speed_rpm']:g} rpm, "
            f"{c['load_torque_nm']:g} N m" + (f"; scenario {scenario_path}" if scenario else ""))

    def _stream_columns(self) -> None:
        """The two sample streams' columns: the registry's, and the sensor chain's after
        them when it runs (its channels on the vibration, its clipping flag on the truth)."""
        chain = self.sim.sensor_chain
        self.sensor_columns: tuple[str, ...] = () if chain is None else chain.columns
        self.vibration_columns = T.VIBRATION.columns + self.sensor_columns
        self.vibration_table = FloatTable(self.vibration_columns)
        self.truth_columns = T.truth_columns(chain is not None)
        self.truth_table = FloatTable(self.truth_columns)
        if chain is not None:
            self.get_logger().info(
                "sensor chain: housing channels " + ", ".join(chain.columns[:-1])
                + f" and a tacho of {chain.params.tacho.pulses_per_rev} pulses per "
                f"revolution of the {chain.params.tacho.shaft} on gearbox/vibration")

    def _declare_parameters(self) -> SimConfig:
        """Declare every parameter (the condition, the stream's, the model's), and the
        model and condition they give, checked."""
        defaults, _ = read_parameters(None)
        geometry_teeth = int(defaults["geometry"]["teeth_pinion"])
        self._cond_specs = {s.name: s for s in condition_specs(geometry_teeth)}
        self._stream_specs = {s.name: s for s in STREAM}
        fixed = fixed_specs()
        declare(self, (*self._cond_specs.values(), *self._stream_specs.values()), defaults)
        declare_model(self, fixed, defaults)
        values = {k: self.get_parameter(k).value for k in CONDITION_KEYS}
        values["seed"] = self.get_parameter("seed").value
        for s in fixed:
            nested_set(values, s.name, self.get_parameter(s.name).value)
        return parse_parameters(values, "parameters of " + self.get_name())

    def _make_publishers(self, bus: LocalBus | None) -> None:
        """The simulator's topics (each also handed to ``bus``'s consumers, if any)."""
        def pub(cls: type, topic: T.Topic) -> TeePublisher:
            return TeePublisher(self, cls, topic.name, qos_of(topic), bus)
        self.pub_vib = pub(PointCloud2, T.VIBRATION)
        self.pub_truth = pub(PointCloud2, T.GROUND_TRUTH)
        self.pub_cond = pub(PointCloud2, T.CONDITION_TOPIC)
        self.pub_end = pub(PointCloud2, T.STREAM_END)
        # the units of every column, once and latched: a recording names its own units
        self.pub_units = pub(String, T.UNITS)
        self.pub_units.publish(units_msg(__version__, self.sensor_columns))
        # the gear pair's deviations, once and latched: part of the ground truth
        self.pub_gear_errors = pub(PointCloud2, T.GEAR_ERRORS)
        self.pub_gear_errors.publish(table_msg(gear_error_columns(self.sim.params), 0,
                                               self.frame_id))
        self.pub_clock = pub(ClockMsg, T.CLOCK_TOPIC)
        self.pub_diag = pub(DiagnosticArray, T.DIAGNOSTICS)

    # --- parameters -------------------------------------------------------------
    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        """One check per value: rclpy's own against the descriptor's range (the edge),
        then the model's (a condition) or the table's (a stream parameter)."""
        changes = {}
        self._proposed = None
        for p in params:
            if p.name in self._cond_specs:
                changes[p.name] = p.value
            elif p.name in self._stream_specs:
                reason = check_value(self._stream_specs[p.name], p.value)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
        if changes:
            try:
                # against the condition the next block would start with
                self._proposed = (self.stream.propose(**changes), changes)
            except GearSimError as e:
                return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        if self._proposed is not None:
            cond, changes = self._proposed
            self._proposed = None
            self.stream.submit(cond)
            self.get_logger().info(f"condition change at the next block: {changes}")
        for p in params:
            if p.name == "real_time_factor":
                self._reanchor()
                self.rtf = float(p.value)
                self.timer.timer_period_ns = int(self._period() * 1e9)
            elif p.name == "block_size":
                self.block_size = int(p.value)
                self.timer.timer_period_ns = int(self._period() * 1e9)
            elif p.name == "publish_ground_truth":
                self.publish_truth = bool(p.value)

    # --- streaming -------------------------------------------------------------
    def _period(self) -> float:
        """Timer period: one block of wall time, but at least TICK_MIN_S (1 ms as fast
        as possible). Each wake of rclpy's executor costs about as much as packing and
        publishing a block, so short blocks go out two or more per tick."""
        if not self.rtf:
            return 0.001
        return max(self.block_size / self.fs / self.rtf, TICK_MIN_S)

    def _reanchor(self) -> None:
        self._anchor_wall = time.monotonic()
        self._anchor_index = self.sim.sample_index

    def _due_index(self) -> int:
        if not self.rtf:
            return self.sim.sample_index
        return self._anchor_index + int((time.monotonic() - self._anchor_wall) * self.rtf * self.fs)

    def _tick(self) -> None:
        if self.finished:
            return
        if self._waiting_since is not None:
            now = time.monotonic()
            matched = self.pub_vib.get_subscription_count()
            if matched < self.wait_for and now - self._waiting_since < START_WAIT_MAX_S:
                if not self._said_waiting:
                    self._said_waiting = True
                    self.get_logger().info(f"waiting up to {START_WAIT_MAX_S:g} s for "
                                           f"{self.wait_for} subscriber(s) of "
                                           f"{self.pub_vib.topic_name}")
                return
            if matched < self.wait_for and self._grace_until is None:
                self.get_logger().warning(f"starting with {matched} of {self.wait_for} "
                                          f"expected subscribers after {START_WAIT_MAX_S:g} s")
            # the flow-controlled consumers' hellos may follow their match: a moment more
            if self._grace_until is None:
                self._grace_until = now + START_GRACE_S
            if now < self._grace_until:
                return
            self._waiting_since = None
        if not self._started:           # the stream's time starts with its first block
            self._started = True
            self._t_start = time.monotonic()
            self._cpu_start = time.process_time()
            self._reanchor()
        budget_end = time.monotonic() + TICK_BUDGET_S
        self._held_by = None
        sent = 0
        while True:
            if self._end_index is not None and self.sim.sample_index >= self._end_index:
                self._finish()
                return
            if self.rtf and self._due_index() - self.sim.sample_index < self.block_size:
                break
            if not self.flow.may_send():
                self._held_by = self.flow.behind()[0]
                break
            n = self.block_size
            if self._end_index is not None:
                n = min(n, self._end_index - self.sim.sample_index)
            self.publish_block(n)
            sent += 1
            if time.monotonic() >= budget_end:
                break
        if sent:
            # once per tick, not per block: sim-time users need no more, and it is
            # one publish less per block
            self._publish_clock()
        lag_s = (self._due_index() - self.sim.sample_index) / self.fs
        self.max_lag_s = max(self.max_lag_s, lag_s)
        if self.rtf and lag_s > max(4 * self.block_size / self.fs, 0.1):
            if self._behind_since is None:
                self._behind_since = time.monotonic()
            self.get_logger().warning(
                f"{self._why_behind()}: the stream is {lag_s:.2f} s of simulated time behind "
                f"the wall clock (achieved {self._rtf_achieved:.2f} x real time)",
                throttle_duration_sec=5.0)
        else:
            self._behind_since = None

    def _publish_clock(self) -> None:
        """/clock: the simulated time after the last block published."""
        self.pub_clock.publish(ClockMsg(clock=time_msg(stamp_ns(self.sim.sample_index,
                                                                 self.fs))))

    def _why_behind(self) -> str:
        if self._held_by:
            return f"held back by consumer {self._held_by}"
        return f"cannot keep up with real_time_factor {self.rtf:g}"

    def _finish(self) -> None:
        self.finished = True
        self._publish_clock()
        self.announce_end()
        self.get_logger().info(self.summary() + "; duration_s reached, shutting down")
        # consumers in other processes get up to 5 s to acknowledge the tail
        self.flow.shutdown_when_drained(5.0)

    def announce_end(self) -> None:
        """The stream's end, latched, so a lost tail is seen too: blocks published,
        first and end (exclusive) sample index."""
        if self._announced:
            return
        self._announced = True
        row = {"blocks": np.array([self.blocks], np.float64),
               "first_sample_index": np.array([self._first_index], np.float64),
               "end_sample_index": np.array([self.sim.sample_index], np.float64),
               "sample_rate_hz": np.array([self.fs], np.float64)}
        self.pub_end.publish(table_msg(row, stamp_ns(self.sim.sample_index, self.fs),
                                       self.frame_id))

    def summary(self) -> str:
        wall = time.monotonic() - self._t_start if self._t_start else 0.0
        streamed = (self.sim.sample_index - self._first_index) / self.fs
        rtf = streamed / wall if wall > 0 else float("nan")
        held = self.flow.window.held
        cpu = (time.process_time() - self._cpu_start) / wall if wall > 0 else float("nan")
        return (f"streamed {self.blocks} blocks ({streamed:.1f} s) in {wall:.1f} s of wall "
                f"time: {rtf:.2f} x real time" + (f" (target {self.rtf:g})" if self.rtf else "")
                + f", process CPU {cpu * 100:.1f} % of one core"
                + (f"; waited for consumers at {held} tick(s)" if held else ""))

    def close(self) -> int:
        """On Ctrl-C / SIGTERM: announce the end (best effort) and say what was streamed."""
        if not self.finished and self._started:
            # the context may be shut down already: local consumers still got the end
            with contextlib.suppress(Exception):
                self.announce_end()
            print(f"simulator: {self.summary()}", file=sys.stderr)
        return 0

    def publish_block(self, n: int) -> None:
        sb = self.stream.next_block(n)
        b = sb.block
        if self.sim.contact_loss_samples and not self._said_contact_loss:
            self._said_contact_loss = True
            first = self.sim.first_contact_loss_index
            assert first is not None            # set with the first sample lost
            self.get_logger().warning(
                f"contact loss: the mesh force went negative from sample {first} "
                f"(t = {first / self.fs:.4f} s) on; the model does not let the teeth separate, "
                "so the stream is outside its validity while F_n < 0 (counted in "
                "/diagnostics as contact_loss_samples; warned once)")
        if self.sim.path != self._path:
            self._path = self.sim.path
            self.get_logger().info(f"integrator: {self._path} ({self.sim.path_reason})")
        t_ns = stamp_ns(b.start_index, self.fs)
        geo = self.sim.params.geometry
        for index, cond, mu in sb.changes:
            cols = condition_columns(cond, index, self.fs, mu,
                                     teeth=(geo.teeth_pinion, geo.teeth_gear),
                                     gears=(self.sim.params.accuracy_grade,
                                            self.sim.params.gear_seed),
                                     bearing=self.sim.params.bearing_geometry)
            self.pub_cond.publish(table_msg(cols, stamp_ns(index, self.fs), self.frame_id))
        vib = self.vibration_table.empty(b.n)
        for k, name in enumerate(self.vibration_columns):
            vib[:, k] = b.column(name)
        self.pub_vib.publish(self.vibration_table.message(vib, t_ns, self.frame_id))
        self.flow.sent(t_ns)
        if self.publish_truth:
            truth = self.truth_table.empty(b.n)
            for k, name in enumerate(self.truth_columns):
                truth[:, k] = b.column(name)
            self.pub_truth.publish(self.truth_table.message(truth, t_ns, self.frame_id))
        self.blocks += 1

    # --- diagnostics -------------------------------------------------------------
    def _diagnostics(self) -> None:
        cpu0, wall0, idx0 = self._cpu0
        cpu1, wall1, idx1 = time.process_time(), time.monotonic(), self.sim.sample_index
        if wall1 > wall0:
            self._cpu = (cpu1 - cpu0) / (wall1 - wall0)
            self._rtf_achieved = (idx1 - idx0) / self.fs / (wall1 - wall0)
        self._cpu0 = (cpu1, wall1, idx1)
        lag_s = (self._due_index() - self.sim.sample_index) / self.fs
        behind = self._behind_since is not None
        name = self.get_name()
        slowest, blocks_behind = self.flow.behind()
        stream = status(
            f"{name}: stream", self.frame_id, "WARN" if behind else "OK",
            (f"behind real time by {lag_s:.2f} s ({self._why_behind()}), achieved "
             f"{self._rtf_achieved:.2f} x real time") if behind else
            f"streaming at {self._rtf_achieved:.2f} x real time",
            {"real_time_factor": self.rtf, "achieved_real_time_factor": self._rtf_achieved,
             "flow_consumers": len(self.flow.window.consumers),
             "slowest_consumer": slowest or "", "slowest_blocks_behind": blocks_behind,
             "lag_s": lag_s, "max_lag_s": self.max_lag_s, "blocks": self.blocks,
             "sim_time_s": self.sim.time, "sample_rate_hz": self.fs,
             "block_size": self.block_size, "process_cpu_fraction": self._cpu,
             "contact_loss_samples": self.sim.contact_loss_samples,
             "separation_samples": self.sim.separation_samples,
             "accuracy_grade": self.sim.params.accuracy_grade,
             "gear_seed": self.sim.params.gear_seed,
             "integrator": self.sim.path, "integrator_reason": self.sim.path_reason})
        c = self.sim.condition.describe()
        setpoint = self.sim.nominal_speed / RPM
        cond = status(
            f"{name}: condition", self.frame_id, "OK",
            f"{c['friction_model']} friction, tooth {c['broken_tooth']} severity "
            f"{c['severity']:g}, {c['speed_rpm']:g} rpm, {c['load_torque_nm']:g} N m"
            + (f" (set point {setpoint:.1f} rpm, ramping)" if self.sim.ramping else ""),
            {**c, "setpoint_rpm": setpoint, "ramping": self.sim.ramping})
        statuses = [stream, cond]
        chain = self.sim.sensor_chain
        if chain is not None:
            clipped = chain.clipped_samples
            daq = chain.params.daq
            statuses.append(status(
                f"{name}: sensors", self.frame_id, "WARN" if clipped else "OK",
                (f"the DAQ clipped {clipped} samples at +-{daq.range_v:g} V: raise "
                 "sensors.daq.range_v or lower the sensitivity") if clipped else
                f"{len(self.sensor_columns) - 1} housing channels and a tacho, no clipping",
                {"channels": ",".join(self.sensor_columns), "clipped_samples": clipped,
                 "daq_range_v": daq.range_v, "daq_bits": daq.bits,
                 "sensitivity_mv_per_g": chain.params.accelerometer.sensitivity_mv_per_g,
                 "tacho_pulses_per_rev": chain.params.tacho.pulses_per_rev,
                 "tacho_shaft": chain.params.tacho.shaft,
                 "tacho_delay_s": chain.tacho_delay}))
        self.pub_diag.publish(diagnostic_array(self, statuses))


def main(argv: Sequence[str] | None = None) -> int:
    return node_main("simulator", [SimulatorNode], argv)


if __name__ == "__main__":
    sys.exit(main())
