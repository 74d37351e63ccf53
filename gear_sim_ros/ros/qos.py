"""rclpy QoS profiles of the package's topics, from the plain ones of the topic registry.

Every node builds its publishers and subscriptions with these; what each profile
is for, and why, is said in :mod:`gear_sim_ros.topics`.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .. import topics as T
from ..topics import FLOW_WINDOW, STREAM_DEPTH

__all__ = ["CLOCK_QOS", "CONDITION_QOS", "EVENTS_QOS", "FLOW_QOS", "FLOW_WINDOW",
           "LATCHED_QOS", "STREAM_DEPTH", "STREAM_QOS", "profile", "qos_of"]


def profile(q: T.QoS) -> QoSProfile:
    """The rclpy profile of a registry QoS."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST if q.history == "keep_last" else HistoryPolicy.KEEP_ALL,
        depth=q.depth,
        reliability=ReliabilityPolicy.RELIABLE if q.reliability == "reliable"
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if q.durability == "transient_local"
        else DurabilityPolicy.VOLATILE)


def qos_of(topic: T.Topic) -> QoSProfile:
    """The profile a topic is published and subscribed with."""
    return profile(topic.qos)


STREAM_QOS = profile(T.STREAM)
CONDITION_QOS = profile(T.CONDITION)
LATCHED_QOS = profile(T.LATCHED)
CLOCK_QOS = profile(T.CLOCK)
FLOW_QOS = profile(T.FLOW)
EVENTS_QOS = profile(T.EVENTS)
