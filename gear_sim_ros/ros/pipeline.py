"""The monitoring pipeline in one process: simulator -> diagnostics (-> recorder).

Each node is also runnable alone (``simulator``, ``diagnostics``...). Here
they share one executor (single-threaded: see :func:`.runner.run` for why
not rclpy's MultiThreadedExecutor) and one :class:`~.bus.LocalBus`: every
message a node publishes is also handed to the others directly, so the
diagnostics and the recording get every block (lossless by construction);
a slow consumer slows the stream instead (it falls behind wall time and
says so). Ctrl-C or SIGTERM ends the process cleanly (the recorder, when
present, finishes its file first); exit 3 if the recording is incomplete.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from .. import topics as T
from .bus import LocalBus
from .runner import node_main

if TYPE_CHECKING:
    from rclpy.node import Node

#: what the nodes of the pipeline publish, handed over in the process
LOCAL_TOPICS = tuple(t.name for t in T.PIPELINE_TOPICS)


def node_factories(record: bool = True,
                   bus: LocalBus | None = None) -> list[Callable[[], Node]]:
    from .diagnostics_node import DiagnosticsNode
    from .recorder_node import RecorderNode
    from .simulator_node import SimulatorNode
    bus = bus or LocalBus(LOCAL_TOPICS)
    # the cheap checks first: the diagnostics' parameters, then the recorder's
    # output (created now), and only then the simulator, which settles
    return [lambda: DiagnosticsNode(bus=bus)] + (
        [lambda: RecorderNode(bus=bus)] if record else []) + [lambda: SimulatorNode(bus=bus)]


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(argv if argv is not None else sys.argv)
    record = "--no-record" not in argv
    argv = [a for a in argv if a != "--no-record"]
    return node_main("pipeline", node_factories(record), argv)


if __name__ == "__main__":
    sys.exit(main())
