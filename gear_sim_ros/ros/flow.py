"""Application-level flow control between processes (see :mod:`gear_sim_ros.flow_window`).

A consumer of a block stream (diagnostics, recorder, or a user's detector
that opts in) publishes acknowledgements on ``<stream topic>/ack``: a
one-row table (PointCloud2 convention) whose ``header.stamp`` is the stamp of
the newest block it has processed, ``header.frame_id`` the consumer's fully
qualified node name followed by ``#`` and an id of the consumer in its
process (so two consumers that share a node name stay apart), and column
``blocks`` the number it has processed
(0: hello, nothing yet). It sends one every ``every`` blocks and a heartbeat
every second, so a producer started later learns of it within a second.

A producer (simulator, replay) publishes a block only while it is fewer than
:data:`~.qos.FLOW_WINDOW` blocks ahead of the slowest consumer it has heard
of. A consumer that leaves the ROS graph (its ack publisher is gone and it
has been silent for 2 s) is dropped, so a crashed consumer cannot stall the
stream for good.
"""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks
from sensor_msgs.msg import PointCloud2

from ..flow_window import FlowWindow
from ..table import read_columns, stamp_to_ns
from ..topics import ack_topic
from .messages import table_msg
from .qos import FLOW_QOS, FLOW_WINDOW

if TYPE_CHECKING:
    from rclpy.node import Node


def _fqn(namespace: str, name: str) -> str:
    return namespace.rstrip("/") + "/" + name


class FlowProducer:
    """The producer's side of flow control: hears the consumers' acknowledgements and says
    whether one more block may go out (the simulator's and the replay's)."""
    def __init__(self, node: Node, stream_topic: str, window: int = FLOW_WINDOW) -> None:
        self.node = node
        self.window = FlowWindow(window)
        self.topic = ack_topic(node.resolve_topic_name(stream_topic))
        self._last_heard: dict[str, float] = {}
        node.create_subscription(PointCloud2, self.topic, self._on_ack, FLOW_QOS)
        node.create_timer(1.0, self._check_graph, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_ack(self, msg: Any) -> None:
        name = msg.header.frame_id
        self._last_heard[name] = time.monotonic()
        blocks = read_columns(msg).get("blocks", np.zeros(1))[0]
        if blocks <= 0:
            self.window.hello(name)
        else:
            self.window.ack(name, stamp_to_ns(msg.header.stamp))

    def _check_graph(self) -> None:
        if not self.window.consumers:
            return
        alive = {_fqn(i.node_namespace, i.node_name)
                 for i in self.node.get_publishers_info_by_topic(self.topic)}
        now = time.monotonic()
        for name in list(self.window.consumers):
            node_name = name.split("#", 1)[0]
            if node_name not in alive and now - self._last_heard.get(name, 0.0) > 2.0:
                self.window.drop(name)
                self.node.get_logger().warning(
                    f"flow control: consumer {name} left the graph; the stream no longer "
                    "waits for it")

    def shutdown_when_drained(self, timeout_s: float = 5.0) -> None:
        """End the node's context once every consumer has acknowledged the tail of
        the stream, or after ``timeout_s`` (a consumer that stopped answering)."""
        deadline = time.monotonic() + timeout_s

        def check() -> None:
            if self.window.behind()[1] == 0 or time.monotonic() > deadline:
                self.node.context.try_shutdown()
        self.node.create_timer(0.05, check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def sent(self, stamp_ns: int) -> None:
        """Register a published block by its stamp [ns]."""
        self.window.sent(stamp_ns)

    def may_send(self) -> bool:
        """True if one more block may be published now."""
        return self.window.may_send()

    def behind(self) -> tuple[str | None, int]:
        """The slowest consumer and how many published blocks it has not acknowledged."""
        return self.window.behind()


class FlowConsumer:
    """A consumer's side of flow control: acknowledges the blocks its node has processed, so
    that the producer waits for it (call :meth:`processed` after each block)."""
    def __init__(self, node: Node, stream_topic: str, every: int = 4) -> None:
        self.node = node
        # the node's name for the graph check, and something of this process:
        # two consumers that share a node name must not share one place in the window
        self.name = f"{node.get_fully_qualified_name()}#{os.getpid()}.{id(self):x}"
        self.every = max(1, int(every))
        self.blocks = 0
        self._stamp = 0
        # a producer that appears hears from us as soon as the link is up, not
        # only at the next heartbeat: it must know us before it runs far ahead
        def matched(info: Any) -> None:
            # info: rclpy's QoSPublisherMatchedInfo, a C type that has no Python types
            if info.current_count_change > 0:
                self._send()
        events = PublisherEventCallbacks(matched=matched)
        self.pub = node.create_publisher(PointCloud2, ack_topic(
            node.resolve_topic_name(stream_topic)), FLOW_QOS, event_callbacks=events)
        node.create_timer(1.0, self._send, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def processed(self, stamp_ns: int) -> None:
        """Call after a block has been fully handled (written, analysed)."""
        self.blocks += 1
        self._stamp = int(stamp_ns)
        if self.blocks % self.every == 0:
            self._send()

    def _send(self) -> None:
        self.pub.publish(table_msg({"blocks": np.array([self.blocks], np.float64)},
                                   self._stamp, self.name))
