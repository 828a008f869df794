# controller_manager of a differential-drive ros2_control robot (real, or in Gazebo through
# gz_ros2_control) driven at torque level by mobile_robot_control's dynamic_controller
# (command_interface: effort): one JointGroupEffortController for the two wheels and a
# joint_state_broadcaster for wheel_odometry. The joints are those of
# wheels.ros2_control.urdf; how to run the nodes against it: docs/usage.md.
controller_manager:
  ros__parameters:
    update_rate: 100  # Hz: at least the dynamic_controller's control_rate_hz
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    effort_controller:
      type: effort_controllers/JointGroupEffortController

# takes std_msgs/Float64MultiArray on effort_controller/commands: the dynamic_controller's
# effort_topic; the order of `joints` is the order of the data: its effort_joints
effort_controller:
  ros__parameters:
    joints:
      - right_wheel_joint
      - left_wheel_joint

# publishes joint_states (name, position, velocity, effort): what wheel_odometry reads
joint_state_broadcaster:
  ros__parameters:
    joints:
      - right_wheel_joint
      - left_wheel_joint
    interfaces:
      - position
      - velocity
      - effort
