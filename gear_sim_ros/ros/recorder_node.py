"""Recorder node: the pipeline's topics into an MCAP file rosbag2 can play.

Subscriptions are raw (serialised bytes straight from DDS: nothing is
deserialised or re-encoded). ``log_time`` = reception time, ``publish_time``
= the publisher's source timestamp, as rosbag2 records them;
``offered_qos_profiles`` are the publishers' QoS, read from the graph.
Ctrl-C and SIGTERM finish the file (summary and footer); after a hard kill,
``gear-sim recover`` rebuilds it from the chunks on disk.
"""

from __future__ import annotations

import sys
import time
from datetime import datetime

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import ParameterEvent
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import PointCloud2

from ..errors import GearSimError
from ..parameters import RECORDER, default_of
from ..recording.writer import McapWriter, qos_profile, qos_yaml
from .messages import diagnostic_array, message_class, status
from .runner import node_main
from .simulator_node import LATCHED_QOS, STREAM_QOS, descriptor

#: message class and subscription QoS of the topics the recorder knows
KNOWN = {
    "gearbox/vibration": (PointCloud2, STREAM_QOS),
    "gearbox/ground_truth": (PointCloud2, STREAM_QOS),
    "gearbox/condition": (PointCloud2, LATCHED_QOS),
    "gearbox/indicators": (PointCloud2, QoSProfile(depth=100)),
    "/diagnostics": (DiagnosticArray, QoSProfile(depth=100)),
    "/clock": (ClockMsg, QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)),
    "/parameter_events": (ParameterEvent, QoSProfile(depth=1000)),
}
TYPE_NAMES = {PointCloud2: "sensor_msgs/msg/PointCloud2",
              DiagnosticArray: "diagnostic_msgs/msg/DiagnosticArray",
              ClockMsg: "rosgraph_msgs/msg/Clock",
              ParameterEvent: "rcl_interfaces/msg/ParameterEvent"}


def _duration(d) -> dict | None:
    """An rclpy Duration as ``{sec, nsec}``; None for 0 or the maximum (infinite)."""
    ns = int(d.nanoseconds)
    if ns <= 0 or ns >= (1 << 63) - 1:
        return None
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def offered_qos(profiles) -> str:
    """rclpy QoS profiles as the ``offered_qos_profiles`` text rosbag2 writes."""
    def name(e, default):
        n = e.name.lower()
        return default if n in ("system_default", "unknown") else n
    return qos_yaml(*(qos_profile(
        history=name(q.history, "keep_last"), depth=q.depth,
        reliability=name(q.reliability, "reliable"), durability=name(q.durability, "volatile"),
        deadline=_duration(q.deadline), lifespan=_duration(q.lifespan),
        liveliness=name(q.liveliness, "automatic"),
        liveliness_lease_duration=_duration(q.liveliness_lease_duration),
        avoid_ros_namespace_conventions=q.avoid_ros_namespace_conventions) for q in profiles))


class RecorderNode(Node):
    def __init__(self, name: str = "gear_recorder", **kwargs):
        super().__init__(name, **kwargs)
        for spec in RECORDER:
            self.declare_parameter(spec.name, default_of(spec, {}), descriptor(spec))
        g = lambda n: self.get_parameter(n).value  # noqa: E731
        output = g("output") or datetime.now().strftime("gear_sim_%Y%m%d_%H%M%S.mcap")
        self.writer = McapWriter(output, overwrite=bool(g("overwrite")),
                                 compression=g("compression"),
                                 split_bytes=int(g("split_size_mb") * 1e6),
                                 split_seconds=float(g("split_duration_s")))
        self.output = output
        self.subs = {}
        self._pending = []
        for topic in g("topics"):
            self._subscribe(topic)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._pending:
            self.create_timer(1.0, self._retry, clock=self.steady)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_timer(1.0, self._status, clock=self.steady)
        self._closed = False
        self.get_logger().info(f"recording {len(self.subs)} topic(s) to {output}")

    def _subscribe(self, topic: str):
        known = KNOWN.get(topic)
        if known is None:
            # an unknown topic: find its type in the graph (retried every second)
            resolved = self.resolve_topic_name(topic)
            types = dict(self.get_topic_names_and_types()).get(resolved)
            if not types:
                if topic not in self._pending:
                    self._pending.append(topic)
                return
            cls, qos = message_class(types[0]), QoSProfile(depth=100)
        else:
            cls, qos = known
        type_name = TYPE_NAMES.get(cls) or _type_name(cls)
        sub = self.create_subscription(
            cls, topic, lambda data, info, t=topic, n=type_name: self._on_msg(t, n, data, info),
            qos, raw=True)
        self.subs[topic] = sub
        if topic in self._pending:
            self._pending.remove(topic)

    def _retry(self):
        for t in list(self._pending):
            self._subscribe(t)

    def _on_msg(self, topic, type_name, data, info):
        if self._closed:
            return
        sub = self.subs[topic]
        name = sub.topic_name
        if name not in self.writer.channels:
            profiles = [p.qos_profile for p in self.get_publishers_info_by_topic(name)]
            self.writer.add_channel(name, type_name, offered_qos(profiles or [sub.qos_profile]))
        recv = info.get("received_timestamp") or time.time_ns()
        src = info.get("source_timestamp") or recv
        try:
            self.writer.write(name, data, recv, src)
        except GearSimError as e:
            self.get_logger().error(f"recording stopped: {e}")
            self.close()

    def _status(self):
        values = {"file": ", ".join(str(p) for p in self.writer.files) or self.output,
                  "messages": self.writer.total}
        values.update({f"count {t}": n for t, n in self.writer.counts.items()})
        pend = f"; waiting for {', '.join(self._pending)}" if self._pending else ""
        st = status(f"{self.get_name()}: recording", "gearbox", "OK",
                    f"{self.writer.total} messages in {self.output}{pend}", values)
        self.pub_diag.publish(diagnostic_array(self, [st]))

    def close(self):
        """Finish the file; called on shutdown (Ctrl-C, SIGTERM) and on errors."""
        if not self._closed:
            self._closed = True
            self.writer.close()
            print(f"recorder: {self.writer.total} messages written to "
                  + ", ".join(str(p) for p in self.writer.files), file=sys.stderr)


def _type_name(cls) -> str:
    mod = cls.__module__.split(".")
    return f"{mod[0]}/msg/{cls.__name__}"


def main(argv=None):
    return node_main("recorder", [RecorderNode], argv)


if __name__ == "__main__":
    sys.exit(main())
