"""Test setup: DDS stays on this machine, and each test process has its own domain.

Set before anything can import rclpy (see the ROS notes): with
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST nothing leaves through the network
interfaces, and a per-process ROS_DOMAIN_ID keeps parallel runs apart.
"""

import os

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))


@pytest.fixture(scope="session")
def cfg():
    from gear_sim_ros.config import load_config
    return load_config()


@pytest.fixture(scope="session")
def geom(cfg):
    return cfg.params.geometry
