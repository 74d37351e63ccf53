"""Configuration without ROS: the parameters file and scenario files.

* :mod:`.files`     the ROS 2 parameters file (``config/gear_sim.yaml``) into
  :class:`~gear_sim_ros.physics.model.ModelParams` and
  :class:`~gear_sim_ros.physics.model.Condition`;
* :mod:`.scenario`  condition changes scheduled in simulated time.

The parameter table itself (names, units, ranges) is :mod:`gear_sim_ros.parameters`.
"""

from .errors import ConfigError
from .files import (
    NODE,
    SimConfig,
    config_dir,
    default_config_path,
    load_config,
    merge,
    parse_parameters,
    read_parameters,
    read_yaml,
)
from .scenario import Scenario, ScenarioStep

__all__ = ["ConfigError", "NODE", "Scenario", "ScenarioStep", "SimConfig", "config_dir",
           "default_config_path", "load_config", "merge", "parse_parameters",
           "read_parameters", "read_yaml"]
