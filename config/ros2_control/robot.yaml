# mobile_robot_control against a ros2_control robot (wheels.ros2_control.urdf, controllers.yaml):
# reference_cart, kinematic_commander, dynamic_controller (wheel efforts on the
# JointGroupEffortController's topic) and wheel_odometry (odom from joint_states), in real time.
# Replace the robot's numbers by the identified ones and scale the gains to it
# (docs/usage.md#a-ros2_control-robot-gazebo-or-real). Every parameter is under /**: a name
# means the same in every node that declares it.
/**:
  ros__parameters:
    time_mode: realtime
    control_rate_hz: 100.0      # Hz: at most the controller_manager's update_rate
    # use_sim_time: true        # in Gazebo (its /clock)
    # reference_cart
    shape: circle
    v_r: 0.5
    w_r: 0.125
    # the real-time watchdogs: kinematic_commander (reference or odom older: zero v_c) and
    # dynamic_controller (cmd_vel or odom older: brake, then zero efforts)
    reference_timeout: 0.2      # s
    cmd_vel_timeout: 0.2        # s
    # dynamic_controller: the identified model (m_o, I_o about C, d_o, r_o, R_o)
    controller: robust_adaptive
    nominal:
      mass: 50.0
      inertia: 6.0
      com_offset: 0.1
      wheel_radius: 0.165
      wheel_separation: 0.56
    wheel_torque_limit: 20.0    # N m: the effort interfaces' max
    # dynamic_controller: the ros2_control effort interface
    command_interface: effort
    effort_topic: effort_controller/commands
    left_wheel_names: [left_wheel_joint]
    right_wheel_names: [right_wheel_joint]
    effort_joints: [right_wheel_joint, left_wheel_joint]    # the effort controller's joints
    # wheel_odometry: the wheels (as measured or identified)
    wheel_radius: 0.165
    wheel_separation: 0.56
    enable_odom_tf: true
