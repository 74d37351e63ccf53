"""An isolated ROS graph for one test: its own rclpy Context, its own domain (set
by conftest), one single-threaded executor, and every node destroyed at the end."""

import os
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node


class Graph:
    def __init__(self, args=None):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, args=args,
                   domain_id=int(os.environ["ROS_DOMAIN_ID"]))
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.nodes = []

    def add(self, node):
        self.nodes.append(node)
        self.ex.add_node(node)
        return node

    def node(self, name="probe"):
        """A plain node of this graph, for subscriptions and publishers of a test."""
        return self.add(Node(name, context=self.ctx))

    probe = node

    def spin_until(self, cond, timeout=20.0, step=0.02):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=step)
            if cond():
                return True
        return False

    def close(self):
        self.ex.shutdown()
        for n in self.nodes:      # a node outliving its test would keep publishing
            n.destroy_node()
        rclpy.shutdown(context=self.ctx)
