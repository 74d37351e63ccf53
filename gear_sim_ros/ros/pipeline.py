"""The monitoring pipeline in one process: simulator -> diagnostics (-> recorder).

Each node is also runnable alone (``simulator``, ``diagnostics``...). Here
they share one executor (single-threaded: see :func:`.simulator_node.run`
for why not rclpy's MultiThreadedExecutor); Ctrl-C or SIGTERM ends the
process cleanly (the recorder, when present, finishes its file first).
"""

from __future__ import annotations

import sys

from rclpy.parameter import Parameter

from .diagnostics_node import DiagnosticsNode
from .recorder_node import RecorderNode
from .runner import node_main
from .simulator_node import SimulatorNode


def node_factories(record: bool = True):
    # the simulator holds its stream until the in-process consumers are matched,
    # so neither the diagnostics nor the recording misses the first block
    consumers = 2 if record else 1
    sim = lambda: SimulatorNode(parameter_overrides=[  # noqa: E731
        Parameter("wait_for_subscribers", value=consumers)])
    return [sim, DiagnosticsNode] + ([RecorderNode] if record else [])


def main(argv=None):
    argv = list(argv if argv is not None else sys.argv)
    record = "--no-record" not in argv
    argv = [a for a in argv if a != "--no-record"]
    return node_main("pipeline", node_factories(record), argv)


if __name__ == "__main__":
    sys.exit(main())
