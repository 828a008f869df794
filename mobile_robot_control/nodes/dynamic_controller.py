# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
dynamic_controller: the robust adaptive torque law (paper eqs. 17-20) and its baselines.

Subscribes ``cmd_vel`` (TwistStamped ``v_c``), ``cmd_accel`` (AccelStamped ``vdot_c``) and
``odom``; publishes ``cmd_wrench`` (WrenchStamped in ``base_link``: ``force.x = F`` [N],
``torque.z = N`` [N m]) and ``controller_state`` (sensor_msgs/JointState used as a stamped,
named vector: names ``e_v, e_w, mu_hat_0..3, rho_hat, eps_eff, torque_demand, saturated``
in ``position``; ``torque_demand`` is the largest wheel torque the law asked for over
``wheel_torque_limit``, ``saturated`` 1 when above 1, i.e. when the command was shaped).
With ``command_interface: effort`` (or ``both``) it publishes the wheel torques
``Bbar_o^-1 taubar`` on ``effort_topic`` instead of (or beside) the wrench: a
``std_msgs/Float64MultiArray`` in the ``effort_joints`` order, what a ros2_control
``JointGroupEffortController`` takes.

Lockstep: one control step per stamp once the three inputs of that stamp have arrived; a
repeated stamp (the plant re-sent its state) re-sends the same wrench without adapting
twice (the effort command too: it carries the stamp in its layout, ``nodes/effort.py``).
Realtime: a step on each new ``cmd_vel`` (``command_source: velocity``, a nav2
``controller_server`` or teleop at its own rate: a step on each ``odom`` with the newest
``cmd_vel``, its ``vdot_c`` the command envelope's filtered rate). The effort path never goes
silent: a ros2_control ``JointGroupEffortController`` holds the last command it received, and
a real robot has no simulated plant's command timeout. Its watchdog (``cmd_vel_timeout``):
with ``cmd_vel`` older than that (the commander gone) it answers each ``odom`` with the
braking wrench of its nominal model (``DynamicController.brake``), bringing the robot to rest
without adapting; with ``odom`` older than that (a sensor or its driver stopped) it stops the
robot open loop from the last velocity it trusted (``DynamicController.stop_wrench``: the
envelope's deceleration along the nominal model), then sends zero efforts, at the control
rate. One warning when it fires, ERROR on ``/diagnostics`` until the inputs are back.

A lifecycle node (``rclpy.lifecycle``): unconfigured or inactive it sends zero efforts (in
real time at the control rate; in lockstep as the answer to each odometry), ``activate``
starts control, ``deactivate`` (and a SIGINT, a SIGTERM or a launch's end, in real time)
brakes to rest on the odometry (open loop when it is stale), then sends zeros. With
``managed: false`` (the default) it configures and activates itself at start-up.

The plant's odometry sets the loop's rate: the controller measures its period and, when it
is not this node's ``control_rate_hz``, logs one error and reports ``control_rate_mismatch``
(ERROR) on ``/diagnostics`` until the two agree. In lockstep the period is exact (consecutive
stamps) and the controller publishes no wrench meanwhile: sampled at another rate than the
plant holds its wrench, it would adapt and count dead time for the wrong period, and the
plant would report the steps it waits for. In real time the period is the median of the
last intervals, which odometry the node missed lengthens too (a loaded machine, a lossy
link): there the mismatch is reported and the controller goes on, stamps giving each step's
length, since stopping on an estimate would stop the robot whenever the machine is busy.
"""

from collections import deque
import math
import sys
import time

from geometry_msgs.msg import AccelStamped, Twist, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNodeMixin, TransitionCallbackReturn
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ..bag.cdr import odometry_from_cdr, twist_from_cdr, vectors_from_cdr, VectorsWriter, \
    Writers
from .conversions import finite, set_stamp
from .effort import EffortInterface
from .diagnostics import merge_status
from .executor import run
from .inputs import MAX_ACCEL, MAX_SPEED, StampSync, view_groups
from .loop_node import LoopNode, numbers, timing
from .parameters import ParamBinding, STARTUP_ONLY
from .qos import input_qos, LOOP_QOS
from .watchdog import ERROR, Watchdog
from ..core import params as P
from ..core.dynamic import DynamicController
from ..core.model import wheel_torques
from ..core.errors import ParameterError
from ..core.simulate import period_ns

MAX_DEAD_PERIODS = 10  # realtime: the boundary layer counts at most this much dead time
# realtime odometry period check: over the last RATE_WINDOW intervals (from RATE_MIN_SAMPLES
# on), the median must lie within RATE_TOLERANCE times the control period
RATE_WINDOW = 50
RATE_MIN_SAMPLES = 20
RATE_TOLERANCE = (0.6, 1.6)
STATS_WINDOW_S = 5.0  # diagnostics report latency percentiles over this last window
STATE_NAMES = ['e_v', 'e_w', 'mu_hat_0', 'mu_hat_1', 'mu_hat_2', 'mu_hat_3', 'rho_hat',
               'eps_eff', 'torque_demand', 'saturated', 'v_cmd', 'w_cmd']
REST_SPEED = 0.02  # |v| [m/s] and |w| [rad/s] below which a stopping robot is at rest
# realtime: no odometry for this many control periods and the robot is blind: it is sent the
# wrench that holds its predicted velocity, not left with the law's last one
LATE_PERIODS = 3
REST_ZEROS = 5  # realtime: a stop at rest is done once this many zeros have been sent
STOP_LIMIT_S = 2.5  # a stop not at rest by then ends on zeros (within executor.STOP_S)
ZERO = (0.0, 0.0)


class DynamicControllerNode(LifecycleNodeMixin, LoopNode):
    """
    Thin adapter over :class:`mobile_robot_control.core.dynamic.DynamicController`.

    A lifecycle node (``LifecycleNodeMixin`` over :class:`~.loop_node.LoopNode`): ``mode`` is
    ``control`` while active, ``stopping`` while it brakes to rest (deactivated, shut down,
    or a stop signal in real time), ``idle`` (zero efforts) otherwise.
    """

    def __init__(self, name='dynamic_controller', **kwargs):
        LoopNode.__init__(self, name, **kwargs)
        LifecycleNodeMixin.__init__(self)
        self.params = ParamBinding(self, 'dynamic_controller', P.CONTROLLER,
                                   builder=self._check, apply=self._apply,
                                   runtime_check=self._runtime_check)
        values = self.params.values
        self.controller = DynamicController(P.controller_config(values))
        self.lockstep = values['time_mode'] == 'lockstep'
        self.velocity_source = values['command_source'] == 'velocity'
        self.sync = StampSync(['cmd_vel', 'odom'] if self.velocity_source else
                              ['cmd_vel', 'cmd_accel', 'odom'])
        self.mode = 'idle'
        self._stopped = None      # a Future, set when a stop has come to rest
        self._zeros_sent = 0      # realtime: zeros sent since the stop came to rest
        self._stop_since_ns = None  # the odometry stamp at which the stop began braking
        self._blind = None        # realtime, odometry late: [predicted twist, stop start]
        self._sent = None         # (steady time [ns], wrench) of the last wrench published
        self._odom_arrival_ns = 0  # steady time of the last odometry taken
        self._step_steady_ns = None  # steady time of the last control step
        interface = values['command_interface']
        self.pub_wrench = self.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS) \
            if interface in ('wrench', 'both') else None
        self.effort = self.pub_effort = None
        if interface in ('effort', 'both'):
            self.effort = EffortInterface(values)
            self.pub_effort = self.create_publisher(Float64MultiArray, self.effort.topic,
                                                    LOOP_QOS)
        self.pub_state = self.create_publisher(JointState, 'controller_state', LOOP_QOS)
        # cmd_wrench: CDR bytes from a template of the frame; controller_state (while
        # subscribed): a kept message
        self._writers = Writers(VectorsWriter)
        self._state_msg = JointState(name=STATE_NAMES)
        inputs = input_qos(self.lockstep)
        # raw: the numbers read from the CDR bytes, no message objects (bag/cdr.py)
        if values['cmd_vel_stamped']:
            self.create_subscription(TwistStamped, 'cmd_vel', self._on_cmd, inputs, raw=True)
        else:
            self.create_subscription(Twist, 'cmd_vel', self._on_twist, inputs, raw=True)
        if not self.velocity_source:
            self.create_subscription(AccelStamped, 'cmd_accel', self._on_accel, inputs,
                                     raw=True)
        self.create_subscription(Odometry, 'odom', self._on_odom, inputs, raw=True)
        self.latest = {}
        self.last_step_ns = None
        self.cached = None
        self.steps = 0
        self.saturated_steps = 0
        self.watchdog = Watchdog(self.get_logger(), 'odom and cmd_vel', level=ERROR)
        self.control_period_ns = period_ns(values['control_rate_hz'])
        self._odom_intervals = deque(maxlen=RATE_WINDOW)
        self._last_odom_ns = None
        self.rate_mismatch = None  # what is wrong, while the odometry period is not ours
        # realtime: (steady time, odometry stamp -> wrench publish latency) [ns]; steady
        # time is time.monotonic_ns() (CLOCK_MONOTONIC, as rcl's steady clock, without an
        # rclpy Time object per call)
        self.latencies_ns = deque(maxlen=100_000)
        self.diagnostics.status = self._status
        if not self.lockstep:
            # the effort path at the control rate whatever comes in (zeros, a stop, the
            # watchdog's check), on the steady clock
            self.create_timer(self.period_s, self._tick,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.announce(timing(values), self._describe(values))
        if not values['managed']:
            self.trigger_configure()
            self.trigger_activate()

    def _describe(self, values):
        cfg = self.controller.config
        if cfg.kind == 'kinematic':
            return ('controller kinematic: the plant follows cmd_vel directly; this node '
                    'publishes no wrench')
        nom, g = cfg.nominal, cfg.gains
        text = (f'controller {cfg.kind} ({g.law} law); nominal m_o = {nom.mass:g} kg, '
                f'I_o = {nom.inertia:g} kg m^2, d_o = {nom.com_offset:g} m; '
                f'k4 = {numbers(g.k4)}')
        if cfg.kind == 'robust_adaptive':
            text += (f', gamma = {numbers(g.gamma)}, sigma = {g.sigma:g}, eps = {g.eps:g}, '
                     f'mu_init = {numbers(g.mu_init)}')
        text += (f'; wheel torque limit {g.wheel_torque_limit:g} N m ({g.saturation})'
                 if g.wheel_torque_limit > 0.0 else '; no wheel torque limit')
        env = self.controller.envelope
        text += (f'; envelope |v| <= {env.linear.v_max:g} m/s, {env.linear.accel:.3g} m/s^2, '
                 f'|w| <= {env.angular.v_max:g} rad/s, {env.angular.accel:.3g} rad/s^2, '
                 f'|v w| <= {env.lateral:.3g} m/s^2')
        if self.velocity_source:
            text += ('; velocity commands on cmd_vel' +
                     ('' if values['cmd_vel_stamped'] else ' (Twist)'))
        if not self.lockstep:
            timeout = values['cmd_vel_timeout']
            text += (f'; input timeout {timeout:g} s' if timeout > 0.0
                     else '; no input timeout')
        if values['managed']:
            text += '; managed: zero efforts until activated'
        return text

    def _check(self, values):
        """Build the controller's configuration; refuse what cannot run (ParameterError)."""
        if not values['cmd_vel_stamped'] and values['time_mode'] == 'lockstep':
            raise ParameterError('cmd_vel_stamped', 'false (geometry_msgs/Twist, no stamp) '
                                 'needs time_mode realtime: lockstep pairs inputs by stamp')
        return P.controller_config(values)

    # --- lifecycle (rclpy.lifecycle): what each transition does to the effort path ---------
    # The controller's publishers are ordinary ones, not rclpy's LifecyclePublisher: that one
    # publishes nothing while inactive, and a silent effort path leaves a ros2_control robot
    # on the last effort it received. Inactive, this node sends zeros instead.
    def on_configure(self, state):
        """Reset the adaptive state and the envelope; zero efforts until activated."""
        self.controller.reset()
        self._idle_unless_stopping()
        self._say('configured: zero efforts until activated')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        """Start control (the envelope starts from the measured velocity)."""
        self.controller.envelope.reset()
        self._blind = None
        self.mode = 'control'
        self._say('active: controlling')
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state):
        """Brake to rest, then zero efforts."""
        self.stop('deactivated')
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state):
        """Forget the adaptive state; zero efforts (after a stop still under way)."""
        self.controller.reset()
        self._idle_unless_stopping()
        self._say('cleaned up: unconfigured, zero efforts')
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        """Brake to rest, then zero efforts (finalized: zeros until the process ends)."""
        self.stop('shutting down')
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        """Brake to rest, then zero efforts; back to unconfigured."""
        self.stop('error')
        return TransitionCallbackReturn.SUCCESS

    def _idle_unless_stopping(self):
        """Zero efforts from now on, unless a stop still brakes the robot (it ends on them)."""
        if self.mode != 'stopping':
            self.mode = 'idle'

    def _say(self, what):
        """Log a transition's line once the node has started (not at its own start-up)."""
        if self.params.values['managed']:
            self.get_logger().info(what)

    def stop(self, why):
        """
        Brake to rest (closed loop on odometry, open loop when it is stale), then send zeros.

        Return a ``Future`` done once at rest and the zeros sent (at once when not
        controlling): :func:`~.executor.run` spins until then when a stop signal ends a
        real-time controller, so that the last command the robot holds is zero.
        """
        if self.mode == 'control':
            self.mode = 'stopping'
            self._stop_since_ns = None
            self.get_logger().info(f'{why}: braking to rest, then zero efforts')
        if self._stopped is None or self._stopped.done():
            self._stopped = Future()
        if self.mode == 'idle' or self.params.values['controller'] == 'kinematic':
            self.mode = 'idle'
            self._stopped.set_result(True)
        return self._stopped

    def stop_on_exit(self):
        """Realtime: brake to rest and send zeros before the process ends (executor.run)."""
        if self.lockstep:
            return None   # the plant owns time: nothing moves without this node's answers
        return self.stop('stop signal')

    def _at_rest(self, now_ns, twist):
        """
        End a stop that has come to rest: zero efforts from now on.

        In real time the stop is done (its ``Future``) once :data:`REST_ZEROS` zeros have gone
        out, one a control period: a process that ends then leaves the robot on zero even if
        a message of them is lost.
        """
        self.mode = 'idle'
        self._zeros_sent = 0
        self._publish(now_ns, ZERO, None)
        if self.lockstep:
            self._stop_done()

    def _stop_done(self):
        if self._stopped is not None and not self._stopped.done():
            self._stopped.set_result(True)

    def _status(self):
        st = {'steps': self.steps, 'saturated_steps': self.saturated_steps,
              'saturated': bool(self.cached and self.cached[1][-1] > 0.0)}
        if not self.lockstep:
            merge_status(st, self.watchdog.status())
        if self.rate_mismatch is not None:
            st['control_rate_mismatch'] = self.rate_mismatch
            st['_level'] = 2
            st['_message'] = f'control rate mismatch: {self.rate_mismatch}' + (
                '; no wrench' if self.lockstep else '')
        now = time.monotonic_ns()
        window = [lat for t, lat in self.latencies_ns if now - t < STATS_WINDOW_S * 1e9]
        if window:
            lat = sorted(window)
            st['latency_p50_ms'] = f'{lat[len(lat) // 2] * 1e-6:.3f}'
            st['latency_p99_ms'] = f'{lat[min(len(lat) - 1, int(0.99 * len(lat)))] * 1e-6:.3f}'
            st['latency_samples'] = len(lat)
        return st

    @property
    def period_s(self):
        """Nominal control period [s]."""
        return 1.0 / self.params.values['control_rate_hz']

    def _apply(self, values):
        # gains and model change at once; mu_hat and the acceleration filter go on
        self.controller.set_config(P.controller_config(values))

    def _runtime_check(self, old, new):
        # kinematic publishes no wrench and needs the plant in mode kinematic (a start-up
        # parameter there): once running, the loop cannot switch to or from it
        running = bool(self.latest)
        if running and (old['controller'] == 'kinematic') != (new['controller'] == 'kinematic'):
            raise ParameterError('controller', f"{old['controller']} -> {new['controller']}: "
                                 f'{STARTUP_ONLY} (and the plant with mode kinematic)')

    def _body_frames(self):
        return (self.params.values['base_frame_id'], '')

    def _on_cmd(self, data):
        got = self.read_cdr('cmd_vel', vectors_from_cdr, data)
        if got is not None:
            v = (got[2][0], got[3][2])
            self._input('cmd_vel', got[0], got[1], [(v, MAX_SPEED)], self._body_frames(), v)

    def _on_twist(self, data):
        # geometry_msgs/Twist (nav2's default): no stamp, no frame; stamped on arrival
        got = self.read_cdr('cmd_vel', twist_from_cdr, data)
        if got is not None:
            v = (got[0][0], got[1][2])
            self._input('cmd_vel', self.now_ns(), '', [(v, MAX_SPEED)], self._body_frames(), v)

    def _on_accel(self, data):
        got = self.read_cdr('cmd_accel', vectors_from_cdr, data)
        if got is not None:
            a = (got[2][0], got[3][2])
            self._input('cmd_accel', got[0], got[1], [(a, MAX_ACCEL)], self._body_frames(), a)

    def _on_odom(self, data):
        view = self.read_cdr('odom', odometry_from_cdr, data)
        if view is not None:
            self._input('odom', view.stamp_ns, view.frame_id, view_groups(view),
                        (self.params.values['odom_frame_id'],), view.twist)

    def _input(self, topic, stamp, frame_id, groups, frames, value):
        if not self.drops.accept_stamped(topic, stamp, frame_id, groups, frames,
                                         realtime=not self.lockstep):
            return
        self.latest[topic] = (stamp, value)
        if self.params.values['controller'] == 'kinematic':
            return
        if topic == 'odom':
            self._odom_arrival_ns = time.monotonic_ns()
            self._check_rate(stamp)
            if self.mode != 'control':
                self._not_controlling(stamp, value)
                return
        if self.mode != 'control':
            return
        if self.lockstep:
            self.sync.add(topic, stamp, value)
            ready = self.sync.ready()
            if ready is not None and self.rate_mismatch is None:  # lockstep: refused
                stamp, vals = ready
                accel = None if self.velocity_source else vals['cmd_accel']
                self._step(stamp, vals['cmd_vel'], accel, vals['odom'], self.period_s)
        elif topic == 'cmd_vel' and not self.velocity_source:
            self._step_realtime(stamp)
        elif topic == 'odom' and 'cmd_vel' in self.latest:
            if 'cmd_vel' in self._stale(self.now_ns()):
                self._brake(stamp)  # the commander has gone
            elif self.velocity_source or self._commander_late():
                self._step_realtime(stamp, hold_command=not self.velocity_source)

    def _not_controlling(self, stamp, twist):
        """
        Answer an odometry while not controlling: brake while stopping, else zeros.

        A stop ends at rest (``REST_SPEED``), or after ``STOP_LIMIT_S`` of the odometry's
        time whatever the speed (a disturbance the brake holds the robot against, a robot
        pushed): it must end on zeros, not on a held torque.
        """
        if self.mode == 'stopping':
            if self._stop_since_ns is None:
                self._stop_since_ns = stamp
            if abs(twist[0]) < REST_SPEED and abs(twist[1]) < REST_SPEED:
                self._at_rest(stamp, twist)
            elif stamp - self._stop_since_ns > STOP_LIMIT_S * 1e9:
                self.get_logger().info(f'not at rest {STOP_LIMIT_S:g} s after the stop began '
                                       f'({twist[0]:.2f} m/s, {twist[1]:.2f} rad/s): zero '
                                       'efforts')
                self._at_rest(stamp, twist)
            else:
                self._brake(stamp)
        elif self.lockstep:
            self._publish(stamp, ZERO, None)  # realtime: the timer sends them

    def _brake(self, stamp):
        self._publish(stamp, self.controller.brake(self.latest['odom'][1], self.period_s), None)

    def _check_rate(self, stamp):
        """Measure the odometry period; log and flag a mismatch with ours (and its end)."""
        last, self._last_odom_ns = self._last_odom_ns, stamp
        if last is None or stamp <= last:
            return  # the first, or a re-sent state
        ours = self.control_period_ns
        if self.lockstep:
            measured = stamp - last  # every step arrives, in order
            wrong = measured != ours
        else:
            self._odom_intervals.append(stamp - last)
            if len(self._odom_intervals) < RATE_MIN_SAMPLES:
                return
            measured = sorted(self._odom_intervals)[len(self._odom_intervals) // 2]
            wrong = not RATE_TOLERANCE[0] <= measured / ours <= RATE_TOLERANCE[1]
        if wrong and self.rate_mismatch is None:
            self.rate_mismatch = (f'odometry every {measured * 1e-6:.3f} ms, control_rate_hz '
                                  f"{self.params.values['control_rate_hz']:g} "
                                  f'({ours * 1e-6:.3f} ms)')
            self.get_logger().error(
                f'{self.rate_mismatch}: the plant runs at another control_rate_hz (or '
                'time_mode) than this node' + (
                    '; no wrench until they agree (restart with the same control_rate_hz)'
                    if self.lockstep else ', or this node misses odometry'))
        elif not wrong and self.rate_mismatch is not None:
            self.get_logger().info('odometry period matches control_rate_hz again: '
                                   'controlling')
            self.rate_mismatch = None

    def _commander_late(self):
        """
        Realtime, ``command_source: commander``: no control step for LATE_PERIODS periods.

        The commander answers each odometry with ``cmd_vel``; when its answers stop coming
        (it is gone, or starved), the controller steps on each odometry with the last
        ``cmd_vel`` held (until it is stale: then it brakes), so that the robot follows the
        last command rather than hold the law's last wrench, which may be an accelerating
        one. Off with the watchdog (``cmd_vel_timeout`` 0).
        """
        if self.params.values['cmd_vel_timeout'] <= 0.0 or self._step_steady_ns is None:
            return False
        return time.monotonic_ns() - self._step_steady_ns > LATE_PERIODS * self.control_period_ns

    def _step_realtime(self, stamp, hold_command=False):
        if 'odom' not in self.latest or self._stale(self.now_ns()):
            return  # a late command: the odometry's answer brakes
        if self.last_step_ns is not None and stamp < self.last_step_ns:
            return  # a late answer to an odometry stepped past (its stamp would go backwards)
        dt = self.period_s
        if self.last_step_ns is not None and stamp > self.last_step_ns:
            dt = min(max((stamp - self.last_step_ns) * 1e-9, 0.2 * dt), 5.0 * dt)
        # a held command (the commander late) has no acceleration: the envelope's rate of it
        accel = None if self.velocity_source or hold_command else \
            self.latest.get('cmd_accel', (0, (0.0, 0.0)))[1]
        # The plant holds this wrench from its first tick after it arrives: whole periods of
        # latency beyond the first are dead time, which widens the boundary layer (core).
        late_s = (self.now_ns() - stamp) * 1e-9
        periods_late = min(max(math.floor(late_s / self.period_s), 0), MAX_DEAD_PERIODS)
        self._step(stamp, self.latest['cmd_vel'][1], accel, self.latest['odom'][1], dt,
                   periods_late * self.period_s)

    def _stale(self, now):
        """Return the inputs (of odom, cmd_vel) older than ``cmd_vel_timeout`` or never seen."""
        timeout = self.params.values['cmd_vel_timeout']
        if timeout <= 0.0:
            return ()
        return tuple(t for t in ('odom', 'cmd_vel')
                     if t not in self.latest or now - self.latest[t][0] > timeout * 1e9)

    def _tick(self):
        """Realtime, every control period: the watchdog, and the efforts nothing else sends."""
        if self.params.values['controller'] == 'kinematic':
            return
        now = self.now_ns()
        stale = self._stale(now)
        timeout = self.params.values['cmd_vel_timeout']
        # stamped as the newest state known, as the law's answers are: a plant drops a
        # command whose stamp goes backwards. Before any state, as the oldest odometry this
        # node would still act on (cmd_vel_timeout): the first one, sampled before these
        # zeros went out, is then not answered with a stamp older than theirs
        if 'odom' in self.latest:
            stamp = self.latest['odom'][0]
        else:
            stamp = max(now - round(timeout * 1e9), 1) if now > 0 else now
        reason = None
        if self.mode == 'idle':
            self._blind = None
            self._publish(stamp, ZERO, None)   # unconfigured, inactive, or at rest after a stop
            self._zeros_sent += 1
            if self._zeros_sent >= REST_ZEROS:
                self._stop_done()
        elif self._odom_late(stale):
            wrench, twist, stopping = self._blind_wrench(stale)
            self._publish(stamp, wrench, None)
            if stopping and wrench == ZERO and self.mode == 'stopping':
                self._at_rest(stamp, twist)
            if 'odom' in stale and 'odom' in self.latest and self.mode == 'control':
                reason = (f'odom older than {timeout:g} s (cmd_vel_timeout): stopping open '
                          f'loop from {twist[0]:.2f} m/s, {twist[1]:.2f} rad/s, then zero '
                          'efforts')
        else:
            self._blind = None
            if 'cmd_vel' not in self.latest and self.mode == 'control':
                self._publish(stamp, ZERO, None)   # no command yet: zeros, not silence
            elif 'cmd_vel' in stale and self.mode == 'control':
                reason = (f'cmd_vel older than {timeout:g} s (cmd_vel_timeout): braking to '
                          'rest (nominal model)')
        # a node that is not controlling (stopping on a stop signal or a deactivation,
        # inactive) does not watch its inputs: no warning at its end when they stop first
        self.watchdog.update(reason, now, say=self.mode == 'control')

    def _odom_late(self, stale):
        """
        Whether no odometry came for LATE_PERIODS periods (or ever).

        With the watchdog off (``cmd_vel_timeout`` 0) only while stopping: a stop needs the
        odometry to end, and ends open loop without it.
        """
        if self.params.values['cmd_vel_timeout'] <= 0.0 and self.mode != 'stopping':
            return False
        if 'odom' not in self.latest or 'odom' in stale:
            return True
        return time.monotonic_ns() - self._odom_arrival_ns > LATE_PERIODS * self.control_period_ns

    def _blind_wrench(self, stale):
        """
        Return ``(wrench, twist, stopping)`` while the odometry is late: the robot is blind.

        From the velocity the nominal model predicts (the last odometry's, moved on by the
        wrench sent since: :meth:`DynamicController.predict`) the controller holds it
        (:meth:`DynamicController.hold_wrench`: no acceleration, where the robot would hold
        the law's last wrench) until the odometry is stale (``cmd_vel_timeout``), then stops
        the robot open loop from it (:meth:`DynamicController.stop_wrench`) and ends on zeros;
        while stopping (deactivated, a stop signal) it stops at once.
        """
        steady = time.monotonic_ns()
        if self._blind is None:
            if 'odom' in self.latest and self._sent is not None:
                sent_ns, wrench = self._sent
                twist = self.controller.predict(self.latest['odom'][1], wrench,
                                                max(steady - sent_ns, 0) * 1e-9)
            else:
                twist = self.latest.get('odom', (0, ZERO))[1]
            self._blind = [twist, None]   # the predicted twist, the stop's start [ns]
            self.controller.envelope.reset()   # back: commands ramp from the measured velocity
        twist, since = self._blind
        if since is None and (self.mode == 'stopping' or 'odom' in stale):
            since = self._blind[1] = steady
            if self.mode == 'stopping':
                self.get_logger().info(f'no odometry: stopping open loop from {twist[0]:.2f} '
                                       f'm/s, {twist[1]:.2f} rad/s')
        if since is None:
            return self.controller.hold_wrench(twist), twist, False
        return self.controller.stop_wrench(twist, (steady - since) * 1e-9), twist, True

    def _step(self, stamp, v_c, vdot_c, twist, dt, dead_time=0.0):
        if self.last_step_ns is not None and stamp == self.last_step_ns and self.cached:
            self._publish(stamp, *self.cached)  # a re-sent step: same wrench, no adaptation
            return
        out = self.controller.step(v_c, vdot_c, twist, dt, dead_time)
        saturated = out.demand > 1.0
        state = [*out.e, *out.mu_hat, out.rho_hat, out.eps_eff, out.demand, float(saturated),
                 *out.command]
        if not finite(*out.wrench, *state):
            self.drops.drop('cmd_wrench', 'non-finite result withheld')
            return
        self.last_step_ns = stamp
        self._step_steady_ns = time.monotonic_ns()
        self.steps += 1
        self.saturated_steps += int(saturated)
        if self.lockstep:
            self.sim_time_ns = stamp
        self.cached = (out.wrench, state)
        self._publish(stamp, out.wrench, state, measure=not self.lockstep)

    def _publish(self, t_ns, wrench, state, measure=False):
        frame = self.params.values['base_frame_id']
        self._sent = (time.monotonic_ns(), wrench)
        if self.pub_wrench is not None:  # first: the plant waits for it
            self.pub_wrench.publish(self._writers.get(frame).pack(
                t_ns, (float(wrench[0]), 0.0, 0.0, 0.0, 0.0, float(wrench[1]))))
        if self.pub_effort is not None:
            nominal = self.controller.config.nominal
            self.pub_effort.publish(self.effort.message_bytes(*wheel_torques(
                float(wrench[0]), float(wrench[1]), nominal.wheel_radius,
                nominal.half_axle_length), t_ns))
        if measure:  # real time: odometry stamp -> wrench publish
            now, latencies = time.monotonic_ns(), self.latencies_ns
            latencies.append((now, self.now_ns() - t_ns))
            # only the last window is kept: /diagnostics sorts it once a second, and at 1 kHz
            # a deque of the last 100,000 took 3 ms to sift, a missed period each second
            while now - latencies[0][0] >= STATS_WINDOW_S * 1e9:
                latencies.popleft()
        if state is not None and self.pub_state.get_subscription_count() > 0:  # only if heard
            st = self._state_msg
            st.header.frame_id = frame
            set_stamp(st.header.stamp, t_ns)
            st.position = state
            self.pub_state.publish(st)


def main(args=None):
    """Run the dynamic_controller node."""
    return run(DynamicControllerNode, args)


if __name__ == '__main__':
    sys.exit(main())
