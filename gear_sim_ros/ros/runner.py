"""Starting and stopping nodes: one place for every executable's main()."""

from __future__ import annotations

import sys

import rclpy

from ..errors import GearSimError


def run(node_factories, argv=None, prog="gear_sim_ros"):
    """Init rclpy, build the nodes, spin them, and shut down cleanly on Ctrl-C or
    SIGTERM (each node's ``close()`` runs first, so a recorder finishes its
    file). Returns an exit code.

    One single-threaded executor serves all nodes: rclpy's
    MultiThreadedExecutor busy-spins while a timer callback runs (rclpy issue
    #1223) and starved the simulator to a few per cent of real time here; the
    callbacks hold the GIL anyway, so threads would not run them in parallel.
    """
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    rclpy.init(args=argv)
    nodes = []
    code = 0
    executor = SingleThreadedExecutor()
    try:
        for make in node_factories:
            nodes.append(make())
            executor.add_node(nodes[-1])
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except GearSimError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        code = 2
    except (rclpy.exceptions.InvalidParameterValueException,
            rclpy.exceptions.ParameterException) as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        code = 2
    except Exception:
        # Ctrl-C / SIGTERM shut the context down while a callback was publishing:
        # its "context is invalid" error is part of the shutdown, not a failure
        if rclpy.ok():
            raise
    finally:
        executor.shutdown(timeout_sec=1.0)
        for n in reversed(nodes):
            close = getattr(n, "close", None)
            if close:
                close()
            n.destroy_node()
        rclpy.try_shutdown()
    return code


def node_main(name: str, node_factories, argv=None) -> int:
    """``main()`` of a ROS executable: ``--help`` (before ``--ros-args``) prints
    the node's parameters; otherwise the nodes run until Ctrl-C or SIGTERM."""
    argv = list(argv if argv is not None else sys.argv)
    from ..cli import node_help, split_ros_args
    own, _ros = split_ros_args(argv[1:])
    if any(a in ("-h", "--help") for a in own):
        print(node_help(name))
        return 0
    return run(node_factories, argv, prog=name)
