# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The parameters of every executable, written once: the single source of truth.

One table per node: name, default (whose Python type fixes the ROS type), unit, description,
range or choices, and whether the parameter may change at run time. From these tables come
the ROS parameter declarations and their descriptors (``nodes/parameters.py``), the checks
of parameter files read offline (``scenario.py``), the defaults and bounds of the core's
dataclasses (:func:`default`, :func:`check_fields`) and ``docs/parameters.md``
(``parameter_docs``). Nothing else states a default or a range.

The shape follows ``generate_parameter_library`` as ros2_controllers use it (one YAML entry
per parameter with type, default, description, ``read_only`` and validation).

This module imports nothing of the core but :mod:`.errors`, so that every core module may
import it.
"""

from dataclasses import dataclass
import math

import numpy as np

from .errors import ParameterError

TIME_MODES = ('lockstep', 'realtime')
TIMEOUT_ACTIONS = ('brake', 'zero')
PLANT_MODES = ('dynamic', 'kinematic')
ENGINES = ('eq12', 'mujoco')
CONTROLLERS = ('robust_adaptive', 'computed_torque', 'oracle', 'kinematic')
LAWS = ('proof', 'printed_sign', 'printed')
PSI3_SOURCES = ('commanded', 'measured')
SATURATIONS = ('scale', 'turn_priority')
ROBUST_WEIGHTINGS = ('inertia', 'identity')
KINEMATIC_LAWS = ('reversible', 'printed')
COMMAND_INTERFACES = ('wrench', 'effort', 'both')
EXECUTORS = ('events', 'single')
COMMAND_SOURCES = ('commander', 'velocity')
LEFT_WHEEL, RIGHT_WHEEL = 'left_wheel_joint', 'right_wheel_joint'
# the robot of the shipped scenarios: the defaults of the robot's and the controller's geometry
WHEEL_RADIUS = 0.165     # m, r
WHEEL_SEPARATION = 0.56  # m, 2 R: the distance between the wheels, as diff_drive_controller's
# Names the package used before it took diff_drive_controller's: refused, with
# the new name; the core keeps the paper's symbols (half_axle_length is R, half of
# wheel_separation).
RENAMED = {
    'half_axle_length': 'wheel_separation (the distance between the wheels: twice it)',
    'nominal.half_axle_length': 'nominal.wheel_separation (the distance between the wheels: '
                                'twice it)',
    'wheel_joints': 'left_wheel_names and right_wheel_names (a list of one joint each)',
    'world_frame_id': 'odom_frame_id',
    'publish_tf': 'enable_odom_tf',
    'input_timeout_s': {'dynamic_controller': 'cmd_vel_timeout',
                        'kinematic_commander': 'reference_timeout'},
    'pose_covariance_diag': 'pose_covariance_diagonal',
    'twist_covariance_diag': 'twist_covariance_diagonal',
}
SHAPES = ('circle', 'spiral', 'line', 'figure_eight', 'lane_change', 'waypoints', 'teleop',
          'excitation')


@dataclass(frozen=True)
class ParamSpec:
    """
    One declared parameter.

    ``default``'s Python type fixes the ROS type (float, int, bool, str, list of float).
    ``lo``/``hi`` bound numbers (each element of a list); ``choices`` bound strings;
    ``length`` fixes a list's length. ``unit`` is appended to the description the node
    declares (``'m/s'`` -> ``"... [m/s]"``). ``read_only``: set at start-up only.
    """

    name: str
    default: object
    description: str
    lo: float = None
    hi: float = None
    choices: tuple = None
    length: int = None
    unit: str = ''
    read_only: bool = False
    limit: bool = False   # a limit: NaN (derived, or the default rule) and +-inf (none) too

    @property
    def full_description(self):
        """Return the description with its unit, as the node declares it."""
        return f'{self.description} [{self.unit}]' if self.unit else self.description

    def check(self, value):
        """Raise :class:`ParameterError` unless ``value`` is acceptable; return it normalised."""
        d = self.default
        name = self.name
        if isinstance(d, bool):
            if not isinstance(value, bool):
                raise ParameterError(name, f'expected a bool, got {value!r}')
            return value
        if isinstance(d, str):
            if not isinstance(value, str):
                raise ParameterError(name, f'expected a string, got {value!r}')
            if self.choices and value not in self.choices:
                raise ParameterError(name, f"must be one of {', '.join(self.choices)}; "
                                           f'got {value!r}')
            return value
        if isinstance(d, (list, tuple)):
            if isinstance(value, (str, bytes)) or not hasattr(value, '__len__'):
                raise ParameterError(name, f'expected a list of numbers, got {value!r}')
            if self.length is not None and len(value) != self.length:
                raise ParameterError(name, f'expected {self.length} numbers, got {len(value)}')
            return [self._check_number(x) for x in value]
        if isinstance(d, int):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ParameterError(name, f'expected an integer, got {value!r}')
            return int(self._check_number(value))
        return self._check_number(value)

    def _check_number(self, x):
        name = self.name
        if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
            raise ParameterError(name, f'expected a number, got {x!r}')
        x = float(x) if not isinstance(self.default, int) or isinstance(self.default, bool) \
            else int(x)
        if not math.isfinite(x) and not self.limit:
            raise ParameterError(name, f'must be finite, got {x}')
        if self.lo is not None and x < self.lo:
            raise ParameterError(name, f'must be >= {self.lo}, got {x}')
        if self.hi is not None and x > self.hi:
            raise ParameterError(name, f'must be <= {self.hi}, got {x}')
        return x


@dataclass(frozen=True)
class JointNamesSpec(ParamSpec):
    """
    A list of ``length`` joint names (non-empty strings, each once), with a non-empty default.

    Declared with its default, which gives it its ROS type (``STRING_ARRAY``).
    """

    def check(self, value):
        """Raise :class:`ParameterError` unless ``value`` is a list of distinct names."""
        name = self.name
        if isinstance(value, (str, bytes)) or not hasattr(value, '__len__'):
            raise ParameterError(name, f'expected a list of joint names, got {value!r}')
        if self.length is not None and len(value) != self.length:
            raise ParameterError(name, f'expected {self.length} joint names, got {len(value)}')
        for v in value:
            if not isinstance(v, str) or not v:
                raise ParameterError(name, f'joint names must be non-empty strings, got {v!r}')
        if len(set(value)) != len(value):
            raise ParameterError(name, f'a joint is named twice: {list(value)}')
        return list(value)


_s = ParamSpec


def renamed(name, node=None):
    """
    Return the :class:`ParameterError` of a name in :data:`RENAMED`, else ``None``.

    A name renamed differently in two nodes: ``node``'s new name, or both when ``node`` is
    ``None`` (a section for every node).
    """
    new = RENAMED.get(name)
    if new is None:
        return None
    if isinstance(new, dict):
        new = new[node] if node in new else \
            ' or '.join(f'{n} ({where})' for where, n in new.items())
    return ParameterError(name, f"renamed {new} (diff_drive_controller's names)")


def _wheel_geometry(prefix='', whose='', what=''):
    """Return the specs ``wheel_radius`` and ``wheel_separation`` (diff_drive_controller's)."""
    return [_s(f'{prefix}wheel_radius', WHEEL_RADIUS, f'{whose}wheel radius r{what}', lo=1e-4,
               hi=10.0, unit='m'),
            _s(f'{prefix}wheel_separation', WHEEL_SEPARATION, f'{whose}distance between the '
               f"wheels' contact centres, 2 R (R: the paper's half axle){what}", lo=2e-4,
               hi=20.0, unit='m')]


def _wheel_names(where):
    """Return the specs of the wheels' joint names, as diff_drive_controller's."""
    return [JointNamesSpec(f'{side}_wheel_names', [joint], f'name of the {side} wheel joint '
                           f'{where} (a list of one: one driven wheel a side)', length=1,
                           read_only=True)
            for side, joint in (('left', LEFT_WHEEL), ('right', RIGHT_WHEEL))]


def wheel_joints(values):
    """
    Return ``(right, left)``: the joints of ``right_wheel_names`` and ``left_wheel_names``.

    :raises ParameterError: when the two name the same joint.
    """
    (right,), (left,) = values['right_wheel_names'], values['left_wheel_names']
    if right == left:
        raise ParameterError('right_wheel_names', f'the left wheel is joint {left!r} too')
    return right, left


def _effort_specs(what):
    """Return the specs of the ros2_control effort interface (controller and plant)."""
    return [
        _s('command_interface', 'wrench', what, choices=COMMAND_INTERFACES, read_only=True),
        _s('effort_topic', 'effort_controller/commands', 'effort interface: topic of the wheel '
           'efforts (std_msgs/Float64MultiArray, as effort_controllers/'
           'JointGroupEffortController takes on <controller>/commands)', read_only=True),
        *_wheel_names('(joint_states, the effort interface)'),
        JointNamesSpec('effort_joints', [RIGHT_WHEEL, LEFT_WHEEL], 'effort interface: the joint '
                       "order of the efforts' data (the JointGroupEffortController's joints): "
                       'the joints of right_wheel_names and left_wheel_names, each once',
                       length=2, read_only=True),
    ]


# every executable that spins (nodes.executor.run, bringup): chosen at start-up
EXECUTOR = _s('executor', 'events', 'the rclpy executor the process spins on: events '
              '(rclpy.experimental.EventsExecutor: less work per wake-up) or single '
              '(SingleThreadedExecutor)', choices=EXECUTORS, read_only=True)
REALTIME_PRIORITY = _s('realtime_priority', 0, "SCHED_FIFO priority of the process's threads "
                       '(1-99: real-time scheduling, as ros2_control runs its loop; 0: the '
                       'default scheduler). Needs CAP_SYS_NICE or an rtprio limit: refused, '
                       'one warning and the default scheduler', lo=0, hi=99, read_only=True)


def _enable_odom_tf(what, more=''):
    """Return the spec of ``enable_odom_tf``: ``what`` (a transform and its pose) on /tf."""
    return _s('enable_odom_tf', True, f'also publish {what}, with its stamp, on /tf (needs '
              'tf2_msgs; without it the node says so once and publishes no /tf)' + more,
              read_only=True)


def _limits(axis, what, unit, v_max, velocity_only=False):
    """
    Return the specs of one axis of the command envelope, named as diff_drive_controller's.

    ``axis`` is ``linear.x`` or ``angular.z``. NaN (the default of the rate limits) derives
    the limit from the robot (core/envelope.py); ``.inf`` switches a limit off.
    """
    p = axis + '.'
    specs = [
        _s(p + 'max_velocity', v_max, f'largest commanded {what} (eq. 9 saturation V_max, W_max '
           'and the envelope); the paper: 10 m/s and 5 rad/s', lo=1e-3, unit=unit,
           limit=True),
        _s(p + 'min_velocity', math.nan, f'smallest (most negative) commanded {what}; NaN: '
           f'-{axis}.max_velocity', hi=0.0, unit=unit, limit=True),
    ]
    if velocity_only:
        return specs
    return specs + [
        _s(p + 'max_acceleration', math.nan, f'envelope: largest rate of change of the '
           f'commanded {what} while its magnitude grows; NaN: derived from '
           'friction_coefficient and wheel_torque_limit (times envelope_margin)', lo=0.0,
           unit=unit + '/s', limit=True),
        _s(p + 'max_deceleration', math.nan, f'envelope: largest rate of change of the '
           f'commanded {what} while its magnitude shrinks (its sign is ignored: '
           f'diff_drive_controller writes it <= 0); NaN: {axis}.max_acceleration',
           unit=unit + '/s', limit=True),
        _s(p + 'max_jerk', math.nan, f'envelope: largest rate of change of the commanded '
           f'{what}\'s acceleration; NaN: none', lo=0.0, unit=unit + '/s^2', limit=True),
    ]


VELOCITY_LIMITS = (_limits('linear.x', 'speed v_c', 'm/s', 1.0, True)
                   + _limits('angular.z', 'yaw rate w_c', 'rad/s', 1.5, True))
ENVELOPE = (_limits('linear.x', 'speed v_c', 'm/s', 1.0)
            + _limits('angular.z', 'yaw rate w_c', 'rad/s', 1.5) + [
    _s('friction_coefficient', 0.5, "envelope: friction coefficient mu of the robot's tyres "
       'on its floor, which the derived limits assume (acceleration mu g along the heading, '
       '|v w| <= mu g across it)', lo=1e-3, hi=10.0),
    _s('envelope_margin', 0.5, 'envelope: the fraction of what traction and motors give that '
       'the derived limits use (0.5: the longitudinal and lateral demands together stay '
       'inside the friction circle)', lo=1e-3, hi=1.0),
    _s('max_lateral_acceleration', math.nan, 'envelope: largest |v_c w_c| (side acceleration '
       'of a turn); NaN: envelope_margin friction_coefficient g', lo=0.0, unit='m/s^2',
       limit=True),
    _s('rate_filter_hz', 5.0, 'envelope: cut-off of the first-order filter of the rate of a '
       'command that comes without its acceleration (lag 1 / (2 pi f))', lo=1e-3, hi=1e4,
       unit='Hz'),
])


@dataclass(frozen=True)
class NameListSpec(ParamSpec):
    """
    A list of names (topics), empty by default; each name a non-empty string.

    The node declares it by type (``STRING_ARRAY``): an empty list has no ROS type.
    """

    def check(self, value):
        """Raise :class:`ParameterError` unless ``value`` is a list of non-empty strings."""
        if isinstance(value, (str, bytes)) or not hasattr(value, '__len__'):
            raise ParameterError(self.name, f'expected a list of names, got {value!r}')
        for v in value:
            if not isinstance(v, str) or not v:
                raise ParameterError(self.name, f'names must be non-empty strings, got {v!r}')
        return list(value)


COMMON = [
    EXECUTOR,
    REALTIME_PRIORITY,
    _s('time_mode', 'lockstep', 'lockstep: the plant owns /clock and steps once per command; '
       'realtime: wall-clock timers, newest data', choices=TIME_MODES, read_only=True),
    _s('control_rate_hz', 100.0, 'control (and lockstep step) rate, the same in every node: '
       'the controller reports odometry at another rate, and in lockstep sends no wrench',
       lo=1.0, hi=10000.0, unit='Hz', read_only=True),
    _s('odom_frame_id', 'odom', 'world frame (REP 105) of poses: odometry and reference '
       'messages in another frame are dropped'),
    _s('base_frame_id', 'base_link', 'robot frame (REP 105) of twists, commands and wrenches; '
       'commands with an empty frame_id are taken as in this frame'),
    NameListSpec('wait_for_subscribers', [], 'lockstep: each publisher of the node holds its '
                 'messages until each of these nodes (a recorder) subscribes to its topic and '
                 'the publisher has matched it, so that they get every step from t = 0 (30 s '
                 'at most, then a warning)', read_only=True),
]

REFERENCE = COMMON + [
    _s('shape', 'circle', 'reference shape (to or from waypoints: at start-up only, the path is '
       'planned then)', choices=SHAPES),
    _s('v_r', 0.5, 'reference forward speed v_r (waypoints shape: at start-up only; '
       'excitation: the mean of v_r(t))',
       lo=-10.0, hi=10.0, unit='m/s'),
    _s('w_r', 0.125, 'reference yaw rate w_r (spiral: its growth rate in rad/s^2)',
       lo=-10.0, hi=10.0, unit='rad/s'),
    # not initial_pose: that is the robot's (plant_simulator), and a name two nodes share
    # must mean the same in both, for a /** section of a parameter file to set them
    _s('initial_pose_r', [0.0, 0.0, 0.0], 'reference start pose x, y, yaw in odom (the '
       'waypoints shape starts at its first point)', lo=-1e6, hi=1e6, length=3,
       unit='m, m, rad', read_only=True),
    _s('period_s', 60.0, 'figure_eight period; lane_change: duration of one lane change; '
       'excitation: period of the multi-sine (the path closes after each period when v_r = 0)',
       lo=0.1, hi=1e5, unit='s'),
    _s('lane_change_heading', 0.3, 'lane_change: largest heading excursion A of '
       'th = th0 +- A sin^2(pi t / period_s), alternately left and right', lo=0.0, hi=1.5,
       unit='rad'),
    _s('speed_amplitude', 0.6, 'excitation: bound of the multi-sine v_r(t) - v_r (odd '
       'harmonics of 1 / period_s: both signs of v, speed changes for vdot)', lo=0.0, hi=10.0,
       unit='m/s'),
    _s('yaw_rate_amplitude', 0.8, 'excitation: bound of the multi-sine w_r(t) (even harmonics '
       'of 1 / period_s: turning both ways, wdot)', lo=0.0, hi=10.0, unit='rad/s'),
    _s('waypoints', [0.0], 'waypoints shape: flat list x0, y0, x1, y1, ... '
       '(ignored if waypoints_file is set)', lo=-1e6, hi=1e6, unit='m', read_only=True),
    _s('waypoints_file', '', 'waypoints shape: text file of "x y" lines in metres',
       read_only=True),
    _s('segment_directions', [1.0], 'waypoints shape: 1 (forward) or -1 (backwards) per '
       'segment; the last value holds for the segments after it', lo=-1.0, hi=1.0,
       read_only=True),
    _s('turn_rate', 0.5, 'waypoints shape: turn-in-place rate', lo=1e-3, hi=10.0,
       unit='rad/s', read_only=True),
    _s('teleop_timeout_s', 0.5, 'teleop: zero the reference velocity when no command '
       'arrived for this long (0 disables)', lo=0.0, hi=1e4, unit='s'),
    _s('teleop_stamped', False, 'teleop: reference/cmd_vel carries geometry_msgs/TwistStamped '
       '(true) or geometry_msgs/Twist (false)', read_only=True),
    _s('child_frame_id', 'reference', 'frame of the reference twist (the cart itself)'),
    _enable_odom_tf('the transform odom_frame_id -> child_frame_id: the pose of reference'),
]

COMMANDER = COMMON + [
    _s('k1', 10.0, 'kinematic gain k1 of eq. 9', lo=0.0, hi=1e4, unit='1/s'),
    _s('k2', 8.0, 'kinematic gain k2 of eq. 9', lo=0.0, hi=1e4, unit='1/m^2'),
    _s('k3', 20.0, 'kinematic gain k3 of eq. 9', lo=0.0, hi=1e4, unit='1/m'),
] + VELOCITY_LIMITS + [
    _s('kinematic_law', 'reversible', 'reversible: w_c = w_r + k2 v_r e2 + k3 |v_r| sin e3, '
       'lateral damping k3 |v_r| for either sign of v_r (a deviation from eq. 9, needed to drive '
       'backwards); printed: k3 v_r sin e3 as eq. 9 prints it (unstable for v_r < 0)',
       choices=KINEMATIC_LAWS),
    _s('reference_accel_required', False, 'lockstep: wait for reference/accel with the '
       "reference's stamp (true with reference_cart; false for references that send none)",
       read_only=True),
    _s('reference_timeout', 0.5, 'realtime: publish zero v_c when reference or odom is older '
       'than this (0 disables)', lo=0.0, hi=1e4, unit='s'),
]

CONTROLLER = COMMON + [
    _s('controller', 'robust_adaptive', 'control law: robust_adaptive (eqs. 17-20), '
       'computed_torque, oracle (computed torque with the true model given as nominal), '
       'kinematic (no torque: the plant follows cmd_vel; to or from kinematic at start-up '
       'only, with the plant in mode kinematic)', choices=CONTROLLERS),
    _s('law', 'proof', 'proof: the proof-consistent eqs. 19-20; printed_sign: the printed '
       'sign of the robust term; printed: printed sign and adaptation law (comparison only)',
       choices=LAWS),
    _s('nominal.mass', 50.0, 'nominal mass m_o', lo=1e-3, hi=1e5, unit='kg'),
    _s('nominal.inertia', 6.0, 'nominal inertia I_o about C', lo=1e-6, hi=1e5,
       unit='kg m^2'),
    _s('nominal.com_offset', 0.1, 'nominal distance d_o of C ahead of the axle',
       lo=0.0, hi=10.0, unit='m'),
    *_wheel_geometry('nominal.', 'nominal ', ' (the wheel torques Bbar_o^-1 taubar)'),
    _s('wheel_torque_limit', 0.0, 'largest torque a wheel motor gives: every command is '
       'shaped to it (0 = no limit)', lo=0.0, hi=1e6, unit='N m'),
    _s('saturation', 'scale', 'shaping of a command beyond wheel_torque_limit: scale (both '
       'wheel torques scaled by one factor, the direction of (F, N) kept) or turn_priority '
       '(the yaw torque first, the forward force with what is left)', choices=SATURATIONS),
    _s('anti_windup', True, 'conditional integration: while the command is saturated only the '
       'sigma leak of eq. 20 acts on mu_hat (false: eq. 20 integrates on, and winds up)'),
    _s('robust_weighting', 'inertia', 'robust term rho_hat W e / chi of eq. 19: inertia '
       '(W = diag(Mbar_o) / min(diag(Mbar_o)), so that both channels gain whatever their '
       'inertia ratio; a deviation from the printed W = I that keeps the proof) or identity '
       '(W = I, as printed)', choices=ROBUST_WEIGHTINGS),
    _s('k4', [60.0, 60.0], 'velocity-error gain K4 = diag(k_v, k_w)',
       lo=0.0, hi=1e6, length=2, unit='N s/m, N m s'),
    _s('gamma', [500.0, 500.0, 500.0, 500.0], 'adaptation gain Gamma = diag(...) of eq. 20',
       lo=0.0, hi=1e9, length=4),
    _s('sigma', 1e-4, 'sigma-modification leakage of eq. 20', lo=0.0, hi=1e3),
    _s('eps', 1e-3, 'boundary layer eps of chi(s) = s + eps', lo=1e-9, hi=1e3, unit='m/s'),
    _s('mu_max', [1000.0, 1000.0, 1000.0, 1000.0], 'projection bound of mu_hat',
       lo=0.0, hi=1e9, length=4),
    _s('mu_init', [0.0, 0.0, 0.0, 0.0], 'initial mu_hat', lo=0.0, hi=1e9, length=4,
       read_only=True),
    _s('boundary_layer_factor', 1.0, 'sampled-loop safeguard: eps_eff >= factor dt rho_hat / '
       'min(Mbar_o) (0 disables)', lo=0.0, hi=100.0),
    _s('psi3_source', 'commanded', 'acceleration in psi_3: commanded (vdot_c) or measured '
       '(filtered derivative of odometry)', choices=PSI3_SOURCES),
    _s('accel_filter_hz', 10.0, 'cut-off of the measured-acceleration filter',
       lo=1e-3, hi=1e4, unit='Hz'),
    _s('cmd_vel_timeout', 0.5, 'realtime: cmd_vel (as in diff_drive_controller) or odom older '
       'than this is stale: with cmd_vel stale the controller brakes on the odometry (at the '
       "envelope's deceleration), with "
       'odom stale it stops the robot open loop from the velocity the nominal model predicts '
       'and then sends zero efforts, at the control rate; before that, odometry (or the '
       "commander's cmd_vel) 3 control periods late: it holds that velocity (the last "
       'cmd_vel) instead of leaving the robot on its last torque (0 disables all of it)',
       lo=0.0, hi=1e4, unit='s'),
    _s('managed', False, 'a lifecycle node managed from outside (nav2 lifecycle_manager, ros2 '
       'lifecycle): starts unconfigured; zero efforts until activate, deactivate brakes to '
       'rest, then zero efforts; false: configures and activates itself at start-up',
       read_only=True),
    _s('command_source', 'commander', 'commander: cmd_vel and cmd_accel answer each odometry '
       '(kinematic_commander), vdot_c from cmd_accel; velocity: cmd_vel alone, at its own '
       "rate (a nav2 controller_server, teleop), vdot_c the envelope's filtered rate of it, "
       'one control step per odometry with the newest cmd_vel', choices=COMMAND_SOURCES,
       read_only=True),
    _s('cmd_vel_stamped', True, 'cmd_vel is geometry_msgs/TwistStamped (true) or '
       "geometry_msgs/Twist (false: nav2's default on Jazzy; stamped on arrival; realtime "
       'only)', read_only=True),
] + ENVELOPE + _effort_specs(
    'wrench: taubar on cmd_wrench; effort: the wheel torques Bbar_o^-1 taubar (nominal wheel '
    'radius and half axle) on effort_topic, for a ros2_control robot; both: the two')

PLANT = COMMON + [
    _s('mode', 'dynamic', 'dynamic: torque input on cmd_wrench (eq. 12); kinematic: ideal '
       'velocity plant driven by cmd_vel', choices=PLANT_MODES, read_only=True),
    _s('engine', 'eq12', "the plant's physics: eq12 (the paper's reduced model, eq. 12, "
       'integrated with RK4: wheels that never slip) or mujoco (a MuJoCo rigid body on two '
       'driven wheels and frictionless casters, with floor contacts: wheels can skid; needs '
       'mode dynamic and the mujoco package)', choices=ENGINES, read_only=True),
    _s('model_file', '', "mujoco: the robot's MJCF file instead of the one made from the "
       'parameters (empty): a body with a free joint (base_link, or the only one), the '
       'hinges named by left_wheel_names and right_wheel_names with an actuator each; the '
       'robot parameters below then '
       'come from the file', read_only=True),
    _s('mass', 50.0, 'true mass m', lo=1e-3, hi=1e5, unit='kg'),
    _s('inertia', 6.0, 'true inertia I about C', lo=1e-6, hi=1e5, unit='kg m^2'),
    _s('com_offset', 0.1, 'true distance d of C ahead of the axle', lo=0.0, hi=10.0, unit='m'),
    *_wheel_geometry(),
    _s('wheel_width', 0.04, 'mujoco: width of a driven wheel (a cylinder: a wide wheel scrubs '
       'when it turns)', lo=1e-4, hi=10.0, unit='m'),
    _s('wheel_mass', 1.0, 'mujoco: mass of a driven wheel, part of mass (the wheels spin: '
       'an inertia eq. 12 neglects)', lo=1e-6, hi=1e4, unit='kg'),
    _s('com_height', 0.2, 'mujoco: height of the centre of mass above the floor', lo=0.0,
       hi=100.0, unit='m'),
    _s('caster_positions', [0.0], 'mujoco and traction_limit: frictionless caster spheres, '
       'flat list x0, y0, x1, y1, ... in base_link; [0.0]: one, on the centre line '
       'wheel_separation / 2 ahead of the centre of mass (which must lie inside the wheels and '
       'casters)', lo=-100.0, hi=100.0, unit='m'),
    _s('floor_friction', 1.0, 'friction coefficient mu between the wheels and the floor '
       '(mujoco: of the contacts; eq12: of the traction limit, when on)', lo=0.0, hi=10.0),
    _s('traction_limit', False, 'eq12: a friction circle per wheel (floor_friction times its '
       'static load on the wheels and casters of caster_positions): beyond it the wheel skids '
       'and the robot slides sideways (slip: the lateral speed of the axle midpoint); false: '
       'wheels that never slip (eq. 12). Applies to eq12 in mode dynamic; the mujoco engine '
       'always has the friction of its contacts'),
    _s('friction.viscous', [0.0, 0.0], 'viscous friction', lo=0.0, hi=1e6,
       length=2, unit='N s/m, N m s'),
    _s('friction.coulomb', [0.0, 0.0], 'Coulomb friction', lo=0.0, hi=1e6, length=2,
       unit='N, N m'),
    _s('friction.coulomb_speed', 0.01, 'speed that smooths the Coulomb sign (tanh)',
       lo=1e-6, hi=10.0, unit='m/s'),
    _s('disturbance.constant', [0.0, 0.0], 'constant disturbance', lo=-1e6, hi=1e6,
       length=2, unit='N, N m'),
    _s('disturbance.amplitude', [0.0, 0.0], 'sinusoidal disturbance amplitude',
       lo=-1e6, hi=1e6, length=2, unit='N, N m'),
    _s('disturbance.frequency_hz', 0.0, 'sinusoidal disturbance frequency', lo=0.0,
       hi=1e4, unit='Hz'),
    _s('disturbance.step', [0.0, 0.0], 'step disturbance', lo=-1e6, hi=1e6, length=2,
       unit='N, N m'),
    _s('disturbance.step_time_s', 0.0, 'time of the step disturbance', lo=0.0, hi=1e9,
       unit='s'),
    _s('disturbance.noise_bound', [0.0, 0.0], 'bound of uniform noise', lo=0.0,
       hi=1e6, length=2, unit='N, N m'),
    _s('disturbance.seed', 0, 'seed of the noise generator', lo=0, hi=2 ** 31 - 1,
       read_only=True),
    _s('wheel_torque_limit', 0.0, 'actuator saturation per wheel (0 = none)', lo=0.0,
       hi=1e6, unit='N m'),
    _s('physics_rate_hz', 1000.0, 'RK4 integration rate', lo=1.0, hi=1e6, unit='Hz'),
    _s('initial_pose', [0.0, -1.0, 0.0], 'start pose x, y, yaw of base_link in odom',
       lo=-1e6, hi=1e6, length=3, unit='m, m, rad', read_only=True),
    _s('initial_twist', [0.0, 0.0], 'start velocity v, w', lo=-100.0, hi=100.0,
       length=2, unit='m/s, rad/s', read_only=True),
    _s('duration_s', 0.0, 'lockstep: stop stepping at this sim time (0 = run until '
       'shut down)', lo=0.0, hi=1e9, unit='s'),
    _s('start_min_subscribers', 1, 'lockstep: start stepping once odom has this many matched '
       'subscribers (count observers such as a recorder to not miss t = 0)', lo=0, hi=1000),
    _s('step_timeout_s', 2.0, 'lockstep: report a step whose command has not arrived after '
       'this wall time, and republish the state', lo=0.01, hi=1e4, unit='s'),
    _s('cmd_timeout_s', 0.5, 'realtime: apply the timeout action when no command arrived for '
       "this long, as a real robot's hardware interface or drives would (0 disables: the "
       'last command is held, as a JointGroupEffortController holds it)', lo=0.0, hi=1e4,
       unit='s'),
    _s('timeout_action', 'brake', 'realtime command timeout: brake (drive v, w to 0 with the '
       "robot's own inertia, time constant 0.5 s, as a motor driver would) or zero (a zero "
       'wrench: the robot coasts)', choices=TIMEOUT_ACTIONS),
    _s('pose_covariance_diagonal', [1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6],
       'odometry pose covariance diagonal x, y, z, roll, pitch, yaw', lo=0.0, hi=1e9,
       length=6),
    _s('twist_covariance_diagonal', [1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6],
       'odometry twist covariance diagonal', lo=0.0, hi=1e9, length=6),
    _s('publish_clock', True, 'publish /clock (lockstep: always; realtime: when true)'),
    _enable_odom_tf('the transform odom_frame_id -> base_frame_id: the pose of odom',
                    '; false where another node publishes it (wheel_odometry closing the loop)'),
] + _effort_specs('dynamic mode, the input: wrench (taubar on cmd_wrench), effort (wheel '
                  'torques on effort_topic, through Bbar, as the wheels of a gz_ros2_control '
                  'robot) or both (either; lockstep: the first command of a step counts)')

NODE_SPECS = {
    'reference_cart': REFERENCE,
    'kinematic_commander': COMMANDER,
    'dynamic_controller': CONTROLLER,
    'plant_simulator': PLANT,
}
_INDEX = {node: {s.name: s for s in specs} for node, specs in NODE_SPECS.items()}


def register(node, specs):
    """Add the table of another executable to :data:`ALL_SPECS`."""
    ALL_SPECS[node] = specs
    _INDEX[node] = {s.name: s for s in specs}


def spec(node, name):
    """Return the :class:`ParamSpec` of ``node``'s parameter ``name``."""
    return _INDEX[node][name]


def default(node, name):
    """Return the default of ``node``'s parameter ``name`` (a tuple for a list)."""
    d = _INDEX[node][name].default
    return tuple(d) if isinstance(d, list) else d


def defaults(node):
    """Return ``{name: default}`` of a node's parameters."""
    return {s.name: (list(s.default) if isinstance(s.default, list) else s.default)
            for s in ALL_SPECS[node]}


def check_values(node, values):
    """Check each value against its spec; unknown names are an error. Return the full dict."""
    specs = _INDEX[node]
    out = defaults(node)
    for name, value in values.items():
        if name == 'use_sim_time':
            continue
        if name not in specs:
            raise renamed(name, node) or ParameterError(name, f'unknown parameter of {node}')
        out[name] = specs[name].check(value)
    return out


@dataclass(frozen=True)
class Scaled:
    """
    A core field that is ``scale`` times a parameter: the paper's symbol, the ROS name.

    ``Scaled('half_axle_length', 'wheel_separation', 0.5)``: the core's ``R`` is half of
    diff_drive_controller's ``wheel_separation``. ``scale`` should be a power of two, so that
    the field and the parameter convert exactly.
    """

    field: str
    parameter: str
    scale: float


def _as_scaled(name):
    return name if isinstance(name, Scaled) else Scaled(name, name, 1.0)


def check_fields(obj, node, fields, prefix=''):
    """
    Check the dataclass ``obj``'s ``fields`` (:class:`Scaled`) against ``node``'s specs.

    Field ``f.field`` is ``f.scale`` times parameter ``prefix + f.parameter``
    (``Friction.viscous`` is ``friction.viscous``); a list comes back as a tuple. In place:
    the core's frozen dataclasses call this from ``__post_init__``, so that their bounds are
    the parameters' bounds.
    """
    for f in fields:
        spec_ = _INDEX[node][prefix + f.parameter]
        value = getattr(obj, f.field)
        if f.scale != 1.0:
            value = f.scale * spec_.check(value / f.scale)
        else:
            value = spec_.check(value)
        object.__setattr__(obj, f.field, tuple(value) if isinstance(value, list) else value)


def spec_dataclass(node, names, prefix=''):
    """
    Make a frozen dataclass whose fields ``names`` are ``node``'s parameters ``prefix + name``.

    A name is a field and its parameter, or a :class:`Scaled` field (the core's symbol for a
    multiple of the parameter). Each such field gets the parameter's default (a list as a
    tuple) and is checked against the parameter's spec after construction
    (:func:`check_fields`, before the class's own ``__post_init__``, if any). They come
    first, in the order given; fields the class annotates itself follow.
    ``cls.from_values(values)`` builds one from a ``{parameter: value}`` dict. So a core
    configuration states no default and no bound of its own.
    """
    fields_ = tuple(_as_scaled(n) for n in names)

    def wrap(cls):
        own = dict(cls.__dict__.get('__annotations__', {}))
        fields = {}
        for f in fields_:
            d = default(node, prefix + f.parameter)
            if f.scale != 1.0:
                d = f.scale * d
            fields[f.field] = type(d)
            setattr(cls, f.field, d)
        cls.__annotations__ = {**fields, **own}
        post = cls.__dict__.get('__post_init__')

        def __post_init__(self):
            check_fields(self, node, fields_, prefix)
            if post is not None:
                post(self)

        def from_values(klass, values, **more):
            return klass(**{f.field: (f.scale * values[prefix + f.parameter] if f.scale != 1.0
                                      else values[prefix + f.parameter]) for f in fields_},
                         **more)

        cls.__post_init__ = __post_init__
        cls.from_values = classmethod(from_values)
        cls.spec_fields = (node, prefix, fields_)
        return dataclass(frozen=True)(cls)

    return wrap


HALF_AXLE = Scaled('half_axle_length', 'wheel_separation', 0.5)


# --- the bag executables -------------------------------------------------------------------

RECORDER = [
    EXECUTOR,
    REALTIME_PRIORITY,
    _s('output', '', 'path of the MCAP file to write (required)', read_only=True),
    NameListSpec('topics', [], 'topic names to record, relative ones resolved in the node '
                 'namespace; empty: every topic discovered except hidden ones'),
    _s('overwrite', False, 'replace an existing output file instead of refusing to start',
       read_only=True),
    _s('discovery_period_s', 0.1, 'period of the graph scan for new topics', lo=0.001,
       hi=3600.0, unit='s'),
    NameListSpec('wait_for_topics', [], 'subscribe to nothing until each of these topics has '
                 'a publisher, then to every topic recorded (the lockstep nodes that must not '
                 'start without the recorder: their wait_for_subscribers)', read_only=True),
]

PLAYER = [
    EXECUTOR,
    REALTIME_PRIORITY,
    _s('bag', '', 'path of the MCAP file to play (required)', read_only=True),
    _s('rate', 1.0, 'playback speed factor (2 plays twice as fast)', lo=0.001, hi=1000.0),
    _s('start_offset_s', 0.0, 'part of the bag to skip from its first message', lo=0.0,
       hi=1e9, unit='s', read_only=True),
    _s('loop', False, 'play the bag again and again (never finishes)', read_only=True),
    NameListSpec('topics', [], 'topic names of the bag to play, as recorded; empty: all',
                 read_only=True),
    _s('publish_clock', False, "publish rosgraph_msgs/Clock on /clock from the messages' "
       'log_time (a /clock channel of the bag is then not played)', read_only=True),
    _s('clock_rate_hz', 0.0, 'with publish_clock, also publish /clock at this rate between '
       'messages (0: only with each message)', lo=0.0, hi=10000.0, unit='Hz', read_only=True),
    _s('recover', False, 'play a file without a summary (a killed recorder) up to its last '
       'complete chunk', read_only=True),
    _s('wait_for_subscribers_s', 5.0, 'wait up to this long for discovery before the first '
       'message: until every played topic has a matched subscriber and every subscription '
       'the graph shows is matched (0: do not wait)', lo=0.0, hi=3600.0, unit='s',
       read_only=True),
]


# --- wheel odometry (a ros2_control robot's joint_states -> odom) --------------------------

WHEEL_ODOMETRY = [
    EXECUTOR,
    REALTIME_PRIORITY,
    _s('time_mode', 'lockstep', "the loop's time mode: lockstep (joint_states keep the last 100, "
       'every sample answered) or realtime (the newest sample only)', choices=TIME_MODES,
       read_only=True),
    _s('odom_frame_id', 'odom', 'frame of the published pose (header.frame_id of odom)'),
    _s('base_frame_id', 'base_link', 'frame of the robot (child_frame_id of odom, twist in it)'),
    *_wheel_geometry(what=' (the identified or nominal one)'),
    *_wheel_names('in joint_states'),
    _s('position_feedback', False, 'integrate the change of the wheel angles (joint_states '
       'position) instead of the mean of two samples of the wheel speeds (velocity)'),
    _s('initial_pose', [0.0, 0.0, 0.0], 'pose x, y, yaw of base_link in odom at the first '
       'joint_states', lo=-1e6, hi=1e6, length=3, unit='m, m, rad', read_only=True),
    _enable_odom_tf('the transform odom_frame_id -> base_frame_id: the pose of odom'),
    _s('pose_covariance_diagonal', [1e-3, 1e-3, 1e-6, 1e-6, 1e-6, 1e-3],
       'odometry pose covariance diagonal x, y, z, roll, pitch, yaw', lo=0.0, hi=1e9,
       length=6),
    _s('twist_covariance_diagonal', [1e-3, 1e-6, 1e-6, 1e-6, 1e-6, 1e-3],
       'odometry twist covariance diagonal', lo=0.0, hi=1e9, length=6),
]


# --- the live view (path_visualizer: nav_msgs/Path and markers; viewer: Foxglove WebSocket) --


def _view_specs():
    """Return the parameters path_visualizer and viewer share: what is drawn, how often."""
    return [
        _s('publish_rate_hz', 10.0, "rate of the drawings (paths, markers) on the node's "
           'clock; only what changed is sent', lo=0.1, hi=1000.0, unit='Hz'),
        _s('path_min_distance', 0.02, 'a pose joins a path when it lies this far from the '
           'last one kept (0: every pose)', lo=0.0, hi=1e3, unit='m'),
        _s('max_path_poses', 5000, 'the newest poses a path keeps (older ones are dropped)',
           lo=1, hi=1_000_000),
        *_wheel_geometry(what=': the size of the drawn robot (and cart)'),
    ]


PATH_VISUALIZER = _view_specs()

VIEWER = [
    _s('host', '127.0.0.1', 'address the Foxglove WebSocket server listens on: 127.0.0.1 '
       'this machine only; 0.0.0.0 (or an interface address) opens it to the network',
       read_only=True),
    _s('port', 8765, 'TCP port of the WebSocket server (8765: the Foxglove app default; 0: '
       'any free port, the start-up line says which)', lo=0, hi=65535, read_only=True),
] + _view_specs()

# Every executable with parameters; NODE_SPECS stays the four nodes of the loop.
ALL_SPECS = {**NODE_SPECS, 'recorder': RECORDER, 'player': PLAYER,
             'wheel_odometry': WHEEL_ODOMETRY, 'path_visualizer': PATH_VISUALIZER,
             'viewer': VIEWER}
_INDEX.update({node: {s.name: s for s in specs} for node, specs in ALL_SPECS.items()})
