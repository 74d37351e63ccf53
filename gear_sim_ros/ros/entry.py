"""Entry points of the ROS executables (``ros2 run gear_sim_ros <exe>``).

Deliberately light: the signal handlers of :mod:`gear_sim_ros.stopping` are
installed before rclpy and numba are imported (seconds on a slow machine),
so a Ctrl-C during start-up ends the process quietly instead of with an
import traceback.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Sequence


def _node(module: str) -> Callable[..., int]:
    def main(argv: Sequence[str] | None = None) -> int:
        from .. import stopping
        stopping.install()
        mod = importlib.import_module(module)
        return mod.main(argv)
    return main


simulator = _node("gear_sim_ros.ros.simulator_node")
diagnostics = _node("gear_sim_ros.ros.diagnostics_node")
pipeline = _node("gear_sim_ros.ros.pipeline")
recorder = _node("gear_sim_ros.ros.recorder_node")
replay = _node("gear_sim_ros.ros.replay_node")
detector = _node("gear_sim_ros.ros.detector")
view = _node("gear_sim_ros.ros.view")

if __name__ == "__main__":
    sys.exit(_node(f"gear_sim_ros.ros.{sys.argv.pop(1)}")())
