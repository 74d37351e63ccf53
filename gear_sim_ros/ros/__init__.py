"""ROS 2 nodes of gear_sim_ros: thin shells around the plain modules."""
