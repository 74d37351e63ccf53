"""The monitoring pipeline in one process: simulator -> diagnostics (-> recorder).

Each node is also runnable alone (``simulator``, ``diagnostics``...). Here
they share one executor (single-threaded: see :func:`.simulator_node.run`
for why not rclpy's MultiThreadedExecutor); Ctrl-C or SIGTERM ends the
process cleanly (the recorder, when present, finishes its file first).
"""

from __future__ import annotations

import sys

from .diagnostics_node import DiagnosticsNode
from .simulator_node import SimulatorNode, run


def node_factories():
    return [SimulatorNode, DiagnosticsNode]


def main(argv=None):
    return run(node_factories(), argv if argv is not None else sys.argv, prog="pipeline")


if __name__ == "__main__":
    sys.exit(main())
