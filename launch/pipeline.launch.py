"""The monitoring pipeline as three processes: simulator, diagnostics, recorder.

For a full ROS 2 install (``launch`` and ``launch_ros`` are not on PyPI)::

    ros2 launch gear_sim_ros pipeline.launch.py output:=run.mcap duration_s:=30.0 \\
        scenario_file:=/path/to/demo_scenario.yaml [overwrite:=true]

The same nodes as ``ros2 run gear_sim_ros pipeline``, each in its own process
and talking over DDS (the diagnostics and the recorder acknowledge the blocks
they have taken, which holds the simulator back when they fall behind). The
simulator holds its stream until both have subscribed; when it stops
(``duration_s`` reached, after its consumers have taken the last block) the
launch shuts the other two down after a short grace period, in which the
recorder takes what is still in flight on the other topics and finishes its
file.

A node that fails (bad input: exit 2; the recorder's incomplete or empty
recording: exit 3) ends the whole launch with an error naming it, and
``ros2 launch`` exits 1.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, Shutdown, TimerAction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from launch import LaunchDescription

PACKAGE = "gear_sim_ros"
#: wall seconds the diagnostics and recorder keep running after the simulator stops
GRACE_S = 2.0


class NodeFailed(RuntimeError):
    """Raised in a node's exit handler: launch logs it, shuts everything down and exits 1."""


def fail_on_error(name):
    """on_exit of a node: an exit code other than 0 ends the launch with an error."""
    def on_exit(event, _context):
        if event.returncode != 0:
            raise NodeFailed(f"{name} exited with code {event.returncode} (its last lines "
                             "above say why): the launch stops")
        return None
    return on_exit


def simulator_exit(event, context):
    """The simulator's on_exit: an error ends the launch at once; a finished stream
    ends it after the grace period, in which the recorder finishes its file."""
    fail_on_error("the simulator")(event, context)
    return [TimerAction(period=GRACE_S, actions=[Shutdown(reason="the simulator stopped")])]


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory(PACKAGE), "config",
                                  "gear_sim.yaml")
    params_file = LaunchConfiguration("params_file")
    # strings stay strings (an empty one would read as YAML null), the duration a float
    output = ParameterValue(LaunchConfiguration("output"), value_type=str)
    scenario_file = ParameterValue(LaunchConfiguration("scenario_file"), value_type=str)
    duration_s = ParameterValue(LaunchConfiguration("duration_s"), value_type=float)
    overwrite = ParameterValue(LaunchConfiguration("overwrite"), value_type=bool)
    return LaunchDescription([
        DeclareLaunchArgument(
            "params_file", default_value=default_params,
            description="ROS parameters file (node sections gear_simulator, gear_diagnostics, "
                        "gear_recorder); default: the package's config/gear_sim.yaml"),
        DeclareLaunchArgument(
            "output", default_value="",
            description="the recorder's MCAP file (empty: gear_sim_<date>_<time>.mcap in the "
                        "working directory)"),
        DeclareLaunchArgument(
            "overwrite", default_value="false",
            description="replace the recorder's output file if it exists (true or false)"),
        DeclareLaunchArgument(
            "duration_s", default_value="0.0",
            description="simulated seconds to stream, then everything stops (0: until Ctrl-C)"),
        DeclareLaunchArgument(
            "scenario_file", default_value="",
            description="YAML file of scheduled condition changes (empty: none)"),
        Node(
            package=PACKAGE, executable="simulator", name="gear_simulator",
            parameters=[params_file, {
                "duration_s": duration_s,
                "scenario_file": scenario_file,
                # hold the stream until the diagnostics and the recorder subscribe
                "wait_for_subscribers": 2,
            }],
            output="screen", on_exit=simulator_exit),
        Node(
            package=PACKAGE, executable="diagnostics", name="gear_diagnostics",
            parameters=[params_file],
            output="screen", on_exit=fail_on_error("the diagnostics")),
        Node(
            package=PACKAGE, executable="recorder", name="gear_recorder",
            parameters=[params_file, {"output": output, "overwrite": overwrite}],
            output="screen", on_exit=fail_on_error("the recorder")),
    ])
