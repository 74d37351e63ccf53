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

import argparse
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


def node_factories(record: bool = True, bus: LocalBus | None = None,
                   view: argparse.Namespace | None = None) -> list[Callable[[], Node]]:
    """The pipeline's nodes; ``view`` (``view_host``, ``view_port``, ``view_channel``)
    adds the live view (:mod:`.view`)."""
    from .diagnostics_node import DiagnosticsNode
    from .recorder_node import RecorderNode
    from .simulator_node import SimulatorNode
    bus = bus or LocalBus(LOCAL_TOPICS)
    viewer: list[Callable[[], Node]] = []
    if view is not None:
        from .view import ViewerNode
        viewer = [lambda: ViewerNode(bus, view.view_host, view.view_port, view.view_channel)]
    # the cheap checks first: the live view's port, the diagnostics' parameters, then
    # the recorder's output (created now), and only then the simulator, which settles
    return viewer + [lambda: DiagnosticsNode(bus=bus)] + (
        [lambda: RecorderNode(bus=bus)] if record else []) + [lambda: SimulatorNode(bus=bus)]


def own_options(argv: list[str], prog: str) -> tuple[argparse.Namespace, list[str]]:
    """The pipeline's options before ``--ros-args``: ``--no-record`` and the live view's;
    returns them and ``argv`` without them (a bad value: one line and exit 2)."""
    from ..cli_parser import OneLineParser
    from .help import add_view_options, check_view_options
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    p = OneLineParser(prog=prog, add_help=False)
    p.add_argument("--no-record", action="store_true")
    add_view_options(p)
    ns, rest = p.parse_known_args(argv[1:cut])
    check_view_options(p, ns)
    return ns, argv[:1] + rest + argv[cut:]


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(argv if argv is not None else sys.argv)
    opts, argv = own_options(argv, "gear-sim pipeline")
    return node_main("pipeline", node_factories(not opts.no_record,
                                                view=opts if opts.view else None), argv)


if __name__ == "__main__":
    sys.exit(main())
