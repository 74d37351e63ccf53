"""The nodes in a real ROS graph: own rclpy Context, own domain, DDS on loopback."""

from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from ros_graph import Graph  # noqa: E402
from sensor_msgs.msg import PointCloud2  # noqa: E402

from gear_sim_ros.analysis.gaps import GapDetector  # noqa: E402
from gear_sim_ros.ros.diagnostics_node import DiagnosticsNode  # noqa: E402
from gear_sim_ros.ros.qos import CONDITION_QOS, STREAM_QOS  # noqa: E402
from gear_sim_ros.ros.simulator_node import SimulatorNode  # noqa: E402
from gear_sim_ros.table import read_columns, stamp_to_ns  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FS = 51200.0
pytestmark = pytest.mark.ros


@pytest.fixture
def graph():
    g = Graph()
    yield g
    g.close()


def collect(probe, topic, qos, store):
    probe.create_subscription(PointCloud2, topic, store.append, qos)


def sim_node(graph, **params):
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    return graph.add(SimulatorNode(context=graph.ctx, parameter_overrides=overrides))


def test_stream_is_gapless_and_at_its_rate(graph):
    sim = sim_node(graph, real_time_factor=3.0, block_size=1024)
    probe = graph.probe()
    vib, truth = [], []
    collect(probe, "gearbox/vibration", STREAM_QOS, vib)
    collect(probe, "gearbox/ground_truth", STREAM_QOS, truth)
    assert graph.spin_until(lambda: len(vib) >= 60)
    gd = GapDetector()
    for m in vib:
        assert gd.check(stamp_to_ns(m.header.stamp), m.width) == 0
        assert m.width == 1024 and m.header.frame_id == "gearbox"
    assert gd.gaps == 0
    assert gd.sample_rate == pytest.approx(FS, rel=1e-9)
    cols = read_columns(vib[5])
    assert set(cols) >= {"pinion_x", "pinion_y", "pinion_z", "gear_x", "gear_y", "gear_z",
                         "pinion_angle", "gear_angle"}
    assert cols["pinion_y"].dtype == np.float32
    # ground truth carries the same stamps
    stamps_v = {stamp_to_ns(m.header.stamp) for m in vib}
    assert {stamp_to_ns(m.header.stamp) for m in truth[:50]} <= stamps_v
    assert sim.blocks >= 60


def test_parameter_change_takes_effect_within_one_block(graph):
    sim = sim_node(graph, real_time_factor=2.0)
    probe = graph.probe()
    vib, cond = [], []
    collect(probe, "gearbox/vibration", STREAM_QOS, vib)
    collect(probe, "gearbox/condition", CONDITION_QOS, cond)
    assert graph.spin_until(lambda: len(vib) >= 10 and cond)
    assert read_columns(cond[0])["severity"][0] == 0.0
    client = AsyncParameterClient(probe, sim.get_name())
    assert client.wait_for_services(5.0)
    accepted_at = []          # the simulator's next sample when it accepted the change
    sim.add_post_set_parameters_callback(
        lambda params: accepted_at.append(sim.sim.sample_index))
    fut = client.set_parameters([Parameter("severity", value=0.75),
                                 Parameter("friction_model", value="coulomb"),
                                 Parameter("breakage_shape", value="tip")])
    assert graph.spin_until(fut.done)
    assert all(r.successful for r in fut.result().results)
    assert graph.spin_until(lambda: len(cond) >= 2)
    c = read_columns(cond[-1])
    assert c["severity"][0] == 0.75 and c["friction_model"][0] == 1   # coulomb
    assert c["breakage_shape"][0] == 2 and sim.sim.condition.breakage_shape == "tip"
    assert c["coulomb_mu"][0] > 0
    # applied from the very next block: the first sample after the change was accepted
    assert int(c["sample_index"][0]) == accepted_at[0]
    # and a block starts exactly there (the change fell on a block boundary): every block
    # starts a whole number of blocks from it (read from the blocks received, since this
    # probe does not acknowledge and may lose some of a catch-up burst on a busy machine)
    assert graph.spin_until(lambda: any(stamp_to_ns(m.header.stamp) >=
                                        round(accepted_at[0] * 1e9 / FS) for m in vib))
    starts = {round(stamp_to_ns(m.header.stamp) * FS / 1e9) for m in vib}
    assert all((k - accepted_at[0]) % sim.block_size == 0 for k in starts)


def test_invalid_change_is_rejected_and_nothing_changes(graph):
    sim = sim_node(graph, real_time_factor=2.0)
    probe = graph.probe()
    cond = []
    collect(probe, "gearbox/condition", CONDITION_QOS, cond)
    assert graph.spin_until(lambda: len(cond) >= 1)
    client = AsyncParameterClient(probe, sim.get_name())
    assert client.wait_for_services(5.0)
    for name, value, fragment in (("severity", 1.5, "1.5"), ("friction_model", "wet", "wet"),
                                  ("speed_rpm", -100.0, "-100"), ("broken_tooth", 58, "58"),
                                  ("breakage_shape", "chipped", "chipped")):
        fut = client.set_parameters([Parameter(name, value=value)])
        assert graph.spin_until(fut.done)
        r = fut.result().results[0]
        assert not r.successful and fragment in r.reason, (name, r.reason)
    fut = client.set_parameters([Parameter("sampling.sample_rate_hz", value=20000.0)])
    assert graph.spin_until(fut.done)
    assert not fut.result().results[0].successful       # read-only
    graph.spin_until(lambda: False, timeout=0.3)
    assert len(cond) == 1
    assert sim.sim.condition.severity == 0.0 and sim.sim.condition.friction_model == "ehl"
    assert sim.get_parameter("severity").value == 0.0


def test_node_starts_from_a_parameters_file(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("gear_simulator:\n  ros__parameters:\n    severity: 0.25\n"
                 "    friction_model: none\n    block_size: 256\n")
    g = Graph(args=["--ros-args", "--params-file", str(f)])
    try:
        sim = g.add(SimulatorNode(context=g.ctx))
        probe = g.probe()
        cond, vib = [], []
        collect(probe, "gearbox/condition", CONDITION_QOS, cond)
        collect(probe, "gearbox/vibration", STREAM_QOS, vib)
        assert g.spin_until(lambda: cond and len(vib) >= 3)
        c = read_columns(cond[0])
        assert c["severity"][0] == 0.25 and c["friction_model"][0] == 0
        assert vib[0].width == 256
        assert not np.any(read_columns(vib[-1])["pinion_x"])    # no friction, no x
        del sim
    finally:
        g.close()


def test_scenario_changes_at_the_exact_sample(graph, tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("scenario:\n  - {time: 0.0301, severity: 1.0}\n")
    sim_node(graph, real_time_factor=2.0, scenario_file=str(f), settle_s=0.0)
    probe = graph.probe()
    cond = []
    collect(probe, "gearbox/condition", CONDITION_QOS, cond)
    assert graph.spin_until(lambda: len(cond) >= 2)
    c = read_columns(cond[1])
    assert int(c["sample_index"][0]) == int(np.ceil(0.0301 * FS))
    assert c["severity"][0] == 1.0


def test_contact_loss_is_warned_once_and_reported(graph):
    # braking at a light load: the mesh force goes negative (see test_simulator)
    sim = sim_node(graph, real_time_factor=0.0, load_torque_nm=0.5)
    probe = graph.probe()
    statuses = []
    probe.create_subscription(DiagnosticArray, "/diagnostics",
                              lambda m: statuses.extend(m.status), 10)
    assert graph.spin_until(lambda: sim.blocks >= 5)
    assert sim.sim.contact_loss_samples == 0 and not sim._said_contact_loss
    client = AsyncParameterClient(probe, sim.get_name())
    assert client.wait_for_services(5.0)
    fut = client.set_parameters([Parameter("speed_rpm", value=1000.0)])
    assert graph.spin_until(fut.done)
    assert graph.spin_until(lambda: sim._said_contact_loss)
    assert sim.sim.contact_loss_samples > 0
    assert graph.spin_until(lambda: any(
        kv.key == "contact_loss_samples" and int(kv.value) > 0
        for st in statuses if st.name == "gear_simulator: stream" for kv in st.values))


def test_diagnostics_report_rep107_and_follow_the_fault(graph):
    sim = sim_node(graph, real_time_factor=3.0, severity=0.0, sensor_noise_ms2=0.2)
    diag = graph.add(DiagnosticsNode(context=graph.ctx, parameter_overrides=[
        Parameter("window_s", value=0.5), Parameter("hop_s", value=0.5)]))
    probe = graph.probe()
    statuses, ind = [], []
    probe.create_subscription(DiagnosticArray, "/diagnostics",
                              lambda m: statuses.extend(m.status), 10)
    collect(probe, "gearbox/indicators", 10, ind)
    assert graph.spin_until(lambda: len(ind) >= 2 and any(
        s.name == "gear_simulator: stream" for s in statuses))
    names = {s.name for s in statuses}
    assert "gear_diagnostics: pinion_y" in names and "gear_simulator: stream" in names
    py = [s for s in statuses if s.name == "gear_diagnostics: pinion_y"][-1]
    assert py.hardware_id == "gearbox" and py.level == b"\x00"
    keys = {kv.key for kv in py.values}
    assert {"ser_1", "fm4", "mesh_1", "lsb_1_1", "usb_1_1", "kurtosis", "speed_variation",
            "nonstationary"} <= keys
    healthy = read_columns(ind[-1])
    assert healthy["t_end_s"][0] - healthy["t_start_s"][0] == pytest.approx(0.5)
    assert healthy["nonstationary"][0] == 0 and abs(healthy["speed_variation"][0]) < 0.02
    # switch on the fault, wait for windows that start after it
    client = AsyncParameterClient(probe, sim.get_name())
    assert client.wait_for_services(5.0)
    fut = client.set_parameters([Parameter("severity", value=1.0)])
    assert graph.spin_until(fut.done)
    t_change = sim.sim.time
    assert graph.spin_until(lambda: read_columns(ind[-1])["t_start_s"][0] > t_change + 0.05)
    broken = read_columns(ind[-1])
    assert broken["pinion_y.fm4"][0] > 2 * healthy["pinion_y.fm4"][0]
    assert broken["pinion_y.ser_1"][0] > 2 * healthy["pinion_y.ser_1"][0]
    graph.spin_until(lambda: [s for s in statuses if s.name.endswith("pinion_y")][-1].level
                     == b"\x02", timeout=3.0)
    assert [s for s in statuses if s.name.endswith("pinion_y")][-1].level == b"\x02"
    # a live run-up (250 rpm/s): its windows are marked non-stationary, on both topics
    fut = client.set_parameters([Parameter("speed_ramp_s", value=2.0),
                                 Parameter("speed_rpm", value=2000.0)])
    assert graph.spin_until(fut.done)
    assert graph.spin_until(lambda: read_columns(ind[-1])["nonstationary"][0] == 1)
    row = read_columns(ind[-1])
    assert row["nonstationary"].dtype == np.uint8 and 0.02 < row["speed_variation"][0] < 0.2
    assert graph.spin_until(lambda: "non-stationary window" in [
        s for s in statuses if s.name.endswith("pinion_y")][-1].message)
    assert diag.gap_count == 0


def test_diagnostics_reject_a_window_too_short_and_go_stale(graph):
    diag = graph.add(DiagnosticsNode(context=graph.ctx, parameter_overrides=[
        Parameter("stale_timeout_s", value=0.3)]))
    probe = graph.probe()
    client = AsyncParameterClient(probe, diag.get_name())
    assert client.wait_for_services(5.0)
    fut = client.set_parameters([Parameter("window_s", value=0.1)])
    assert graph.spin_until(fut.done)
    r = fut.result().results[0]
    assert not r.successful and "at least 0.400 s" in r.reason
    statuses = []
    probe.create_subscription(DiagnosticArray, "/diagnostics",
                              lambda m: statuses.extend(m.status), 10)
    assert graph.spin_until(lambda: any(s.name == "gear_diagnostics: stream"
                                        for s in statuses), timeout=5)
    st = [s for s in statuses if s.name == "gear_diagnostics: stream"][-1]
    assert st.level == b"\x03"                 # STALE: no stream at all


def test_diagnostics_detect_a_dropped_block(graph):
    from gear_sim_ros.config import load_config
    from gear_sim_ros.physics.simulator import GearboxSimulator
    from gear_sim_ros.ros.messages import table_msg
    diag = graph.add(DiagnosticsNode(context=graph.ctx, parameter_overrides=[
        Parameter("window_s", value=0.5), Parameter("hop_s", value=0.25)]))
    probe = graph.probe()
    pub = probe.create_publisher(PointCloud2, "gearbox/vibration", STREAM_QOS)
    ind = []
    collect(probe, "gearbox/indicators", 10, ind)
    cfg = load_config()
    sim = GearboxSimulator(cfg.params, cfg.condition)
    assert graph.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=5)
    for i in range(120):
        b = sim.advance(512)
        if i == 40:
            continue
        cols = {c: b.column(c).astype(np.float32) for c in
                ("pinion_x", "pinion_y", "pinion_z", "gear_x", "gear_y", "gear_z",
                 "pinion_angle")}
        pub.publish(table_msg(cols, int(round(b.start_index * 1e9 / FS)), "gearbox"))
        graph.ex.spin_once(timeout_sec=0.001)
    graph.spin_until(lambda: diag.blocks >= 119, timeout=5)
    assert diag.gap_count == 1 and diag.missing_samples == 512
    graph.spin_until(lambda: False, timeout=0.3)
    gap_start, gap_end = 40 * 512 / FS, 41 * 512 / FS
    for m in ind:
        c = read_columns(m)
        assert c["t_end_s"][0] <= gap_start + 1e-9 or c["t_start_s"][0] >= gap_end - 1e-9


def test_simulator_says_when_it_cannot_keep_up(graph):
    # 100 x real time is beyond this machine (the kernel alone reaches ~25 x)
    sim = sim_node(graph, real_time_factor=100.0, block_size=4096)
    probe = graph.probe()
    statuses = []
    probe.create_subscription(DiagnosticArray, "/diagnostics",
                              lambda m: statuses.extend(m.status), 10)
    ok = graph.spin_until(lambda: any(s.name == "gear_simulator: stream" and s.level == b"\x01"
                                      for s in statuses), timeout=10)
    assert ok, [(s.name, s.level, s.message) for s in statuses]
    st = [s for s in statuses if s.name == "gear_simulator: stream" and s.level == b"\x01"][-1]
    assert "cannot keep up" in st.message
    lag = float({kv.key: kv.value for kv in st.values}["lag_s"])
    assert lag > 0.1
    # it slowed down but skipped nothing: every sample up to now was produced
    assert sim.sim.sample_index == sim.blocks * 4096 + int(0.5 * FS)


def test_integers_are_accepted_for_floating_point_parameters(graph, tmp_path):
    """What everybody types: -p speed_rpm:=1000, speed_rpm: 1000 in a file, and
    `ros2 param set /gear_simulator speed_rpm 1200` (an INTEGER on the wire)."""
    sim = sim_node(graph, speed_rpm=1000, duration_s=30, real_time_factor=2)
    assert sim.get_parameter("speed_rpm").value == 1000.0
    assert isinstance(sim.get_parameter("speed_rpm").value, float)
    assert sim.sim.condition.describe()["speed_rpm"] == pytest.approx(1000.0)
    assert sim.duration_s == 30.0 and sim.rtf == 2.0
    probe = graph.probe()
    client = AsyncParameterClient(probe, sim.get_name())
    assert client.wait_for_services(5.0)
    fut = client.set_parameters([Parameter("speed_rpm", value=1200)])
    assert graph.spin_until(fut.done)
    r = fut.result().results[0]
    assert r.successful, r.reason
    assert sim.get_parameter("speed_rpm").value == 1200.0
    # another type is refused with a reason, and nothing changes
    for bad in ("fast", True, [1.0, 2.0]):
        fut = client.set_parameters([Parameter("speed_rpm", value=bad)])
        assert graph.spin_until(fut.done)
        r = fut.result().results[0]
        assert not r.successful and r.reason and "\n" not in r.reason.strip()
        assert sim.get_parameter("speed_rpm").value == 1200.0
    # a range error names the range as written: 6000, not 6000.000000000001
    fut = client.set_parameters([Parameter("speed_rpm", value=7000)])
    assert graph.spin_until(fut.done)
    r = fut.result().results[0]
    assert not r.successful and "6000.000000000001" not in r.reason


def test_integers_in_a_parameters_file(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("gear_simulator:\n  ros__parameters:\n    speed_rpm: 1000\n"
                 "    duration_s: 30\n    load_torque_nm: 25\n")
    g = Graph(args=["--ros-args", "--params-file", str(f)])
    try:
        sim = g.add(SimulatorNode(context=g.ctx))
        c = sim.sim.condition.describe()
        assert c["speed_rpm"] == pytest.approx(1000.0) and c["load_torque_nm"] == 25.0
        assert sim.duration_s == 30.0
    finally:
        g.close()


@pytest.mark.parametrize("frame_id", ["", "g", "gear", "gearbox", "gearbox_8", "rig1/gearbox"])
def test_block_header_read_from_the_raw_bytes(frame_id):
    """The recorder reads each block's stamp and width from its first bytes: the same
    as deserialising, whatever the frame_id's length does to the alignment."""
    from rclpy.serialization import serialize_message

    from gear_sim_ros.ros.messages import cdr_stamp_and_width, table_msg
    msg = table_msg({"pinion_y": np.zeros(37, np.float32)}, 1_234_567_890_123, frame_id)
    assert cdr_stamp_and_width(serialize_message(msg)) == (1_234_567_890_123, 37)


def test_the_sensor_chain_streams_as_the_plain_simulator_computes_it(graph):
    """The shipped parameters run the sensor chain: its housing channels and the tacho
    follow the bodies' columns on gearbox/vibration, named with their units on
    gearbox/units, and each sample is the plain simulator's (the node is a shell: the
    same parameters, the same settle, the same samples, as float32)."""
    import json

    from std_msgs.msg import String

    from gear_sim_ros.config import load_config
    from gear_sim_ros.physics.simulator import GearboxSimulator
    from gear_sim_ros.ros.qos import LATCHED_QOS
    from gear_sim_ros.topics import FORMAT_VERSION, HOUSING_UNIT, TACHO_UNIT
    sim_node(graph, real_time_factor=4.0, block_size=2048)
    probe = graph.probe()
    vib, units = [], []
    collect(probe, "gearbox/vibration", STREAM_QOS, vib)
    probe.create_subscription(String, "gearbox/units", units.append, LATCHED_QOS)
    assert graph.spin_until(lambda: len(vib) >= 12 and units)
    cfg = load_config(None)
    housing = cfg.sensors.housing.channels
    doc = json.loads(units[0].data)
    assert doc["format_version"] == FORMAT_VERSION
    vib_units = doc["units"]["gearbox/vibration"]
    assert set(vib_units) == {"pinion_x", "pinion_y", "pinion_z", "gear_x", "gear_y",
                              "gear_z", "pinion_angle", "gear_angle", *housing, "tacho"}
    assert all(vib_units[c] == HOUSING_UNIT for c in housing)
    assert vib_units["tacho"] == TACHO_UNIT
    got = [read_columns(m) for m in vib[:12]]
    assert [f.name for f in vib[0].fields][-4:] == [*housing, "tacho"]
    plain = GearboxSimulator(cfg.params, cfg.condition, seed=cfg.seed, sensors=cfg.sensors)
    # the probe may have matched after the first blocks: start where its first one does
    # (stamps count samples from the start, the node's settle_s included)
    first = round(stamp_to_ns(vib[0].header.stamp) * FS / 1e9)
    assert first >= int(round(0.5 * FS))                  # the node's settle_s
    plain.advance(first)
    for m, cols in zip(vib[:12], got, strict=True):
        start = round(stamp_to_ns(m.header.stamp) * FS / 1e9)
        if start > plain.sample_index:                    # a block the probe missed
            plain.advance(start - plain.sample_index)
        b = plain.advance(2048)
        for c in (*housing, "tacho", "pinion_y"):
            np.testing.assert_array_equal(cols[c], b.column(c).astype(np.float32), err_msg=c)
    # a healthy housing channel carries the gear's vibration, not silence, and the
    # tacho pulses between 0 and its level
    assert 0.01 < float(np.std(got[-1][housing[1]])) < 10.0
    t = np.concatenate([g["tacho"] for g in got])
    level = cfg.sensors.tacho.level_v
    assert np.mean(t > 0.5 * level) == pytest.approx(cfg.sensors.tacho.duty, abs=0.02)
    assert t.max() < 1.1 * level and t.min() > -0.1 * level


def _sensors_status(diags):
    for arr in diags:
        for st in arr.status:
            if st.name.endswith(": sensors"):
                return st
    return None


@pytest.mark.parametrize("clip", [False, True])
def test_clipping_is_counted_and_flagged_in_diagnostics(graph, clip):
    """A sensitivity of 10 V/g makes the DAQ's +-0.2 V range clip the housing channels
    (1 m/s^2 is about 1 V): /diagnostics says WARN with the count; the shipped chain does
    not clip at the default operating point and says OK with 0."""
    params = {"real_time_factor": 0.0, "block_size": 2048}
    if clip:
        params.update({"sensors.accelerometer.sensitivity_mv_per_g": 10000.0,
                       "sensors.daq.range_v": 0.2, "sensors.tacho.level_v": 0.15})
    sim = sim_node(graph, **params)
    probe = graph.probe()
    diags, truth = [], []
    probe.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 100)
    collect(probe, "gearbox/ground_truth", STREAM_QOS, truth)
    assert graph.spin_until(lambda: sim.blocks >= 30 and _sensors_status(diags) is not None
                            and len(truth) >= 10, timeout=60.0)
    # the ground truth flags each clipped sample (the DAQ's count is of the same samples)
    flags = np.concatenate([read_columns(m)["daq_clipped"] for m in truth])
    assert set(np.unique(flags)) <= {0.0, 1.0}
    assert (flags.sum() > 0) == clip
    st = _sensors_status(diags)
    values = {kv.key: kv.value for kv in st.values}
    clipped = int(values["clipped_samples"])
    if clip:
        assert st.level == DiagnosticStatus.WARN and "clipped" in st.message, st.message
        assert 0 < clipped <= sim.blocks * 2048
        assert clipped == sim.sim.sensor_chain.clipped_samples or \
            clipped < sim.sim.sensor_chain.clipped_samples          # counted as it grows
    else:
        assert st.level == DiagnosticStatus.OK and clipped == 0, st.message
