"""Replay node: publish a recording's topics again with their original timing.

``gear-sim replay FILE [--rate R] [--start S] [--loop] [--topics T ...]``
(ROS: ``ros2 run gear_sim_ros replay FILE ...``). Messages are published as
recorded (serialised bytes, no re-encoding) on their recorded topics, with
the QoS their publishers offered, paced on the wall clock by their log time
divided by the rate. The recording's own /clock goes out with them, so nodes
with ``use_sim_time`` follow it. The diagnostics node (or any algorithm)
then runs on the recording as it did on the live simulator.

Nothing is published before the consumers are there: every publisher is
created at start, and the first message waits (at most :data:`WAIT_MAX_S`)
until the flow-controlled consumers already in the graph (those with an
acknowledgement publisher: the diagnostics, the recorder, a detector built on
:class:`~.flow.FlowConsumer`) have subscribed and said hello, or, with
``--wait-for N``, until N subscribers of the vibration topic have matched.
"""

from __future__ import annotations

import itertools
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, BinaryIO

import yaml
from mcap.reader import make_reader
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .. import topics as T
from ..recording.errors import RecordingError
from ..recording.reader import topics as recording_topics
from .flow import FlowProducer
from .help import START_GRACE_S as GRACE_S
from .help import START_WAIT_MAX_S as WAIT_MAX_S
from .help import replay_parser
from .messages import cdr_stamp_ns, message_class
from .qos import STREAM_DEPTH
from .runner import exit_now, own_args, run

if TYPE_CHECKING:
    import argparse

    from mcap.records import Channel, Message, Schema
    from rclpy.publisher import Publisher

    #: an item of the MCAP reader's iter_messages
    _Item = tuple[Schema | None, Channel, Message]

#: the fastest replay (1000 x real time: a 30 s recording in 30 ms)
MAX_RATE = 1000.0
#: wall seconds given to DDS discovery before the flow-controlled consumers in the graph
#: are counted: a new participant learns of one already running from that one's periodic
#: announcement (Fast DDS sends one every 3 s by default), measured here at 0.02 to 2.3 s
DISCOVERY_S = 3.5
#: wall seconds between two graph queries while waiting
GRAPH_QUERY_S = 0.1


def qos_from_metadata(text: str) -> QoSProfile:
    try:
        prof = (yaml.safe_load(text) or [{}])[0]
    except yaml.YAMLError:
        prof = {}
    rel = str(prof.get("reliability", "reliable")).lower()
    dur = str(prof.get("durability", "volatile")).lower()
    # at least the simulator's stream depth: flow-controlled consumers never fall
    # that far behind, and the others get the margin a live stream gives them
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(int(prof.get("depth", 10) or 10), 10, STREAM_DEPTH),
        reliability=ReliabilityPolicy.BEST_EFFORT if rel in ("best_effort", "2")
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if dur in ("transient_local", "1")
        else DurabilityPolicy.VOLATILE)


class ReplayNode(Node):
    def __init__(self, path: str | os.PathLike[str], rate: float = 1.0, start_s: float = 0.0,
                 loop: bool = False, topic_names: Sequence[str] | None = None,
                 name: str = "gear_replay", shutdown_when_done: bool = True,
                 wait_for: int | None = None, wait_for_consumers: int = 0,
                 tap: Callable[[str, bytes], None] | None = None, **kwargs: Any) -> None:
        """``shutdown_when_done``: end the process's ROS context once every message is
        out and acknowledged (the ``replay`` executable); False leaves it to the caller.
        ``wait_for``: hold the first message until that many subscribers of the
        vibration topic have matched, and every flow-controlled consumer seen in the
        graph has said hello (at most WAIT_MAX_S); None (the default): as many as the
        flow-controlled consumers seen after DISCOVERY_S; 0: publish at once.
        ``wait_for_consumers``: besides, hold it until that many flow-controlled
        consumers have said hello, without a time limit (``gear-sim score --live``:
        nothing of a case may reach a detector before it listens). ``tap``: called with
        (topic, CDR bytes) of every message as it is published (the live view's)."""
        super().__init__(name, **kwargs)
        self.shutdown_when_done = shutdown_when_done
        self.tap = tap
        self.wait_for_consumers = int(wait_for_consumers)
        if wait_for is not None and (isinstance(wait_for, bool) or int(wait_for) != wait_for
                                     or not 0 <= wait_for <= 1000):
            raise RecordingError(f"--wait-for = {wait_for!r} is not allowed: an integer in "
                                 "[0, 1000] (0: start at once)")
        self.wait_for = None if wait_for is None else int(wait_for)
        if not (math.isfinite(rate) and 0 < rate <= MAX_RATE):
            raise RecordingError(f"--rate = {rate!r} is not allowed: must lie in (0, "
                                 f"{MAX_RATE:g}]")
        if not (math.isfinite(start_s) and start_s >= 0):
            raise RecordingError(f"--start = {start_s!r} is not allowed: a finite number >= 0")
        self.path, self.rate, self.start_s, self.loop = path, float(rate), float(start_s), loop
        available = recording_topics(path)          # validates the file (one-line errors)
        if topic_names:
            unknown = [t for t in topic_names if t not in available]
            if unknown:
                raise RecordingError(f"{path}: no topic {unknown[0]!r} in the recording; it "
                                     "has " + ", ".join(sorted(available)))
        self.topic_names = list(topic_names or available)
        if not self.topic_names:
            raise RecordingError(f"{path}: the recording has no topics")
        self.pubs: dict[str, Publisher] = {}
        self.published = 0
        self.loops = 0
        self._file: BinaryIO | None = None
        self._iter: Iterator[_Item] | None = None
        # consumers that acknowledge the vibration blocks (our diagnostics and
        # recorder, a user's detector) hold the replay back instead of losing data
        self.vib_topic = T.find(self.topic_names, T.VIBRATION)
        self.flow = FlowProducer(self, self.vib_topic) if self.vib_topic else None
        self._held_since: float | None = None
        self.held_s = 0.0
        self._open()
        self._t_created = time.monotonic()
        self._ready_at = None if self.wait_for != 0 or self.wait_for_consumers else \
            self._t_created
        self._said_waiting = False
        self._acks = (-1.0, 0)          # (when, count) of the last graph query
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(0.002, self._tick, clock=self.steady)
        waits = ("" if self.wait_for == 0 else
                 f"; waiting for {self.wait_for} subscriber(s) of {self.vib_topic}"
                 if self.wait_for else
                 "; waiting for the flow-controlled consumers in the graph")
        self.get_logger().info(
            f"replaying {path}: {', '.join(self.topic_names)} at rate {self.rate:g}"
            + (f" from {self.start_s:g} s" if self.start_s else "") + (", looping" if loop
                                                                     else "")
            + (waits if self.vib_topic else ""))
        self.done = False

    def _open(self) -> None:
        if self._file:
            self._file.close()
        self._file = open(self.path, "rb")  # noqa: SIM115 (closed by close(), or on a loop)
        reader = make_reader(self._file)
        summary = reader.get_summary()
        stats = summary.statistics if summary else None
        t0 = stats.message_start_time if stats else 0
        if stats and self.start_s > (stats.message_end_time - t0) / 1e9:
            raise RecordingError(
                f"--start = {self.start_s:g} is not allowed: {self.path} lasts "
                f"{(stats.message_end_time - t0) / 1e9:.1f} s (of recording time)")
        self._t0 = t0 + int(self.start_s * 1e9)
        # the condition in force at the start: the last one recorded before it
        # (it is latched; skipping it would leave a consumer without its labels)
        found = T.find(self.topic_names, T.CONDITION_TOPIC)
        cond = [found] if found else []
        preamble = []
        if self.start_s > 0 and cond:
            for item in make_reader(self._file).iter_messages(
                    topics=cond, ending_before=self._t0, log_time_order=True):
                preamble = [item]
        self._iter = itertools.chain(preamble, reader.iter_messages(
            topics=self.topic_names, starting_at=self._t0, log_time_order=True))
        self._wall0 = time.monotonic()
        self._next = next(self._iter, None)
        # every publisher now, before the first message: a subscriber can match them
        # while the replay waits for it (one created at its first message is unmatched)
        if summary is not None and not self.pubs:
            for ch in summary.channels.values():
                schema = summary.schemas.get(ch.schema_id)
                if ch.topic in self.topic_names and schema is not None:
                    self._publisher(schema, ch)

    def _publisher(self, schema: Schema | None, channel: Channel) -> Publisher:
        pub = self.pubs.get(channel.topic)
        if pub is None:
            assert schema is not None       # every channel of a ROS 2 recording has one
            cls = message_class(schema.name)
            pub = self.create_publisher(cls, channel.topic, qos_from_metadata(
                channel.metadata.get("offered_qos_profiles", "")))
            self.pubs[channel.topic] = pub
        return pub

    def _ack_publishers(self, now: float) -> int:
        """The flow-controlled consumers in the graph (their ack publishers), from a
        graph query at most every GRAPH_QUERY_S (the wait's ticks come every 2 ms)."""
        when, count = self._acks
        if now - when >= GRAPH_QUERY_S:
            assert self.flow is not None
            count = len(self.get_publishers_info_by_topic(self.flow.topic))
            self._acks = (now, count)
        return count

    def _consumers_ready(self, now: float) -> bool:
        """True once the replay may start: its consumers are there (see the module)."""
        if self._ready_at is not None:
            return now >= self._ready_at
        vib = self.pubs.get(self.vib_topic) if self.vib_topic else None
        if vib is None:                    # nothing to wait for
            self._ready_at = now
            return True
        assert self.flow is not None       # made with the vibration topic's publisher
        waited = now - self._t_created
        hellos = len(self.flow.window.consumers)
        if self.wait_for_consumers:        # score --live: no time limit
            ok = hellos >= self.wait_for_consumers and \
                vib.get_subscription_count() >= self.wait_for_consumers
        else:
            if self.wait_for is None and waited < DISCOVERY_S:
                return False
            acks = self._ack_publishers(now)
            need = max(acks, self.wait_for or 0)
            ok = hellos >= acks and vib.get_subscription_count() >= need
            if not ok and waited >= WAIT_MAX_S:
                self.get_logger().warning(
                    f"starting after {WAIT_MAX_S:g} s with {vib.get_subscription_count()} "
                    f"subscriber(s) of {self.vib_topic} ({hellos} of {acks} flow-controlled "
                    f"consumer(s) said hello; {need} expected)")
                ok = True
        if not ok:
            if not self._said_waiting and waited >= DISCOVERY_S + 1.0:
                self._said_waiting = True
                self.get_logger().info(f"waiting up to {WAIT_MAX_S:g} s for the consumers of "
                                       f"{self.vib_topic}")
            return False
        self._ready_at = now + GRACE_S
        return False

    def _tick(self) -> None:
        now = time.monotonic()
        if not self._consumers_ready(now):
            self._wall0 = now           # the recording's time starts when the replay does
            return
        assert self._iter is not None           # _open made it, with _next
        while self._next is not None:
            schema, channel, message = self._next
            due = self._wall0 + (message.log_time - self._t0) / 1e9 / self.rate
            if due > now:
                return
            is_block = channel.topic == self.vib_topic
            if is_block:
                assert self.flow is not None   # made for the vibration topic
                if not self.flow.may_send():
                    if self._held_since is None:
                        self._held_since = now
                    return
            if self._held_since is not None:
                # keep the recording's own pace after a hold: shift the schedule
                self._wall0 += now - self._held_since
                self.held_s += now - self._held_since
                self._held_since = None
            self._publisher(schema, channel).publish(bytes(message.data))
            if self.tap is not None:
                self.tap(channel.topic, bytes(message.data))
            if is_block:
                assert self.flow is not None   # made for the vibration topic
                stamp = cdr_stamp_ns(message.data)
                if stamp is not None:
                    self.flow.sent(stamp)
            self.published += 1
            self._next = next(self._iter, None)
        if self.loop:
            self.loops += 1
            self._open()
        elif not self.done:
            self.done = True
            self.get_logger().info(
                f"replay finished: {self.published} messages"
                + (f"; held back by consumers for {self.held_s:.1f} s" if self.held_s else ""))
            if not self.shutdown_when_done:
                return
            if self.flow is None:
                self.context.try_shutdown()
            else:   # consumers in other processes get up to 5 s to acknowledge the tail
                self.flow.shutdown_when_drained(5.0)

    def close(self) -> None:
        if self._file:
            self._file.close()
            self._file = None


def parse_args(argv: Sequence[str], prog: str = "gear-sim replay") -> argparse.Namespace:
    from .help import check_view_options
    p = replay_parser(prog)
    ns = p.parse_args(argv)
    check_view_options(p, ns)
    return ns


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    prog = "gear-sim replay" if argv and argv[0].startswith("gear-sim") else "replay"
    args = parse_args(own_args(argv, prog), prog)
    # rclpy.init reads only the --ros-args part of argv
    nodes: list[Callable[[], Node]] = []
    tap: Callable[[str, bytes], None] | None = None
    if args.view:
        from .view import ViewerNode
        viewer: list[ViewerNode] = []

        def make_viewer() -> Node:
            viewer.append(ViewerNode(None, args.view_host, args.view_port, args.view_channel))
            return viewer[0]

        def take(topic: str, data: bytes) -> None:
            viewer[0].take(topic, data)

        # the view first: a port in use is one line before anything is published
        nodes.append(make_viewer)
        tap = take
    nodes.append(lambda: ReplayNode(args.file, args.rate, args.start, args.loop, args.topics,
                                    wait_for=args.wait_for, tap=tap))
    code = run(nodes, argv, prog=prog)
    exit_now(code)
    return code


if __name__ == "__main__":
    sys.exit(main())
