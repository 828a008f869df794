# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Parameter specifications of every node, and builders from parameter values to core configs.

One table per node: name, default, unit, description, range or choices. The ROS nodes
declare exactly these (with descriptors and ranges); the offline simulator reads the same
names from the same parameter files. Builders turn a ``{name: value}`` dict into the
validated core dataclasses and raise :class:`ParameterError` naming the bad parameter.
"""

from dataclasses import dataclass
import math

from .dynamic import ControllerConfig, CONTROLLERS, DynamicGains, LAWS, NominalParams, \
    PSI3_SOURCES
from .errors import ParameterError
from .kinematic import KinematicGains
from .model import Disturbance, Friction, PLANT_MODES, PlantConfig, RobotParams
from .reference import ReferenceConfig, SHAPES

TIME_MODES = ('lockstep', 'realtime')
TIMEOUT_ACTIONS = ('zero', 'brake')


@dataclass(frozen=True)
class ParamSpec:
    """
    One declared parameter.

    ``default``'s Python type fixes the ROS type (float, int, bool, str, list of float).
    ``lo``/``hi`` bound numbers (each element of a list); ``choices`` bound strings.
    """

    name: str
    default: object
    description: str
    lo: float = None
    hi: float = None
    choices: tuple = None
    length: int = None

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
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(name, f'expected an integer, got {value!r}')
            return int(self._check_number(value))
        return self._check_number(value)

    def _check_number(self, x):
        name = self.name
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise ParameterError(name, f'expected a number, got {x!r}')
        x = float(x) if not isinstance(self.default, int) or isinstance(self.default, bool) \
            else x
        if not math.isfinite(x):
            raise ParameterError(name, f'must be finite, got {x}')
        if self.lo is not None and x < self.lo:
            raise ParameterError(name, f'must be >= {self.lo}, got {x}')
        if self.hi is not None and x > self.hi:
            raise ParameterError(name, f'must be <= {self.hi}, got {x}')
        return x


def _s(*args, **kw):
    return ParamSpec(*args, **kw)


COMMON = [
    _s('time_mode', 'lockstep', 'lockstep: the plant owns /clock and steps once per command; '
       'realtime: wall-clock timers, newest data', choices=TIME_MODES),
    _s('control_rate_hz', 100.0, 'control (and lockstep step) rate [Hz]', lo=1.0, hi=10000.0),
    _s('world_frame_id', 'odom', 'world frame (REP 105) of poses: odometry and reference '
       'messages in another frame are dropped'),
    _s('base_frame_id', 'base_link', 'robot frame (REP 105) of twists, commands and wrenches; '
       'commands with an empty frame_id are taken as in this frame'),
]

REFERENCE = COMMON + [
    _s('shape', 'circle', 'reference shape', choices=SHAPES),
    _s('v_r', 0.5, 'reference forward speed v_r [m/s]', lo=-10.0, hi=10.0),
    _s('w_r', 0.125, 'reference yaw rate w_r [rad/s] (spiral: its growth rate [rad/s^2])',
       lo=-10.0, hi=10.0),
    _s('initial_pose', [0.0, 0.0, 0.0], 'reference start pose [x m, y m, yaw rad] in odom',
       lo=-1e6, hi=1e6, length=3),
    _s('period_s', 60.0, 'figure_eight period [s]', lo=0.1, hi=1e5),
    _s('waypoints', [0.0], 'waypoints shape: flat list x0, y0, x1, y1, ... [m] '
       '(ignored if waypoints_file is set)', lo=-1e6, hi=1e6),
    _s('waypoints_file', '', 'waypoints shape: text file of "x y" lines [m]'),
    _s('turn_rate', 0.5, 'waypoints shape: turn-in-place rate [rad/s]', lo=1e-3, hi=10.0),
    _s('teleop_timeout_s', 0.5, 'teleop: zero the reference velocity when no command '
       'arrived for this long [s] (0 disables)', lo=0.0, hi=1e4),
    _s('teleop_stamped', False, 'teleop: reference/cmd_vel carries geometry_msgs/TwistStamped '
       '(true) or geometry_msgs/Twist (false)'),
    _s('child_frame_id', 'reference', 'frame of the reference twist (the cart itself)'),
]

COMMANDER = COMMON + [
    _s('k1', 10.0, 'kinematic gain k1 of eq. 9 [1/s]', lo=0.0, hi=1e4),
    _s('k2', 8.0, 'kinematic gain k2 of eq. 9 [1/m^2]', lo=0.0, hi=1e4),
    _s('k3', 20.0, 'kinematic gain k3 of eq. 9 [1/m]', lo=0.0, hi=1e4),
    _s('v_max', 10.0, 'saturation of the commanded speed |v_c| [m/s]', lo=1e-3, hi=100.0),
    _s('w_max', 5.0, 'saturation of the commanded yaw rate |w_c| [rad/s]', lo=1e-3, hi=100.0),
    _s('reference_accel_required', False, 'lockstep: wait for reference/accel with the '
       "reference's stamp (true with reference_cart; false for references that send none)"),
    _s('input_timeout_s', 0.5, 'realtime: publish zero v_c when reference or odom is older '
       'than this [s] (0 disables)', lo=0.0, hi=1e4),
]

CONTROLLER = COMMON + [
    _s('controller', 'robust_adaptive', 'control law: robust_adaptive (eqs. 17-20), '
       'computed_torque, oracle (computed torque with the true model given as nominal), '
       'kinematic (no torque: the plant follows cmd_vel)', choices=CONTROLLERS),
    _s('law', 'proof', 'proof: the proof-consistent eqs. 19-20; printed_sign: the printed '
       'sign of the robust term; printed: printed sign and adaptation law (comparison only)',
       choices=LAWS),
    _s('nominal.mass', 50.0, 'nominal mass m_o [kg]', lo=1e-3, hi=1e5),
    _s('nominal.inertia', 6.0, 'nominal inertia I_o about C [kg m^2]', lo=1e-6, hi=1e5),
    _s('nominal.com_offset', 0.1, 'nominal distance d_o of C ahead of the axle [m]',
       lo=0.0, hi=10.0),
    _s('k4', [60.0, 60.0], 'velocity-error gain K4 = diag(k_v [N s/m], k_w [N m s])',
       lo=0.0, hi=1e6, length=2),
    _s('gamma', [500.0, 500.0, 500.0, 500.0], 'adaptation gain Gamma = diag(...) of eq. 20',
       lo=0.0, hi=1e9, length=4),
    _s('sigma', 1e-4, 'sigma-modification leakage of eq. 20 [1]', lo=0.0, hi=1e3),
    _s('eps', 1e-3, 'boundary layer eps of chi(s) = s + eps [m/s]', lo=1e-9, hi=1e3),
    _s('mu_max', [1000.0, 1000.0, 1000.0, 1000.0], 'projection bound of mu_hat',
       lo=0.0, hi=1e9, length=4),
    _s('mu_init', [0.0, 0.0, 0.0, 0.0], 'initial mu_hat', lo=0.0, hi=1e9, length=4),
    _s('boundary_layer_factor', 1.0, 'sampled-loop safeguard: eps_eff >= factor dt rho_hat / '
       'min(Mbar_o) (0 disables)', lo=0.0, hi=100.0),
    _s('psi3_source', 'commanded', 'acceleration in psi_3: commanded (vdot_c) or measured '
       '(filtered derivative of odometry)', choices=PSI3_SOURCES),
    _s('accel_filter_hz', 10.0, 'cut-off of the measured-acceleration filter [Hz]',
       lo=1e-3, hi=1e4),
    _s('input_timeout_s', 0.5, 'realtime: publish a zero wrench when odom or cmd_vel is older '
       'than this [s] (0 disables)', lo=0.0, hi=1e4),
]

PLANT = COMMON + [
    _s('mode', 'dynamic', 'dynamic: torque input on cmd_wrench (eq. 12); kinematic: ideal '
       'velocity plant driven by cmd_vel', choices=PLANT_MODES),
    _s('mass', 50.0, 'true mass m [kg]', lo=1e-3, hi=1e5),
    _s('inertia', 6.0, 'true inertia I about C [kg m^2]', lo=1e-6, hi=1e5),
    _s('com_offset', 0.1, 'true distance d of C ahead of the axle [m]', lo=0.0, hi=10.0),
    _s('wheel_radius', 0.165, 'wheel radius r [m]', lo=1e-4, hi=10.0),
    _s('half_axle_length', 0.28, 'half the distance between the wheels R [m]', lo=1e-4,
       hi=10.0),
    _s('friction.viscous', [0.0, 0.0], 'viscous friction [N s/m, N m s]', lo=0.0, hi=1e6,
       length=2),
    _s('friction.coulomb', [0.0, 0.0], 'Coulomb friction [N, N m]', lo=0.0, hi=1e6, length=2),
    _s('friction.coulomb_speed', 0.01, 'speed that smooths the Coulomb sign (tanh) [m/s]',
       lo=1e-6, hi=10.0),
    _s('disturbance.constant', [0.0, 0.0], 'constant disturbance [N, N m]', lo=-1e6, hi=1e6,
       length=2),
    _s('disturbance.amplitude', [0.0, 0.0], 'sinusoidal disturbance amplitude [N, N m]',
       lo=-1e6, hi=1e6, length=2),
    _s('disturbance.frequency_hz', 0.0, 'sinusoidal disturbance frequency [Hz]', lo=0.0,
       hi=1e4),
    _s('disturbance.step', [0.0, 0.0], 'step disturbance [N, N m]', lo=-1e6, hi=1e6, length=2),
    _s('disturbance.step_time_s', 0.0, 'time of the step disturbance [s]', lo=0.0, hi=1e9),
    _s('disturbance.noise_bound', [0.0, 0.0], 'bound of uniform noise [N, N m]', lo=0.0,
       hi=1e6, length=2),
    _s('disturbance.seed', 0, 'seed of the noise generator', lo=0, hi=2 ** 31 - 1),
    _s('wheel_torque_limit', 0.0, 'actuator saturation per wheel [N m] (0 = none)', lo=0.0,
       hi=1e6),
    _s('physics_rate_hz', 1000.0, 'RK4 integration rate [Hz]', lo=1.0, hi=1e6),
    _s('initial_pose', [0.0, -1.0, 0.0], 'start pose of base_link [x m, y m, yaw rad] in odom',
       lo=-1e6, hi=1e6, length=3),
    _s('initial_twist', [0.0, 0.0], 'start velocity [v m/s, w rad/s]', lo=-100.0, hi=100.0,
       length=2),
    _s('duration_s', 0.0, 'lockstep: stop stepping at this sim time [s] (0 = run until '
       'shut down)', lo=0.0, hi=1e9),
    _s('start_min_subscribers', 1, 'lockstep: start stepping once odom has this many matched '
       'subscribers (count observers such as a recorder to not miss t = 0)', lo=0, hi=1000),
    _s('step_timeout_s', 2.0, 'lockstep: report a step whose command has not arrived after '
       'this wall time [s], and republish the state', lo=0.01, hi=1e4),
    _s('cmd_timeout_s', 0.5, 'realtime: apply the timeout action when no command arrived for '
       'this long [s] (0 disables)', lo=0.0, hi=1e4),
    _s('timeout_action', 'zero', 'realtime command timeout: zero (coast) or brake (drive '
       'v, w to 0)', choices=TIMEOUT_ACTIONS),
    _s('pose_covariance_diag', [1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6],
       'odometry pose covariance diagonal [x, y, z, roll, pitch, yaw]', lo=0.0, hi=1e9,
       length=6),
    _s('twist_covariance_diag', [1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6],
       'odometry twist covariance diagonal', lo=0.0, hi=1e9, length=6),
    _s('publish_clock', True, 'publish /clock (lockstep: always; realtime: when true)'),
]

NODE_SPECS = {
    'reference_cart': REFERENCE,
    'kinematic_commander': COMMANDER,
    'dynamic_controller': CONTROLLER,
    'plant_simulator': PLANT,
}


def defaults(node):
    """Return ``{name: default}`` of a node's parameters."""
    return {s.name: (list(s.default) if isinstance(s.default, list) else s.default)
            for s in NODE_SPECS[node]}


def check_values(node, values):
    """Check each value against its spec; unknown names are an error. Return the full dict."""
    specs = {s.name: s for s in NODE_SPECS[node]}
    out = defaults(node)
    for name, value in values.items():
        if name == 'use_sim_time':
            continue
        if name not in specs:
            raise ParameterError(name, f'unknown parameter of {node}')
        out[name] = specs[name].check(value)
    return out


def reference_config(p, waypoints=None):
    """Build a :class:`ReferenceConfig` from ``reference_cart`` parameter values."""
    pts = waypoints if waypoints is not None else \
        (tuple(p['waypoints']) if p['shape'] == 'waypoints' else ())
    return ReferenceConfig(shape=p['shape'], v_r=p['v_r'], w_r=p['w_r'],
                           initial_pose=tuple(p['initial_pose']), period_s=p['period_s'],
                           waypoints=pts, turn_rate=p['turn_rate'],
                           max_step_s=min(0.01, 1.0 / p['control_rate_hz']))


def commander_gains(p):
    """Build :class:`KinematicGains` from ``kinematic_commander`` parameter values."""
    return KinematicGains(k1=p['k1'], k2=p['k2'], k3=p['k3'], v_max=p['v_max'],
                          w_max=p['w_max'])


def controller_config(p):
    """Build a :class:`ControllerConfig` from ``dynamic_controller`` parameter values."""
    gains = DynamicGains(k4=tuple(p['k4']), gamma=tuple(p['gamma']), sigma=p['sigma'],
                         eps=p['eps'], mu_max=tuple(p['mu_max']), mu_init=tuple(p['mu_init']),
                         boundary_layer_factor=p['boundary_layer_factor'],
                         psi3_source=p['psi3_source'], accel_filter_hz=p['accel_filter_hz'],
                         law=p['law'])
    nominal = NominalParams(p['nominal.mass'], p['nominal.inertia'], p['nominal.com_offset'])
    return ControllerConfig(kind=p['controller'], nominal=nominal, gains=gains)


def plant_config(p):
    """Build a :class:`PlantConfig` from ``plant_simulator`` parameter values."""
    robot = RobotParams(mass=p['mass'], inertia=p['inertia'], com_offset=p['com_offset'],
                        wheel_radius=p['wheel_radius'], half_axle_length=p['half_axle_length'])
    friction = Friction(viscous=tuple(p['friction.viscous']),
                        coulomb=tuple(p['friction.coulomb']),
                        coulomb_speed=p['friction.coulomb_speed'])
    dist = Disturbance(constant=tuple(p['disturbance.constant']),
                       amplitude=tuple(p['disturbance.amplitude']),
                       frequency_hz=p['disturbance.frequency_hz'],
                       step=tuple(p['disturbance.step']),
                       step_time_s=p['disturbance.step_time_s'],
                       noise_bound=tuple(p['disturbance.noise_bound']),
                       seed=int(p['disturbance.seed']))
    return PlantConfig(robot=robot, friction=friction, disturbance=dist,
                       wheel_torque_limit=p['wheel_torque_limit'],
                       physics_rate_hz=p['physics_rate_hz'], mode=p['mode'])


BUILDERS = {
    'reference_cart': reference_config,
    'kinematic_commander': commander_gains,
    'dynamic_controller': controller_config,
    'plant_simulator': plant_config,
}
