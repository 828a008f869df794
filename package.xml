<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mobile_robot_control</name>
  <version>0.1.0</version>
  <description>
    Robust adaptive torque-level control of a nonholonomic (differential-drive) mobile robot:
    reference cart, kinematic velocity commander (paper eqs. 8-9), robust adaptive dynamic
    controller (eqs. 17-20) and a dynamics-plant simulator (eqs. 1-12), as rclpy nodes, with
    MCAP recording and replay, figures and metrics.
  </description>
  <maintainer email="maintainers@mobile-robot-control.invalid">mobile_robot_control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <!-- the dynamic controller is a lifecycle node (rclpy.lifecycle) -->
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- /tf of the plant, the reference cart and wheel_odometry (without it: odom only) -->
  <exec_depend>tf2_msgs</exec_depend>
  <!-- the launch files (launch/*.launch.py) and `ros2 launch` -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <!-- path_visualizer's markers -->
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- identify's least squares and statistics -->
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- the figures; it brings pillow (python3-pil), which the comparison uses when present -->
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- the MuJoCo plant (engine: mujoco); a pip rule: rosdep installs it with pip -->
  <exec_depend>python3-mujoco-pip</exec_depend>
  <!-- Only keys that rosdep resolves for Jazzy on Ubuntu Noble (test/test_rosdep.py).
       mcap (with zstandard and lz4, which it needs) and foxglove-sdk (the viewer's Python
       SDK; foxglove_sdk_vendor is the C++ one) have no key: the README's pip line installs
       them. -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- independent readers of our MCAP files; both keys are pip rules -->
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <!-- the viewer's test: a real WebSocket client, and the decoder of its protobuf messages -->
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-protobuf</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
