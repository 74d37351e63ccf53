"""QoS of the package's topics: one place, so that every node agrees.

The sample streams are RELIABLE + KEEP_LAST. KEEP_LAST alone does not make
them lossless: a subscriber that falls more than ``depth`` messages behind
silently loses the oldest (the writer overwrites unacknowledged samples).
Our own consumers are lossless by flow control instead (:mod:`.flow`): they
acknowledge what they have processed and the producer never runs more than
``FLOW_WINDOW`` blocks ahead of the slowest, well inside ``depth``. KEEP_ALL
would make ``publish`` block (and then fail) on any slow subscriber, which
would let an unknown subscriber stall the stream; KEEP_LAST cannot.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: how many blocks a producer may run ahead of the slowest acknowledging consumer
FLOW_WINDOW = 32
#: depth of the sample streams: far more than FLOW_WINDOW, so neither the
#: writer's history nor a flow-controlled reader's queue can overflow
STREAM_DEPTH = 200

#: the sample streams (vibration, ground truth)
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
#: the operating condition, latched with its history: several changes can go out
#: in one burst of blocks, and with depth 1 a reader would only get the last of
#: them (a label lost); a late subscriber gets the changes so far, in order
CONDITION_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: latched one-row tables (end of stream): a late subscriber gets the last
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: /clock as rclcpp publishes it
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT)
#: acknowledgements of consumers: each carries everything up to its stamp, so
#: only the newest matters
FLOW_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: indicators and diagnostics (low rate)
EVENTS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
