<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gear_sim_ros</name>
  <version>0.4.0</version>
  <description>Physics-based virtual helical gearbox (10-DOF model with tooth breakage and friction) that streams virtual accelerometer data over ROS 2.</description>
  <maintainer email="gear-sim-ros@users.noreply.github.com">gear_sim_ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- launch/pipeline.launch.py (ros2 launch); the executables do not need them -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- Not declared here, from pip after rosdep (see the docs, ROS user): numba (the compiled
       integrator kernel), mcap and mcap-ros2-support (recordings). rosdep has no key
       for the mcap packages, and its python3-numba key resolves on Debian and on
       Ubuntu bionic and focal only: on Jazzy's Ubuntu 24.04 it would stop
       `rosdep install` for the whole workspace. colcon build does not install
       setup.py's install_requires. -->

  <test_depend>python3-pytest</test_depend>
  <!-- also from pip for the tests: rosbags (an independent MCAP reader) and colcon -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
