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
from collections.abc import Iterable, Sequence
from dataclasses import replace
from datetime import datetime
from enum import Enum
from typing import TYPE_CHECKING, Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import PointCloud2

from .. import topics as T
from ..analysis.gaps import StreamAccount
from ..errors import GearSimError, ParameterError
from ..parameters import RECORDER
from ..recording.writer import McapWriter, qos_profile, qos_yaml
from ..table import read_columns, stamp_to_ns
from .bus import LocalBus, TeePublisher
from .flow import FlowConsumer
from .messages import cdr_stamp_and_width, diagnostic_array, message_class, status
from .params import declare
from .qos import profile, qos_of
from .runner import announce, node_main

if TYPE_CHECKING:
    from rclpy.duration import Duration

#: the recorder's subscriptions keep at least this many messages of a topic (a burst
#: of /clock or /parameter_events must not overwrite what it has not written yet)
RECORD_DEPTH = 100


def _known(topic: str) -> tuple[type, QoSProfile, str] | None:
    """Message class, subscription QoS and type name of a registry topic (None: not one)."""
    t = T.BY_NAME.get(topic)
    if t is None:
        return None
    return (message_class(t.type_name),
            profile(replace(t.qos, depth=max(t.qos.depth, RECORD_DEPTH))), t.type_name)
#: exit code of a recorder (or pipeline) whose recording is incomplete
INCOMPLETE = 3


def _duration(d: Duration) -> dict | None:
    """An rclpy Duration as ``{sec, nsec}``; None for 0 or the maximum (infinite)."""
    ns = int(d.nanoseconds)
    if ns <= 0 or ns >= (1 << 63) - 1:
        return None
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def offered_qos(profiles: Iterable[QoSProfile]) -> str:
    """rclpy QoS profiles as the ``offered_qos_profiles`` text rosbag2 writes."""
    def name(e: Enum, default: str) -> str:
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
    """``bus``: the pipeline's LocalBus; the topics published in this process are
    then recorded from it directly (lossless), the others from DDS."""

    def __init__(self, name: str = "gear_recorder", bus: LocalBus | None = None,
                 **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        declare(self, RECORDER, {})
        g = lambda n: self.get_parameter(n).value  # noqa: E731
        for topic in g("topics"):
            self._resolve(topic)        # every name checked before the file is made
        output = g("output") or datetime.now().strftime("gear_sim_%Y%m%d_%H%M%S.mcap")
        # the file is created now: an unwritable output stops everything before it runs
        self.writer = McapWriter(output, overwrite=bool(g("overwrite")),
                                 compression=g("compression"),
                                 split_bytes=int(g("split_size_mb") * 1e6),
                                 split_seconds=float(g("split_duration_s")))
        self.writer.open()
        try:
            self.output = output
            self.bus = bus
            self.subs: dict[str, str] = {}       # topic -> "local" (bus) or "dds"
            self._pending: list[str] = []
            self.account = StreamAccount()
            self._vib = self.resolve_topic_name(T.VIBRATION.name)
            self._cond = self.resolve_topic_name(T.CONDITION_TOPIC.name)
            self._end = self.resolve_topic_name(T.STREAM_END.name)
            self.failed: str | None = None
            self._closed = False
            self.flow: FlowConsumer | None = None
            self.pub_diag = TeePublisher(self, DiagnosticArray, T.DIAGNOSTICS.name,
                                         qos_of(T.DIAGNOSTICS), bus)
            for topic in g("topics"):
                self._subscribe(topic)
            if self._vib in self.subs and self.subs[self._vib] == "dds":
                # a simulator (or replay) in another process waits for this recorder
                self.flow = FlowConsumer(self, self._vib)
            self.steady = Clock(clock_type=ClockType.STEADY_TIME)
            if self._pending:
                self.create_timer(1.0, self._retry, clock=self.steady)
            self.create_timer(1.0, self._status, clock=self.steady)
        except BaseException:
            # a stop (or an error) while the node is still being built: the file
            # exists already, so finish it rather than leave it without a footer
            self.writer.close()
            raise
        announce(self, f"recording {len(self.subs)} topic(s) to {output}")

    def _resolve(self, topic: str) -> str:
        """The topic's full name; a name ROS refuses is bad input (one line, exit 2)."""
        try:
            return self.resolve_topic_name(topic)
        except RuntimeError as e:            # rclpy's RCLError
            reason = str(e).split("failed to resolve name: ", 1)[-1].split(", at /")[0]
            raise ParameterError("topics", topic, f"a valid ROS topic name ({reason})") \
                from None

    def _subscribe(self, topic: str) -> None:
        resolved = self._resolve(topic)
        if self.bus is not None and self.bus.serves(self, resolved):
            self.bus.subscribe(resolved, lambda msg, pub, data:
                               self._on_local(resolved, msg, pub, data))
            self.subs[resolved] = "local"
            return
        known = _known(topic)
        if known is None:
            # an unknown topic: find its type in the graph (retried every second)
            types = dict(self.get_topic_names_and_types()).get(resolved)
            if not types:
                if topic not in self._pending:
                    self._pending.append(topic)
                return
            cls, qos, type_name = message_class(types[0]), QoSProfile(depth=RECORD_DEPTH), \
                types[0]
        else:
            cls, qos, type_name = known

        def on_msg(data: bytes, info: dict[str, int]) -> None:
            self._on_msg(resolved, type_name, data, info, qos)
        # rclpy calls a callback that takes two arguments with (data, message info), a
        # form its annotation of create_subscription (one argument) leaves out: hence Any
        callback: Any = on_msg
        self.create_subscription(cls, resolved, callback, qos, raw=True)
        self.subs[resolved] = "dds"
        if topic in self._pending:
            self._pending.remove(topic)

    def _retry(self) -> None:
        for t in list(self._pending):
            self._subscribe(t)

    def _on_local(self, topic: str, msg: Any, pub: TeePublisher, data: bytes) -> None:
        if self._closed:
            return
        if topic not in self.writer.channels:
            self.writer.add_channel(topic, _type_name(type(msg)), offered_qos([pub.qos_profile]))
        now = time.time_ns()
        self._account(topic, msg)
        self._write(topic, data, now, now)

    def _on_msg(self, topic: str, type_name: str, data: bytes, info: dict[str, int],
                qos: QoSProfile) -> None:
        if self._closed:
            return
        if topic not in self.writer.channels:
            profiles = [p.qos_profile for p in self.get_publishers_info_by_topic(topic)]
            self.writer.add_channel(topic, type_name, offered_qos(profiles or [qos]))
        recv = info.get("received_timestamp") or time.time_ns()
        src = info.get("source_timestamp") or recv
        if topic == self._vib:
            # every block: the stamp and width from the first bytes, not a deserialisation
            head = cdr_stamp_and_width(data)
            if head is not None:
                self._last_vib_stamp = head[0]
                self.account.block(*head)
        elif topic in (self._cond, self._end):
            self._account(topic, deserialize_message(data, PointCloud2))
        self._write(topic, data, recv, src)
        if topic == self._vib and self.flow is not None:
            self.flow.processed(self._last_vib_stamp)

    def _account(self, topic: str, msg: Any) -> None:
        if topic == self._vib:
            self._last_vib_stamp = stamp_to_ns(msg.header.stamp)
            self.account.block(self._last_vib_stamp, msg.width)
        elif topic == self._cond:
            self.account.condition(read_columns(msg))
        elif topic == self._end:
            self.account.end(read_columns(msg))

    def _write(self, topic: str, data: bytes, recv: int, src: int) -> None:
        try:
            self.writer.write(topic, data, recv, src)
        except GearSimError as e:
            self.failed = str(e)
            self.get_logger().error(f"recording stopped: {e}")
            self.close()
            self.context.try_shutdown()

    def _status(self) -> None:
        values = {"file": ", ".join(str(p) for p in self.writer.files) or self.output,
                  "messages": self.writer.total, "blocks": self.account.blocks,
                  "gaps": self.account.gaps.gaps, "missing_samples": self.account.missing}
        values.update({f"count {t}": n for t, n in self.writer.counts.items()})
        pend = f"; waiting for {', '.join(self._pending)}" if self._pending else ""
        level = "OK" if self.account.complete else "WARN"
        st = status(f"{self.get_name()}: recording", "gearbox", level,
                    f"{self.account.describe()}, {self.writer.total} messages in "
                    f"{self.output}{pend}", values)
        self.pub_diag.publish(diagnostic_array(self, [st]))

    def abandon(self) -> int:
        """Another node of the process refused its input before anything ran:
        remove the file this recorder created if it holds nothing."""
        self._closed = True
        self.writer.close()
        if self.writer.total == 0:
            for f in self.writer.files:
                f.unlink(missing_ok=True)
        return 2

    def close(self) -> int:
        """Finish the file; called on shutdown (Ctrl-C, SIGTERM) and on errors.
        Returns the exit code: 0, INCOMPLETE (3) when a block between the first
        and the last (or the announced end) is missing, 2 when writing failed."""
        if not self._closed:
            self._closed = True
            self.writer.close()
            a = self.account
            if self._no_stream:
                verdict = (f"FAILED, no stream arrived on {self._vib} (no simulator or "
                           "replay was publishing, or it stopped before its first block)")
            else:
                verdict = "complete" if a.complete else "INCOMPLETE"
            print(f"recorder: {a.describe()}: recording {verdict}; {self.writer.total} "
                  "messages written to " + ", ".join(str(p) for p in self.writer.files),
                  file=sys.stderr)
        if self.failed:
            return 2
        return 0 if self.account.complete and not self._no_stream else INCOMPLETE

    @property
    def _no_stream(self) -> bool:
        """The vibration stream is among the topics and not one block of it came."""
        return self._vib in self.subs and self.account.blocks == 0


def _type_name(cls: type) -> str:
    mod = cls.__module__.split(".")
    return f"{mod[0]}/msg/{cls.__name__}"


def main(argv: Sequence[str] | None = None) -> int:
    return node_main("recorder", [RecorderNode], argv)


if __name__ == "__main__":
    sys.exit(main())
