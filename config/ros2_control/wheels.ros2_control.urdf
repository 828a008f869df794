<?xml version="1.0"?>
<!--
  The <ros2_control> block of a differential-drive robot whose wheels take torques: put it
  (and, in Gazebo, the <gazebo> plugin) into the robot's URDF, whose continuous joints
  right_wheel_joint and left_wheel_joint turn the wheels (axis +y: positive effort drives the
  robot forward). Each wheel joint has an effort command interface limited to the motors'
  torque (min/max: the dynamic_controller's wheel_torque_limit, 20 N m here) and position,
  velocity and effort state interfaces (joint_state_broadcaster publishes them, wheel_odometry
  integrates them). Give the joints the same <limit effort="20.0" velocity="..."/> (Gazebo
  applies the URDF limit). The controllers: controllers.yaml; the nodes: robot.yaml;
  docs/usage.md.
-->
<robot name="mobile_robot_control_wheels">
  <ros2_control name="wheels" type="system">
    <hardware>
      <!-- Gazebo (Jazzy, gz_ros2_control); a real robot: its own hardware interface plugin -->
      <plugin>gz_ros2_control/GazeboSimSystem</plugin>
    </hardware>
    <joint name="right_wheel_joint">
      <command_interface name="effort">
        <param name="min">-20.0</param>
        <param name="max">20.0</param>
      </command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
      <state_interface name="effort"/>
    </joint>
    <joint name="left_wheel_joint">
      <command_interface name="effort">
        <param name="min">-20.0</param>
        <param name="max">20.0</param>
      </command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
      <state_interface name="effort"/>
    </joint>
  </ros2_control>

  <!-- Gazebo only: the controller_manager inside the simulator, with controllers.yaml
       ($(find ...) is xacro's: in a plain URDF give the file's absolute path) -->
  <gazebo>
    <plugin filename="gz_ros2_control-system" name="gz_ros2_control::GazeboSimROS2ControlPlugin">
      <parameters>$(find mobile_robot_control)/config/ros2_control/controllers.yaml</parameters>
    </plugin>
  </gazebo>
</robot>
