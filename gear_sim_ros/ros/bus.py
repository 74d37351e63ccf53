"""Lossless hand-over between nodes of one process, beside DDS.

Inside one process on a single-threaded executor, DDS cannot be lossless: a
burst of publishes fills the subscriber's queue before the executor, which
drains one message per subscription and turn, gets to it, and a publish
that blocked waiting for that subscriber could never be relieved. The
pipeline's nodes therefore hand every message to the consumers in the same
process directly, synchronously, as well as publishing it for everyone else.
A slow consumer then slows the producer (backpressure) instead of losing
data.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

from rclpy.serialization import serialize_message

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.qos import QoSProfile


class LocalBus:
    """Topic (resolved name) -> callbacks ``cb(msg, publisher, data)`` in this process:
    ``data`` is the message serialised (CDR), as it went out on DDS. A callback
    must not keep ``msg`` beyond the call (copy what it needs)."""

    def __init__(self, topics: Iterable[str] = ()) -> None:
        #: names (as the nodes give them, relative or absolute) of the topics that
        #: nodes of this process publish and hand over here: their consumers in
        #: the process take them from the bus, not from DDS
        self.topics = set(topics)
        self._subs: defaultdict[str, list[Callable[[Any, TeePublisher, bytes], None]]] = \
            defaultdict(list)

    def serves(self, node: Node, topic: str) -> bool:
        """True if ``topic`` (resolved by ``node``) is handed over on this bus."""
        resolved = node.resolve_topic_name(topic)
        return any(node.resolve_topic_name(t) == resolved for t in self.topics)

    def subscribe(self, topic: str,
                  callback: Callable[[Any, TeePublisher, bytes], None]) -> None:
        self._subs[topic].append(callback)

    def deliver(self, topic: str, msg: Any, publisher: TeePublisher, data: bytes) -> None:
        for cb in self._subs.get(topic, ()):
            cb(msg, publisher, data)

    def count(self, topic: str) -> int:
        return len(self._subs.get(topic, ()))


class TeePublisher:
    """An rclpy publisher that also hands each message to the process's bus."""

    def __init__(self, node: Node, msg_type: type, topic: str, qos: QoSProfile,
                 bus: LocalBus | None = None) -> None:
        self.pub = node.create_publisher(msg_type, topic, qos)
        self.msg_type = msg_type
        self.topic_name = self.pub.topic_name
        self.qos_profile = self.pub.qos_profile
        self.bus = bus

    def publish(self, msg: Any) -> None:
        if self.bus is None or not self.bus.count(self.topic_name):
            self.pub.publish(msg)
            return
        # serialised once: DDS takes the bytes, and a recorder in this process
        # writes the same bytes instead of serialising the message again
        data = serialize_message(msg)
        self.pub.publish(data)
        self.bus.deliver(self.topic_name, msg, self, data)

    def get_subscription_count(self) -> int:
        local = self.bus.count(self.topic_name) if self.bus is not None else 0
        return self.pub.get_subscription_count() + local
