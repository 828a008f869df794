<?xml version="1.0" encoding="UTF-8"?>
<!-- SROS2 policy of mobile_robot_control, written by security_policy (mobile_robot_control/security.py; docs/security.md). An enclave is per process (one DDS participant): one for each node run alone, <root>/<node>, and one for bringup, <root>/bringup, with a profile for each node it runs. -->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/mobile_robot_control/bringup">
      <profiles>
        <profile node="dynamic_controller" ns="/">
          <services reply="ALLOW">
            <service>~/change_state</service>
            <service>~/describe_parameters</service>
            <service>~/get_available_states</service>
            <service>~/get_available_transitions</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_state</service>
            <service>~/get_transition_graph</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>cmd_accel</topic>
            <topic>cmd_vel</topic>
            <topic>odom</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>cmd_wrench</topic>
            <topic>controller_state</topic>
            <topic>effort_controller/commands</topic>
            <topic>~/transition_event</topic>
          </topics>
        </profile>
        <profile node="kinematic_commander" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>odom</topic>
            <topic>reference</topic>
            <topic>reference/accel</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>cmd_accel</topic>
            <topic>cmd_vel</topic>
            <topic>tracking_error</topic>
          </topics>
        </profile>
        <profile node="plant_simulator" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>cmd_wrench</topic>
            <topic>effort_controller/commands</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/clock</topic>
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>/tf</topic>
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>plant_description</topic>
          </topics>
        </profile>
        <profile node="recorder" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>/clock</topic>
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>/tf</topic>
            <topic>cmd_accel</topic>
            <topic>cmd_vel</topic>
            <topic>cmd_wrench</topic>
            <topic>controller_state</topic>
            <topic>dynamic_controller/transition_event</topic>
            <topic>effort_controller/commands</topic>
            <topic>joint_states</topic>
            <topic>markers</topic>
            <topic>odom</topic>
            <topic>path</topic>
            <topic>plant_description</topic>
            <topic>reference</topic>
            <topic>reference/accel</topic>
            <topic>reference/cmd_vel</topic>
            <topic>reference_path</topic>
            <topic>tracking_error</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
          </topics>
        </profile>
        <profile node="reference_cart" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>/clock</topic>
            <topic>reference/cmd_vel</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>/tf</topic>
            <topic>reference</topic>
            <topic>reference/accel</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/dynamic_controller">
      <profiles>
        <profile node="dynamic_controller" ns="/">
          <services reply="ALLOW">
            <service>~/change_state</service>
            <service>~/describe_parameters</service>
            <service>~/get_available_states</service>
            <service>~/get_available_transitions</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_state</service>
            <service>~/get_transition_graph</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>cmd_accel</topic>
            <topic>cmd_vel</topic>
            <topic>odom</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>cmd_wrench</topic>
            <topic>controller_state</topic>
            <topic>effort_controller/commands</topic>
            <topic>~/transition_event</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/kinematic_commander">
      <profiles>
        <profile node="kinematic_commander" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>odom</topic>
            <topic>reference</topic>
            <topic>reference/accel</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>cmd_accel</topic>
            <topic>cmd_vel</topic>
            <topic>tracking_error</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/path_visualizer">
      <profiles>
        <profile node="path_visualizer" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>odom</topic>
            <topic>reference</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>markers</topic>
            <topic>path</topic>
            <topic>reference_path</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/plant_simulator">
      <profiles>
        <profile node="plant_simulator" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>cmd_wrench</topic>
            <topic>effort_controller/commands</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/clock</topic>
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>/tf</topic>
            <topic>joint_states</topic>
            <topic>odom</topic>
            <topic>plant_description</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/recorder">
      <profiles>
        <profile node="recorder" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>/clock</topic>
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>/tf</topic>
            <topic>cmd_accel</topic>
            <topic>cmd_vel</topic>
            <topic>cmd_wrench</topic>
            <topic>controller_state</topic>
            <topic>dynamic_controller/transition_event</topic>
            <topic>effort_controller/commands</topic>
            <topic>joint_states</topic>
            <topic>markers</topic>
            <topic>odom</topic>
            <topic>path</topic>
            <topic>plant_description</topic>
            <topic>reference</topic>
            <topic>reference/accel</topic>
            <topic>reference/cmd_vel</topic>
            <topic>reference_path</topic>
            <topic>tracking_error</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/reference_cart">
      <profiles>
        <profile node="reference_cart" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>/clock</topic>
            <topic>reference/cmd_vel</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>/tf</topic>
            <topic>reference</topic>
            <topic>reference/accel</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/teleop">
      <profiles>
        <profile node="teleop" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics publish="ALLOW">
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>reference/cmd_vel</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/viewer">
      <profiles>
        <profile node="viewer" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>odom</topic>
            <topic>reference</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/mobile_robot_control/wheel_odometry">
      <profiles>
        <profile node="wheel_odometry" ns="/">
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/get_type_description</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
          </services>
          <topics subscribe="ALLOW">
            <topic>joint_states</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/diagnostics</topic>
            <topic>/parameter_events</topic>
            <topic>/rosout</topic>
            <topic>/tf</topic>
            <topic>odom</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
