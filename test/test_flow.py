"""Nothing lost: flow control between processes, and its bookkeeping."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gear_sim_ros.flow_window import FlowWindow

ROOT = Path(__file__).resolve().parents[1]
FS = 51200.0


# --- the bookkeeping (plain module) -----------------------------------------------------

@pytest.mark.unit
def test_window_holds_the_producer_at_the_slowest_consumer():
    w = FlowWindow(window=4)
    assert w.may_send()                        # nobody to wait for
    w.hello("rec")
    for k in range(4):
        assert w.may_send()
        w.sent(1000 * k)
    assert not w.may_send()                    # 4 unacknowledged blocks
    w.ack("rec", 1000)                         # blocks 0 and 1 done
    assert w.behind() == ("rec", 2) and w.may_send()
    w.hello("diag")                            # joins now: needs block 4 on
    w.sent(4000)
    w.sent(5000)
    assert w.behind() == ("rec", 4) and not w.may_send()
    w.drop("rec")                              # left: holds nothing any more
    assert w.behind() == ("diag", 2) and w.may_send()


@pytest.mark.unit
def test_unknown_or_stale_acks_only_register():
    w = FlowWindow(window=2)
    w.sent(10)
    w.ack("x", 999_999)                       # a stamp this producer never sent
    assert w.consumers == {"x": 1}
    w.sent(20)
    w.ack("x", 20)
    w.ack("x", 10)                            # an older ack never moves it back
    assert w.consumers == {"x": 2}
    with pytest.raises(ValueError, match="window = 0"):
        FlowWindow(0)


@pytest.mark.unit
def test_stream_account_sees_a_gap_and_a_lost_tail():
    """The recorder's completeness check, from stamps alone."""
    from gear_sim_ros.analysis.gaps import StreamAccount
    a = StreamAccount()
    a.condition({"sample_rate_hz": [FS]})
    for k in (0, 1, 3, 4):                              # block 2 lost
        a.block(int(round(k * 512 * 1e9 / FS)), 512)
    assert (a.blocks, a.gaps.gaps, a.missing, a.complete) == (4, 1, 512, False)
    b = StreamAccount()
    b.condition({"sample_rate_hz": [FS]})
    for k in range(3):
        b.block(int(round(k * 512 * 1e9 / FS)), 512)
    assert b.complete
    b.end({"sample_rate_hz": [FS], "end_sample_index": [5 * 512]})   # two more announced
    assert (b.lost_tail, b.complete) == (1024, False)
    assert "1024 samples of the announced end missing" in b.describe()


# --- across processes ---------------------------------------------------------------------

def gear_sim_popen(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen([sys.executable, "-m", "gear_sim_ros.cli", *args], cwd=ROOT,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def slow_consumer_run(acknowledge: bool, seconds=3.0, sleep_s=0.015):
    """A simulator process as fast as it can go (real_time_factor 0), and a consumer
    here that needs ``sleep_s`` per block; returns (blocks received, gaps, sim stderr)."""
    pytest.importorskip("rclpy")
    from ros_graph import Graph
    from sensor_msgs.msg import PointCloud2

    from gear_sim_ros.analysis.gaps import GapDetector
    from gear_sim_ros.ros.flow import FlowConsumer
    from gear_sim_ros.ros.qos import STREAM_QOS
    from gear_sim_ros.table import stamp_to_ns

    g = Graph()
    node = g.node("slow_consumer")
    flow = FlowConsumer(node, "gearbox/vibration") if acknowledge else None
    gd = GapDetector(FS)
    got = []

    def on_block(msg):
        time.sleep(sleep_s)                    # the slow part of a real consumer
        gd.check(stamp_to_ns(msg.header.stamp), msg.width)
        got.append(msg.width)
        if flow:
            flow.processed(stamp_to_ns(msg.header.stamp))
    node.create_subscription(PointCloud2, "gearbox/vibration", on_block, STREAM_QOS)
    sim = gear_sim_popen("simulator", "--ros-args", "-p", "real_time_factor:=0.0",
                         "-p", f"duration_s:={seconds}", "-p", "wait_for_subscribers:=1",
                         "-p", "publish_ground_truth:=false")
    n = int(round(seconds * FS / 512))
    try:
        deadline = time.monotonic() + 120
        idle_since = None
        while time.monotonic() < deadline and len(got) < n:
            before = len(got)
            g.ex.spin_once(timeout_sec=0.05)
            if sim.poll() is not None and len(got) == before:
                idle_since = idle_since or time.monotonic()
                if time.monotonic() - idle_since > 2.0:
                    break                      # the producer is gone and nothing arrives
            else:
                idle_since = None
        out, err = sim.communicate(timeout=60)
    finally:
        if sim.poll() is None:
            sim.kill()
        g.close()
    return len(got), gd.gaps, n, sim.returncode, err


@pytest.mark.ros
@pytest.mark.system
def test_a_slow_consumer_loses_blocks_without_flow_control():
    """v0.1's QoS alone (RELIABLE, KEEP_LAST 200): the producer overruns a slow reader."""
    got, gaps, n, code, err = slow_consumer_run(acknowledge=False)
    assert code == 0, err
    assert got < n and gaps > 0, (got, n, gaps)


@pytest.mark.ros
@pytest.mark.system
def test_a_slow_consumer_that_acknowledges_gets_every_block():
    got, gaps, n, code, err = slow_consumer_run(acknowledge=True)
    assert code == 0, err
    assert (got, gaps) == (n, 0), err
    assert "waited for consumers" in err      # it was held back, and says so


@pytest.mark.ros
@pytest.mark.system
def test_simulator_and_recorder_in_two_processes_lose_nothing(tmp_path):
    """As ``ros2 run`` users start them: recorder first, simulator as fast as it can."""
    from gear_sim_ros.recording.reader import topics
    out = tmp_path / "two.mcap"
    rec = gear_sim_popen("recorder", "--ros-args", "-p", f"output:={out}")
    try:
        line = rec.stderr.readline()
        while line and "recording" not in line:
            line = rec.stderr.readline()
        assert "recording" in line
        sim = gear_sim_popen("simulator", "--ros-args", "-p", "real_time_factor:=0.0",
                             "-p", "duration_s:=4.0", "-p", "wait_for_subscribers:=1")
        _o, sim_err = sim.communicate(timeout=180)
        assert sim.returncode == 0, sim_err
        # the end of the stream is latched: the recorder has it once it has the tail
        rec.send_signal(2)
        _o, rec_err = rec.communicate(timeout=60)
    finally:
        for p in (rec,):
            if p.poll() is None:
                p.kill()
    n = int(round(4.0 * FS / 512))
    assert rec.returncode == 0, rec_err
    assert f"{n} blocks, 0 gap(s) (0 samples missing): recording complete" in rec_err
    info = topics(out)
    assert info["/gearbox/vibration"].count == n
    assert info["/gearbox/stream_end"].count == 1


@pytest.mark.ros
@pytest.mark.system
def test_recorder_exits_3_on_an_incomplete_recording(tmp_path):
    """A third-party publisher drops a block: counted, named, and the exit code says so."""
    pytest.importorskip("rclpy")
    import numpy as np
    from diagnostic_msgs.msg import DiagnosticArray
    from ros_graph import Graph
    from sensor_msgs.msg import PointCloud2

    from gear_sim_ros.ros.messages import table_msg
    from gear_sim_ros.ros.qos import STREAM_QOS
    out = tmp_path / "gap.mcap"
    rec = gear_sim_popen("recorder", "--ros-args", "-p", f"output:={out}")
    g = Graph()
    node = g.node("third_party")
    pub = node.create_publisher(PointCloud2, "gearbox/vibration", STREAM_QOS)
    seen = {}

    def on_diag(m):
        for st in m.status:
            if st.name == "gear_recorder: recording":
                seen.update({kv.key: kv.value for kv in st.values})
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    try:
        deadline = time.monotonic() + 60
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert pub.get_subscription_count() >= 1
        cols = {"pinion_y": np.zeros(512, np.float32)}
        for k in range(20):
            if k != 7:
                pub.publish(table_msg(cols, int(round(k * 512 * 1e9 / FS)), "gearbox"))
            time.sleep(0.01)
        # wait until the recorder has taken them all (it reports every second)
        g.spin_until(lambda: seen.get("blocks") == "19", timeout=60, step=0.1)
        assert seen.get("blocks") == "19", seen
        rec.send_signal(2)
        _o, err = rec.communicate(timeout=60)
    finally:
        if rec.poll() is None:
            rec.kill()
        g.close()
    assert rec.returncode == 3, err
    assert "19 blocks, 1 gap(s) (512 samples missing): recording INCOMPLETE" in err
