"""Starting and stopping nodes: one place for every executable's main()."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING, NoReturn

import rclpy

from .. import stopping
from ..errors import GearSimError

if TYPE_CHECKING:
    from rclpy.node import Node

#: start-up lines of nodes being built: held until every node of the process is
#: built, so that bad input to the last one is the only line printed
_held: list[tuple[Node, str]] | None = None


def announce(node: Node, text: str) -> None:
    """Log a node's start-up line, once every node of the process has been built."""
    if _held is None:
        node.get_logger().info(text)
    else:
        _held.append((node, text))


def _one_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return text[0] if text else type(e).__name__


def run(node_factories: Iterable[Callable[[], Node]], argv: list[str] | None = None,
        prog: str = "gear_sim_ros") -> int:
    """Init rclpy, build the nodes, spin them, and shut down cleanly on Ctrl-C or
    SIGTERM (each node's ``close()`` runs first, so a recorder finishes its
    file). Returns an exit code: 0, 2 for bad input (one line on stderr), or
    the largest code a node's ``close()`` returns (the recorder's 3 for an
    incomplete recording).

    One single-threaded executor serves all nodes: rclpy's
    MultiThreadedExecutor busy-spins while a timer callback runs (rclpy issue
    #1223) and starved the simulator to a few per cent of real time here; the
    callbacks hold the GIL anyway, so threads would not run them in parallel.
    """
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    stopping.install()          # idempotent; the entry points install it earlier
    if stopping.requested():    # Ctrl-C during the imports: nothing started, nothing to do
        return 0
    try:
        rclpy.init(args=argv)
    except Exception as e:      # e.g. a missing or malformed --params-file: rcl's message
        print(f"{prog}: error: {_rcl_reason(e)}", file=sys.stderr)
        return 2
    global _held
    nodes: list[Node] = []
    code = 0
    executor = SingleThreadedExecutor()
    try:
        _held = []
        for make in node_factories:
            if stopping.requested():
                break
            nodes.append(make())
            executor.add_node(nodes[-1])
        held, _held = _held, None
        for node, text in held:
            node.get_logger().info(text)
        if not stopping.requested():
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except GearSimError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        code = 2
    except rclpy.exceptions.ParameterException as e:
        print(f"{prog}: error: {_one_line(e)}", file=sys.stderr)
        code = 2
    except Exception:
        # a signal shut the context down while a node was being built or a
        # callback was publishing: its "context is invalid" error is part of the
        # stop, not a failure
        if rclpy.ok() and not stopping.requested():
            raise
    finally:
        _held = None
        with contextlib.suppress(Exception):
            executor.shutdown(timeout_sec=1.0)
        for n in reversed(nodes):
            # after bad input nothing ran: a node may take back what it made
            close = getattr(n, "abandon", None) if code == 2 else None
            close = close or getattr(n, "close", None)
            if close:
                c = close()
                code = max(code, c or 0)
            with contextlib.suppress(Exception):
                n.destroy_node()
        rclpy.try_shutdown()
    return code


def _rcl_reason(e: Exception) -> str:
    """rcl's argument errors carry a trail of C source locations; keep what says why."""
    import re
    text = " ".join(x.strip() for x in str(e).splitlines() if x.strip())
    text = re.sub(r",? at /\S+:\d+", "", text)
    return text.strip(" ,") or type(e).__name__


def node_main(name: str, node_factories: Iterable[Callable[[], Node]],
              argv: Sequence[str] | None = None) -> int:
    """``main()`` of a ROS executable: ``--help`` (before ``--ros-args``) prints
    the node's parameters; otherwise the nodes run until Ctrl-C or SIGTERM.

    The process ends with ``os._exit`` once every node is closed and the
    output is flushed: interpreter finalisation after an rclpy shutdown can
    crash in the DDS layer's destructors (see the docs, guarantees: stopping), and by then
    there is nothing left to do that it could lose.
    """
    argv = list(argv if argv is not None else sys.argv)
    own = own_args(argv, name)
    if any(a in ("-h", "--help") for a in own):
        from .help import node_help
        print(node_help(name))
        return 0
    code = run(node_factories, argv, prog=name)
    exit_now(code)
    return code


def own_args(argv: list[str], prog: str) -> list[str]:
    """The arguments of ``argv`` (after the program name) that are not ROS arguments;
    a missing or malformed ``--params-file``, or a bad ``-p``, ends the process with
    one line and exit 2."""
    from rclpy.utilities import remove_ros_args
    try:
        return remove_ros_args(argv)[1:]
    except Exception as e:
        print(f"{prog}: error: {_rcl_reason(e)}", file=sys.stderr)
        exit_now(2)


def exit_now(code: int) -> NoReturn:
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
