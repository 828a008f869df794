# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
plant_simulator: the robot's dynamics (paper eqs. 1-12) integrated with RK4, or a MuJoCo robot.

``engine`` chooses the plant (:func:`~..physics.make_plant`): ``eq12``, the paper's model
integrated with RK4, or ``mujoco``, a rigid-body robot on a floor whose wheels can skid
(:mod:`~..physics.mujoco_plant`). Both behind the same topics, time modes and interfaces;
``odom`` is the body's true motion, ``joint_states`` the plant's wheels (angles, speeds, the
torque each motor applied), and ``/diagnostics`` reports the slip: the lateral speed of the
axle midpoint now and at its peak, and the wheels' slip ratios (all 0 on eq. 12).

Subscribes ``cmd_wrench`` (WrenchStamped: ``force.x = F``, ``torque.z = N``) or, in
``kinematic`` mode, ``cmd_vel`` (TwistStamped); publishes ``odom`` (nav_msgs/Odometry,
``odom`` -> ``base_link``, twist in ``base_link``), ``joint_states`` (wheel position,
velocity, effort, as ``joint_state_broadcaster`` does, named by ``wheel_joints``) and
``/clock``. With ``command_interface: effort`` it takes wheel torques instead of the wrench,
as the wheels of a gz_ros2_control robot do: a ``std_msgs/Float64MultiArray`` on
``effort_topic`` in the ``effort_joints`` order (what a ``JointGroupEffortController``
listens to), mapped to ``taubar = Bbar tau`` with the true wheel radius and half axle.

``odom`` -> ``base_link`` goes on ``/tf`` too (``enable_odom_tf``, when tf2_msgs is installed:
``nodes/tf.py``), the pose of ``odom`` with its stamp.

Lockstep: the plant owns time. It publishes its state at ``t_k``, waits for the command
stamped ``t_k``, holds it over one control period, and so on. While waiting it re-sends the
state every ``step_timeout_s / 4`` (the others answer a repeated stamp idempotently) and
reports a step that has waited longer than ``step_timeout_s``. Realtime: a wall timer at
``control_rate_hz``; when no command arrived for ``cmd_timeout_s`` the ``timeout_action``
applies (by default it brakes to rest), with one warning and ``/diagnostics`` at
WARN until commands return.

An effort command (Float64MultiArray) has no header. The controller writes the stamp it
answers into the array's layout (``nodes/effort.py``): with it, the lockstep plant takes a
command for the current step and drops a re-sent one for a step already taken, exactly as
for a wrench. A command without it (any other publisher) is taken, on arrival, as the
answer to the state published last: such a publisher must answer each state once. In real
time the newest command is held, as a wrench is.
"""

from collections import deque
import sys
import time

from geometry_msgs.msg import TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ..bag.cdr import clock_bytes, OdometryWriter, vectors_from_cdr, Writers
from .conversions import set_stamp
from .effort import effort_stamp_ns, EffortInterface, NO_HEADER
from .description import publish_description
from .diagnostics import merge_status
from .executor import run
from .inputs import MAX_SPEED, MAX_WRENCH
from .loop_node import LoopNode, numbers, timing
from .parameters import ParamBinding
from .qos import CLOCK_QOS, input_qos, LOOP_QOS
from .tf import TfPublisher
from .watchdog import Watchdog
from ..core import params as P
from ..core.model import braking_wrench, generalized_force
from ..core.frames import yaw_to_quaternion
from ..core.simulate import period_ns
from ..physics import check_config, make_plant

START_GRACE_S = 0.01  # lockstep: from the graph ready (matched events) to t = 0


def _plant_config(values):
    """Build the plant's configuration and refuse a robot that cannot be made."""
    config = P.plant_config(values)
    check_config(config)
    return config


class PlantSimulatorNode(LoopNode):
    """Thin adapter over a plant of :mod:`mobile_robot_control.physics` (eq. 12, MuJoCo)."""

    def __init__(self, name='plant_simulator', **kwargs):
        super().__init__(name, **kwargs)
        self.plant = None
        self.params = ParamBinding(self, 'plant_simulator', P.PLANT,
                                   builder=_plant_config, apply=self._apply,
                                   runtime_check=self._runtime_check)
        values = self.params.values
        self.plant = make_plant(P.plant_config(values), pose=values['initial_pose'],
                                twist=values['initial_twist'])
        self.lockstep = values['time_mode'] == 'lockstep'
        self.dt_ns = period_ns(values['control_rate_hz'])
        self.k = 0
        self.slip_peak = 0.0  # the largest lateral speed of the axle midpoint [m/s]
        self.wheel_slip_peak = 0.0  # the largest |slip ratio| of a wheel
        self.command = None
        self.command_ns = None
        self.timeouts = 0
        self.missed = 0
        self._ticks = deque(maxlen=200_000)  # realtime: (steady time, missed)
        self._prev_odom_ns = None
        self.done = Future()
        self.diagnostics.status = self._status
        self.tf_publisher = TfPublisher(self, values['enable_odom_tf'])
        # the robot's own description, latched for a recorder started at any time: what
        # identify takes the wheel geometry and the motor limit from (nodes/description.py)
        # (a model file's robot: the mass, inertia and geometry measured from it)
        rob = self.plant.config.robot
        measured = dict(values, mass=rob.mass, inertia=rob.inertia, com_offset=rob.com_offset,
                        wheel_radius=rob.wheel_radius, wheel_separation=2.0 * rob.half_axle_length,
                        wheel_torque_limit=self.plant.config.wheel_torque_limit)
        self.pub_description = publish_description(self, measured, values['engine'])
        # lockstep start: on the middleware's matched events (a subscriber of odom, a
        # publisher of the command), not by polling the graph
        matched = PublisherEventCallbacks(matched=self._on_matched, use_default_callbacks=False)
        self.pub_odom = self.create_publisher(Odometry, 'odom', LOOP_QOS,
                                              event_callbacks=matched)
        self.pub_joint = self.create_publisher(JointState, 'joint_states', LOOP_QOS)
        self.pub_clock = self.create_publisher(ClockMsg, '/clock', CLOCK_QOS)
        self._odom_writers = Writers(OdometryWriter)
        self._joint_msg = JointState()
        inputs = input_qos(self.lockstep)
        events = SubscriptionEventCallbacks(matched=self._on_matched,
                                            use_default_callbacks=False)
        self.wheel_joints = list(self.plant.config.wheel_joints)
        self.effort = None
        interface = values['command_interface']
        if values['mode'] == 'kinematic':
            subs = [self.create_subscription(TwistStamped, 'cmd_vel', self._on_twist, inputs,
                                             event_callbacks=events, raw=True)]
            self.input_topics = ['cmd_vel']
        else:
            self.input_topics, subs = [], []
            if interface in ('wrench', 'both'):
                subs.append(self.create_subscription(WrenchStamped, 'cmd_wrench',
                                                     self._on_wrench, inputs,
                                                     event_callbacks=events, raw=True))
                self.input_topics.append('cmd_wrench')
            if interface in ('effort', 'both'):
                self.effort = EffortInterface(values)
                subs.append(self.create_subscription(Float64MultiArray, self.effort.topic,
                                                     self._on_effort, inputs,
                                                     event_callbacks=events))
                self.input_topics.append(self.effort.topic)
        self.input_topic = self.input_topics[0]
        self._input_subs = subs
        self.watchdog = Watchdog(self.get_logger(), self.input_topic,
                                 period_s=1.0 / values['control_rate_hz'])
        # the timers run on rcl's steady clock; the node reads it as time.monotonic_ns()
        # (the same CLOCK_MONOTONIC, without an rclpy Time object per call)
        steady = self._steady_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._start_timer = None
        self.started = False
        # bringup holds the start until its recorder listens to every loop topic
        self._hold = False
        self._wait_since = None
        self._last_send = None
        self._step_reported = False  # the wait of the current step was reported
        self._waiting_said = False  # lockstep: "waiting for N subscribers" is said once
        self._wall_start_ns = None
        if self.lockstep:
            # the step watch (a missing command is re-sent after a quarter of the step
            # timeout, reported after it); the start comes with the matched events
            self._watch = self.create_timer(values['step_timeout_s'] / 4, self._lockstep_tick,
                                            clock=steady)
        else:
            self.create_timer(1.0 / values['control_rate_hz'], self._realtime_tick,
                              clock=steady)
            self._last_cmd_wall = None
        self.announce(timing(values), self._describe(values))
        if self.lockstep:
            # in one process the graph may be ready already: start from the executor (after
            # the grace), so that a hold set right after construction (bringup) still holds
            if self._ready_to_start():
                self._on_matched(None)
            else:
                self._say_waiting()

    def _describe(self, values):
        rob, cfg = self.plant.config.robot, self.plant.config
        x, y, yaw, v, w = self.plant.odometry()
        text = (f"{values['mode']} plant on {self.input_topic}, physics at "
                f"{values['physics_rate_hz']:g} Hz; m = {rob.mass:g} kg, I = {rob.inertia:g} "
                f'kg m^2, d = {rob.com_offset:g} m, r = {rob.wheel_radius:g} m, '
                f'R = {rob.half_axle_length:g} m')
        if cfg.wheel_torque_limit > 0.0:
            text += f', wheel torque limit {cfg.wheel_torque_limit:g} N m'
        if cfg.engine == 'mujoco':
            text += ('; engine mujoco: the robot of ' + cfg.model_file if cfg.model_file else
                     f'; engine mujoco: wheels {cfg.wheel_width:g} m wide of '
                     f'{cfg.wheel_mass:g} kg, floor friction {cfg.floor_friction:g}')
        else:
            text += '; engine eq12'
        fr, dist = cfg.friction, cfg.disturbance
        if any(fr.viscous) or any(fr.coulomb):
            text += f'; friction {numbers(fr.viscous)} viscous, {numbers(fr.coulomb)} Coulomb'
        if any(dist.constant) or any(dist.amplitude) or any(dist.step) or dist.has_noise:
            text += '; disturbance'
        text += f'; from ({x:g}, {y:g}, {yaw:g}) at ({v:g}, {w:g})'
        duration = values['duration_s']
        text += f', for {duration:g} s' if duration > 0.0 else ', until shut down'
        if not self.lockstep:
            timeout = values['cmd_timeout_s']
            text += (f"; command timeout {timeout:g} s: {values['timeout_action']}"
                     if timeout > 0.0 else '; no command timeout')
        return text

    @property
    def t_ns(self):
        """Return the simulated time of the current state [ns]."""
        return self.k * self.dt_ns

    def _runtime_check(self, old, new):
        # what the plant cannot take without a restart (a model file's robot, ...)
        if self.plant is not None:
            self.plant.check_config(P.plant_config(new))

    def _apply(self, values):
        # the motion, the time and the noise stream go on (mode and seed are start-up ones)
        self.plant.set_config(P.plant_config(values))
        if self.lockstep and hasattr(self, '_watch'):
            self._watch.timer_period_ns = round(values['step_timeout_s'] / 4 * 1e9)

    @property
    def hold(self):
        """Whether the lockstep start is held (bringup: until its recorder listens)."""
        return self._hold

    @hold.setter
    def hold(self, value):
        self._hold = bool(value)
        if not self._hold:
            self._on_matched(None)

    def _on_matched(self, _status):
        # The publisher side of a match comes first; the subscriber's side (its first
        # message delivered) a moment later: the start waits START_GRACE_S once ready
        # (after a match, or the end of a hold).
        if self._start_timer is None and self.lockstep and not self.started and \
                hasattr(self, '_watch') and self._ready_to_start():
            self._start_timer = self.create_timer(START_GRACE_S, self._graced_start,
                                                  clock=self._steady_clock)

    def _graced_start(self):
        self.destroy_timer(self._start_timer)
        self._start_timer = None
        self._try_start()

    def _status(self):
        st = {'sim_time_s': f'{self.t_ns * 1e-9:.3f}', 'steps': self.k,
              'timed_out_steps': self.timeouts, 'missed_periods': self.missed}
        now = time.monotonic_ns()
        ticks = [(t, m) for t, m in self._ticks if now - t < 5e9]
        if ticks:
            st['periods_last_5s'] = len(ticks)
            st['missed_last_5s'] = sum(m for _, m in ticks)
        if len(ticks) > 2:
            # how well the wall timer keeps the period (it keeps its grid: a late tick is
            # followed by an early one)
            gaps = sorted(b[0] - a[0] for a, b in zip(ticks, ticks[1:]))
            st['tick_interval_p1_ms'] = f'{gaps[len(gaps) // 100] * 1e-6:.3f}'
            st['tick_interval_p99_ms'] = f'{gaps[(99 * len(gaps)) // 100] * 1e-6:.3f}'
        lateral, ratios = self.plant.slip()
        st['lateral_slip_m_s'] = f'{lateral:.4f}'
        st['lateral_slip_peak_m_s'] = f'{self.slip_peak:.4f}'
        st['wheel_slip_ratio'] = f'{ratios[0]:.4f}, {ratios[1]:.4f}'
        st['wheel_slip_ratio_peak'] = f'{self.wheel_slip_peak:.4f}'
        if self.timeouts:
            st['_level'] = 1
            st['_message'] = f'{self.timeouts} lockstep steps timed out'
        if not self.lockstep:
            merge_status(st, self.watchdog.status())
        return st

    # --- inputs -------------------------------------------------------------------------
    def _on_wrench(self, data):
        got = self.read_cdr(self.input_topic, vectors_from_cdr, data)
        if got is not None:
            stamp, frame_id, force, torque = got
            self._on_command(stamp, frame_id, [(force + torque, MAX_WRENCH)],
                             (force[0], torque[2]))

    def _on_twist(self, data):
        got = self.read_cdr(self.input_topic, vectors_from_cdr, data)
        if got is not None:
            stamp, frame_id, linear, angular = got
            v = (linear[0], angular[2])
            self._on_command(stamp, frame_id, [(v, MAX_SPEED)], v)

    def _on_effort(self, msg):
        topic = self.effort.topic
        why = self.effort.wrong_length(msg)
        if why is not None:
            self.drops.drop(topic, why)
            return
        stamp = effort_stamp_ns(msg)
        if self.lockstep and stamp is not None and stamp > self.t_ns:
            if self.started and not self.done.done():
                self.drops.drop(topic, 'stamp ahead of the simulation')
            return
        if not self.drops.accept(topic, NO_HEADER, self.effort.groups(msg)):
            return
        rob = self.plant.config.robot
        command = generalized_force(*self.effort.torques(msg), rob.wheel_radius,
                                    rob.half_axle_length)
        if self.lockstep:
            if not self.started or self.done.done():
                return
            if stamp is not None and stamp < self.t_ns:
                return  # a re-sent command of a step already taken
            self._advance(command)
        else:
            # without a stamp, the arrival time stands for it (missed periods)
            self.command = command
            self.command_ns = self.now_ns() if stamp is None else stamp
            self._last_cmd_wall = time.monotonic_ns()

    def _on_command(self, stamp, frame_id, groups, command):
        frames = (self.params.values['base_frame_id'], '')
        if self.lockstep and stamp > self.t_ns:
            # Checked before accept(): a stamp ahead must not become the newest one seen, or
            # every command of the current step would then be dropped as going backwards.
            # Counted before the start and after the end too: every message taken is.
            self.drops.drop(self.input_topic, 'stamp ahead of the simulation')
            return
        if not self.drops.accept_stamped(self.input_topic, stamp, frame_id, groups, frames,
                                         realtime=not self.lockstep):
            return
        if self.lockstep:
            if not self.started or self.done.done():
                return
            if stamp < self.t_ns:
                return  # a re-sent command of a step already taken
            self._advance(command)
        else:
            self.command, self.command_ns = command, stamp
            self._last_cmd_wall = time.monotonic_ns()

    # --- lockstep -----------------------------------------------------------------------
    def _ready_to_start(self):
        need = self.params.values['start_min_subscribers']
        return (not self.hold and self.pub_odom.get_subscription_count() >= need
                and any(sub.get_publisher_count() > 0 for sub in self._input_subs))

    def _try_start(self):
        """Lockstep: start when the graph is ready (else say once what it waits for)."""
        if not self.lockstep or self.started or self.done.done() or not hasattr(self, '_watch'):
            return False
        if not self._ready_to_start():
            self._say_waiting()
            return False
        now = time.monotonic_ns()
        self.started = True
        self._wall_start_ns = now
        n = self.pub_odom.get_subscription_count()
        self.get_logger().info(f'lockstep: starting at t = {self.t_ns * 1e-9:g} s ({n} '
                               f"subscriber{'s' if n != 1 else ''} of odom)")
        self._send(now)
        return True

    def _lockstep_tick(self):
        if self.done.done():
            return
        if not self.started:
            self._try_start()  # a fallback to the matched events, every step_timeout_s / 4
            return
        now = time.monotonic_ns()
        timeout_ns = self.params.values['step_timeout_s'] * 1e9
        if now - self._last_send > timeout_ns / 4:
            waited = now - self._wait_since
            if waited > timeout_ns and not self._step_reported:
                self.timeouts += 1
                self._step_reported = True
                self.get_logger().warning(
                    f'lockstep step at t = {self.t_ns * 1e-9:.3f} s: no '
                    f'{" or ".join(self.input_topics)} '
                    f'after {waited * 1e-9:.1f} s (timed-out steps: {self.timeouts}); '
                    're-sending the state')
            self._send(now, first=False)

    def _say_waiting(self):
        if self._waiting_said:
            return
        self._waiting_said = True
        need = self.params.values['start_min_subscribers']
        waits = [f"{need} subscriber{'s' if need != 1 else ''} of odom (now "
                 f'{self.pub_odom.get_subscription_count()})'] if need else []
        waits.append(f'a publisher of {self.input_topic}')
        if self.hold:
            waits.append('the recorder')
        self.get_logger().info(f"lockstep: waiting for {' and '.join(waits)}")

    def _advance(self, command):
        self._integrate(command, self.dt_ns * 1e-9)
        self.k += 1
        duration = self.params.values['duration_s']
        self._send(time.monotonic_ns())
        if duration > 0.0 and self.t_ns >= round(duration * 1e9):
            self._finish()

    def _finish(self):
        wall = (time.monotonic_ns() - (self._wall_start_ns or 0)) * 1e-9
        rate = f', {self.k / wall:.0f} steps/s' if wall > 0.0 else ''
        self.get_logger().info(f'finished after {self.t_ns * 1e-9:g} s simulated ({self.k} '
                               f'steps in {wall:.1f} s of wall time{rate})')
        self.done.set_result(True)

    def _send(self, now, first=True):
        if first:
            self._wait_since = now
            self._step_reported = False
        self._last_send = now
        self._publish(self.t_ns)

    # --- realtime -----------------------------------------------------------------------
    def _realtime_tick(self):
        if self.done.done():
            return
        values = self.params.values
        now = time.monotonic_ns()
        timeout = values['cmd_timeout_s']
        command = self.command
        stale = (command is None or (timeout > 0.0 and now - self._last_cmd_wall > timeout * 1e9))
        if (self._prev_odom_ns is not None and self.command_ns is not None
                and self.command_ns < self._prev_odom_ns):
            self.missed += 1  # no answer yet to the previous odometry: a missed period
        if self._prev_odom_ns is not None and self.command_ns is not None:
            self._ticks.append((now, self.command_ns < self._prev_odom_ns))
        if stale:
            if values['mode'] == 'kinematic' or values['timeout_action'] == 'zero':
                command = (0.0, 0.0)  # zero wrench, or zero velocity (kinematic)
            else:
                _, _, _, v, w = self.plant.odometry()
                command = braking_wrench(v, w, self.plant.config.robot)
        # fired once commands have come and stopped (before the first one the plant waits)
        self.watchdog.update(self._timeout_reason(timeout) if stale and self._last_cmd_wall
                             is not None else None, now)
        if not self.started:
            self.started, self._wall_start_ns = True, now
        self._integrate(command, self.dt_ns * 1e-9)
        self.k += 1
        duration = values['duration_s']
        self._prev_odom_ns = self.now_ns()
        self._publish(self._prev_odom_ns, clock_ns=self.t_ns)
        if duration > 0.0 and self.t_ns >= round(duration * 1e9):
            self._finish()

    def _timeout_reason(self, timeout):
        values = self.params.values
        if values['mode'] == 'kinematic':
            action = 'zero velocity'
        elif values['timeout_action'] == 'zero':
            action = 'zero wrench, coasting'
        else:
            action = 'braking to rest'
        return f'no {self.input_topic} for {timeout:g} s (cmd_timeout_s): {action}'

    # --- shared -------------------------------------------------------------------------
    def _integrate(self, command, dt):
        plant = self.plant
        before = plant.snapshot()
        try:
            plant.step(command, dt)
            diverged = plant.diverged()
        except (ValueError, OverflowError, ZeroDivisionError):  # math.cos(inf), ...
            diverged = True
        if diverged:
            # a command within the input limits can still blow the dynamics up (no wheel
            # torque limit): hold the last finite state rather than die or publish inf
            plant.restore(before)
            plant.t += dt
            self.drops.drop('odom', 'diverged step withheld: state held')
        lateral, ratios = plant.slip()
        self.slip_peak = max(self.slip_peak, abs(lateral))
        self.wheel_slip_peak = max(self.wheel_slip_peak, abs(ratios[0]), abs(ratios[1]))

    def _publish(self, header_ns, clock_ns=None):
        # odom and /clock as CDR bytes packed into a template of the frames and covariances
        # (bag/cdr.py); joint_states, a kept message, only while someone listens
        values = self.params.values
        if self.lockstep:
            self.sim_time_ns = header_ns
        x, y, yaw, v, w = self.plant.odometry()
        writer = self._odom_writers.get(values['odom_frame_id'], values['base_frame_id'],
                                        tuple(values['pose_covariance_diagonal']),
                                        tuple(values['twist_covariance_diagonal']))
        odom_pose = (float(x), float(y), 0.0, *yaw_to_quaternion(yaw))
        odom = writer.pack(header_ns, odom_pose, (float(v), 0.0, 0.0, 0.0, 0.0, float(w)))
        # joint_states is built and sent only while someone listens (wheel_odometry, a
        # recorder, a ros2_control view): no subscriber, no work
        joints = self.pub_joint.get_subscription_count() > 0
        if joints:
            joint = self._joint_msg
            set_stamp(joint.header.stamp, header_ns)
            joint.name = self.wheel_joints
            # the plant's wheels: angles, speeds, and the torques their motors applied
            joint.position, joint.velocity, joint.effort = self.plant.joint_state()
        clock = clock_bytes(header_ns if clock_ns is None else clock_ns)
        # the critical path goes first: /clock in lockstep (it moves the reference cart),
        # odom in real time (the commander answers it)
        if self.lockstep:
            self.pub_clock.publish(clock)
            if joints:
                self.pub_joint.publish(self._joint_msg)
            self.pub_odom.publish(odom)
        else:
            self.pub_odom.publish(odom)
            if joints:
                self.pub_joint.publish(self._joint_msg)
            if values['publish_clock']:
                self.pub_clock.publish(clock)
        self.tf_publisher.publish_pose(header_ns, values['odom_frame_id'],
                                       values['base_frame_id'], odom_pose)


def main(args=None):
    """Run the plant_simulator node."""
    return run(PlantSimulatorNode, args)


if __name__ == '__main__':
    sys.exit(main())
