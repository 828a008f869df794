# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Robust adaptive torque-level controller (paper eqs. 17-20) and its baselines.

Velocity error ``e = v_c - v``; control in the ``taubar = (F, N)`` space::

    taubar  = K4 e + Vbar_o(w) v_c + Mbar_o vdot_c + rho_hat e / chi(||e||)       (17-19)
    rho_hat = mu_hat^T psi,  psi = (1, ||qdot||, ||qdot|| ||a||, |w|)
    mu_hat' = Gamma (psi ||e||^2 / chi(||e||) - sigma mu_hat),  chi(s) = s + eps     (20)

Deviations from the printed paper (docs/theory.md, "Corrections to the paper" and "Toward a
deployable controller"):

* Sign of the robust term: (18)-(19) print ``- rho_hat e / chi``; the proof's eq. (25) needs
  ``Mbar_o e' = -K4 e + eta - (robust term)``, i.e. ``+ rho_hat e / chi`` here.
  ``law='printed_sign'`` keeps the printed sign (test_dynamic.py shows it is worse).
* Adaptation law: (20) prints ``psi ||psi||^2 / chi(||psi||)``; the proof (26) uses
  ``psi ||e||^2 / chi(||e||)``. ``law='printed'`` uses the printed sign and form.
* Sampled-loop safeguards the paper does not discuss: the boundary layer is widened to
  ``eps_eff = max(eps, boundary_layer_factor * dt * rho_hat / min(Mbar_o))`` so that the
  robust term's small-error gain ``rho_hat / eps_eff`` cannot destabilise the sampled loop,
  and ``mu_hat`` is projected onto ``[0, mu_max]`` after each Euler step of eq. 20.
* ``psi_3`` needs an acceleration ``a``: the commanded ``vdot_c`` by default
  (``psi3_source='commanded'``); the low-pass filtered derivative of the measured velocity
  closes a fast algebraic loop and is offered as ``'measured'``.

The law is written over plain floats or numpy arrays (``xp``), so that the batch simulator
uses the very same function.
"""

from dataclasses import dataclass, field, replace
import math

from .envelope import Envelope, EnvelopeConfig
from .errors import ParameterError
from .model import wheel_torques, yaw_inertia
from .spec import CONTROLLERS, default, HALF_AXLE, LAWS, PSI3_SOURCES, spec_dataclass  # noqa: F401

_C = 'dynamic_controller'
# the controller's brake (DynamicController.brake): below the envelope's deceleration limit
# the speed decays with this time constant [s]
BRAKE_TAU_S = 0.1


@spec_dataclass(_C, ('mass', 'inertia', 'com_offset', 'wheel_radius', HALF_AXLE),
                prefix='nominal.')
class NominalParams:
    """The controller's belief about the robot: ``m_o, I_o, d_o`` (no friction, no disturbance)."""

    @property
    def mbar_diag(self):
        """Diagonal of ``Mbar_o``."""
        return (self.mass, yaw_inertia(self.mass, self.inertia, self.com_offset))


@spec_dataclass(_C, ('k4', 'gamma', 'sigma', 'eps', 'mu_max', 'mu_init',
                     'boundary_layer_factor', 'psi3_source', 'accel_filter_hz', 'law',
                     'wheel_torque_limit', 'saturation', 'anti_windup', 'robust_weighting'))
class DynamicGains:
    """
    Tunables of eqs. 17-20 and the sampled-loop safeguards.

    Defaults: the paper's ``K4 = 60``; ``Gamma``, ``sigma``, ``eps`` tuned for a 100 Hz control
    rate (the paper's ``Gamma = 5 I, sigma = 0.1`` barely helps: docs/theory.md).
    """

    def __post_init__(self):
        for i, (a, b) in enumerate(zip(self.mu_init, self.mu_max)):
            if a > b:
                raise ParameterError('mu_init', f'component {i} ({a}) exceeds mu_max ({b})')


@dataclass(frozen=True)
class ControllerConfig:
    """
    Which controller, with which nominal model and gains.

    ``oracle`` is computed torque whose nominal parameters equal the plant's true ones: the
    offline simulator and the bringup substitute them; a standalone node uses ``nominal``.
    """

    kind: str = default(_C, 'controller')
    nominal: NominalParams = field(default_factory=NominalParams)
    gains: DynamicGains = field(default_factory=DynamicGains)
    envelope: EnvelopeConfig = field(default_factory=EnvelopeConfig)

    def __post_init__(self):
        if self.kind not in CONTROLLERS:
            raise ParameterError('controller', f"must be one of {', '.join(CONTROLLERS)}; "
                                               f'got {self.kind!r}')

    @property
    def robust(self):
        """Whether the robust adaptive term is active."""
        return self.kind == 'robust_adaptive'


@dataclass(frozen=True)
class TrueModel:
    """The plant's true ``m, I, d`` as the oracle's nominal model: per-robot arrays allowed."""

    mass: object
    inertia: object
    com_offset: object
    wheel_radius: object
    half_axle_length: object


def substitute_baseline(config, plant_mode, robot=None):
    """
    Return ``(config, plant_mode)`` of a closed loop: the one place baselines change it.

    ``kinematic`` (the "perfect velocity tracking" assumption) drives an ideal velocity
    plant, and a plant in ``kinematic`` mode can only be driven by ``v_c``; ``oracle`` is
    computed torque whose nominal model is the plant's true ``robot`` (``mass``, ``inertia``,
    ``com_offset``: floats, or arrays of a batch; ``None`` leaves the nominal model as it is,
    for a caller that learns the true model later). The offline simulator, the batch
    simulator and the one-process ROS bringup call this.
    """
    if config.kind == 'kinematic':
        plant_mode = 'kinematic'
    elif plant_mode == 'kinematic':
        config = replace(config, kind='kinematic')
    if config.kind == 'oracle' and robot is not None:
        true = (robot.mass, robot.inertia, robot.com_offset, robot.wheel_radius,
                robot.half_axle_length)
        nominal = (NominalParams if isinstance(robot.mass, (int, float)) else TrueModel)(*true)
        config = replace(config, nominal=nominal)
    return config, plant_mode


def _clip(x, lo, hi, xp):
    if xp is math:
        return min(max(x, lo), hi)
    return xp.clip(x, lo, hi)


def shape_wrench(force, torque, r, half_axle, limit, mode='scale', xp=math):
    """
    Shape ``taubar = (F, N)`` so that no wheel torque exceeds ``limit``; return ``(F, N, demand)``.

    The wheel torques are ``Bbar^-1 taubar``: ``tau_R = a + b``, ``tau_L = a - b`` with
    ``a = r F / 2`` and ``b = r N / (2 R)``. ``demand = max(|tau_R|, |tau_L|) / limit`` (0
    without a limit): above 1 the command is saturated and shaped, by ``mode``:

    * ``scale``: both wheel torques times ``1 / demand``: the direction of ``(F, N)`` is kept
      (the robot follows the commanded path, slower);
    * ``turn_priority``: ``b`` clipped to the limit first, ``a`` to what is left
      (``limit - |b|``): heading errors are corrected before speed.

    >>> shape_wrench(100.0, 0.0, 0.2, 0.25, 5.0)
    (50.0, 0.0, 2.0)
    """
    if not limit > 0.0:
        return force, torque, 0.0 * force
    tr, tl = wheel_torques(force, torque, r, half_axle)
    peak = max(abs(tr), abs(tl)) if xp is math else xp.maximum(abs(tr), abs(tl))
    demand = peak / limit
    if mode == 'scale':
        s = 1.0 / max(demand, 1.0) if xp is math else 1.0 / xp.maximum(demand, 1.0)
        return force * s, torque * s, demand
    if xp is math and demand <= 1.0:
        return force, torque, demand
    b = _clip(0.5 * r * torque / half_axle, -limit, limit, xp)
    room = limit - abs(b)
    a = _clip(0.5 * r * force, -room, room, xp)
    if xp is math:
        return 2.0 * a / r, 2.0 * half_axle * b / r, demand
    ok = demand <= 1.0
    return (xp.where(ok, force, 2.0 * a / r), xp.where(ok, torque, 2.0 * half_axle * b / r),
            demand)


def control_law(v_c, w_c, vdot_c, wdot_c, v, w, a_norm, mu, nominal, gains, dt, robust,
                xp=math, dead_time=0.0):
    """
    Evaluate eqs. 17-20 once; return ``(F, N, mu_next, rho_hat, eps_eff, demand)``.

    ``mu`` is the 4-tuple ``mu_hat`` (floats or arrays); ``a_norm`` the ``||a||`` of ``psi_3``.
    Without ``robust`` this is computed torque (Fierro-Lewis backstepping, nominal model).

    ``dead_time`` [s] is the time between the measurement and the start of the period over
    which the wrench is held (0 offline and in lockstep; in real time, the measured latency
    when it exceeds a period). The sampled-loop boundary layer widens with it: a loop that
    acts ``d`` periods late sees ``(1 + d)`` times the gain ``rho_hat dt / eps`` per period
    that the layer bounds (not in the paper; ``test_core_dynamic`` shows the need).

    Beyond the paper (``docs/theory.md``; ``test_core_dynamic`` shows each is needed):

    * the robust term is ``rho_hat W e / chi`` with ``W = diag(Mbar_o) / min(diag(Mbar_o))``
      (``robust_weighting='inertia'``): the proof's eq. 26 needs only
      ``e^T W e >= ||e||^2``, i.e. ``W >= I``, and each channel's sampled-loop gain per
      period, ``dt rho_hat W_ii / (chi Mbar_o,ii) = dt rho_hat / (chi min(Mbar_o))``, is the
      one the boundary layer already bounds; the heavy channel gets its share;
    * the command is shaped to ``wheel_torque_limit`` (:func:`shape_wrench`; ``demand`` > 1
      when it was), and while it is saturated only the ``-sigma mu_hat`` leak of eq. 20 acts
      (``anti_windup``, conditional integration): the error a saturated actuator cannot
      reduce then does not integrate into ``mu_hat``.
    """
    m_o, d_o = nominal.mass, nominal.com_offset
    mi_o = yaw_inertia(m_o, nominal.inertia, d_o)
    ev, ew = v_c - v, w_c - w
    # K4 e + Vbar_o(w) v_c + Mbar_o vdot_c
    force = gains.k4[0] * ev - m_o * d_o * w * w_c + m_o * vdot_c
    torque = gains.k4[1] * ew + m_o * d_o * w * v_c + mi_o * wdot_c
    limit, r_o, big_r_o = gains.wheel_torque_limit, nominal.wheel_radius, \
        nominal.half_axle_length
    if not robust:
        force, torque, demand = shape_wrench(force, torque, r_o, big_r_o, limit,
                                             gains.saturation, xp)
        return force, torque, mu, 0.0 * ev, gains.eps + 0.0 * ev, demand
    e_norm = xp.sqrt(ev * ev + ew * ew)
    q_norm = xp.sqrt(v * v + (d_o * w) ** 2 + w * w)
    psi = (1.0 + 0.0 * ev, q_norm, q_norm * a_norm, abs(w))
    rho = mu[0] * psi[0] + mu[1] * psi[1] + mu[2] * psi[2] + mu[3] * psi[3]
    # Sampled-loop safeguard: keep rho/eps_eff below ~min(Mbar_o)/dt.
    m_min = min(m_o, mi_o)
    eps_eff = gains.eps
    if gains.boundary_layer_factor > 0.0:
        layer = gains.boundary_layer_factor * (dt + dead_time) * rho / m_min
        eps_eff = max(eps_eff, layer) if xp is math else xp.maximum(eps_eff, layer)
    chi = e_norm + eps_eff
    k = rho / chi
    if gains.robust_weighting == 'inertia':
        w_v, w_w = m_o / m_min, mi_o / m_min
    else:
        w_v = w_w = 1.0
    sign = 1.0 if gains.law == 'proof' else -1.0   # printed (18)-(19): -rho e / chi
    force = force + sign * k * w_v * ev
    torque = torque + sign * k * w_w * ew
    force, torque, demand = shape_wrench(force, torque, r_o, big_r_o, limit, gains.saturation,
                                         xp)
    if gains.law == 'printed':
        # printed (20): psi ||psi||^2 / chi(||psi||)
        p_norm = xp.sqrt(sum(p * p for p in psi))
        drive = p_norm * p_norm / (p_norm + eps_eff)
    else:
        # proof (26): psi ||e||^2 / chi(||e||)
        drive = e_norm * e_norm / chi
    if gains.anti_windup and limit > 0.0:
        # conditional integration: a saturated command leaves only the sigma leak
        drive = (0.0 if demand > 1.0 else drive) if xp is math else \
            xp.where(demand > 1.0, 0.0, drive)
    rates = [gains.gamma[i] * (psi[i] * drive - gains.sigma * mu[i]) for i in range(4)]
    mu_next = tuple(_clip(mu[i] + dt * rates[i], 0.0, gains.mu_max[i], xp) for i in range(4))
    return force, torque, mu_next, rho, eps_eff, demand


@dataclass
class ControlOutput:
    """One sample of the controller."""

    wrench: tuple
    e: tuple
    mu_hat: tuple
    rho_hat: float
    eps_eff: float
    demand: float = 0.0
    command: tuple = (0.0, 0.0)        # the command followed: v_c through the envelope
    command_rate: tuple = (0.0, 0.0)   # its derivative, fed forward as vdot_c


class DynamicController:
    """
    The dynamic controller with explicit state (``mu_hat``, the acceleration filter).

    ``step(v_c, vdot_c, twist, dt)`` returns a :class:`ControlOutput` with the wrench
    ``(F, N)`` to hold over the next ``dt`` and advances ``mu_hat`` (Euler, projected).
    With ``xp=numpy`` every input may be an array, one entry per robot (the batch
    simulator): the nodes, the offline and the batch simulator all step this class.
    """

    def __init__(self, config, xp=math):
        self.config = config
        self.xp = xp
        self.envelope = Envelope(config.envelope, config.nominal,
                                 config.gains.wheel_torque_limit, xp)
        self.reset()

    def reset(self):
        """Return to the initial adaptive state (and forget the commands sent)."""
        self.mu_hat = tuple(self.config.gains.mu_init)
        self._prev_twist = None
        self._accel = (0.0, 0.0)
        self.envelope.reset()

    def set_config(self, config):
        """Change gains or model, keeping the adaptive state (clipped to the new bounds)."""
        self.config = config
        g = config.gains
        self.mu_hat = tuple(_clip(m, 0.0, hi, self.xp) for m, hi in zip(self.mu_hat, g.mu_max))
        self.envelope.configure(config.envelope, config.nominal, g.wheel_torque_limit)

    def hold_wrench(self, twist):
        """
        Return the wrench ``(F, N)`` that keeps the nominal robot at ``twist`` (no acceleration).

        Eq. 12 of the nominal model with ``v' = w' = 0`` and no friction or disturbance:
        ``Vbar_o(w) (v, w)``, i.e. ``F = -m_o d_o w^2``, ``N = m_o d_o v w``. What the node
        sends while the odometry is late (a few periods): a ros2_control effort controller
        would otherwise hold the law's last wrench, which may be an accelerating one, blind.
        Shaped to the torque limit.
        """
        g, nom = self.config.gains, self.config.nominal
        v, w = twist
        md = nom.mass * nom.com_offset
        force, torque, _ = shape_wrench(-md * w * w, md * v * w, nom.wheel_radius,
                                        nom.half_axle_length, g.wheel_torque_limit,
                                        g.saturation)
        return force, torque

    def predict(self, twist, wrench, dt):
        """
        Return the twist of the nominal robot ``dt`` [s] after ``twist`` under ``wrench``.

        One Euler step of eq. 12 with the nominal model (no friction, no disturbance):
        ``v' = F / m_o + d_o w^2``, ``w' = (N - m_o d_o v w) / (I_o + m_o d_o^2)``. The node's
        guess of the velocity the robot has reached when its odometry stops coming: the last
        wrench it sent acted since the last odometry (a few periods at most).
        """
        nom = self.config.nominal
        v, w = twist
        m, d = nom.mass, nom.com_offset
        mi = yaw_inertia(m, nom.inertia, d)
        return (v + dt * (wrench[0] / m + d * w * w),
                w + dt * (wrench[1] - m * d * v * w) / mi)

    def _decel(self, x, lim):
        """Return the envelope's deceleration of one axis (``inf``: ``|x|`` over 0.5 s)."""
        return lim.decel if math.isfinite(lim.decel) else abs(x) / 0.5

    def brake(self, twist, dt=0.0):
        """
        Return the wrench ``(F, N)`` that brings the robot to rest: no command to follow.

        Closed loop on the measured ``twist``, per axis: the deceleration ``min(a, |x| / tau)``
        toward zero, ``tau = max(BRAKE_TAU_S, 5 dt)`` (a sampled loop of period ``dt`` stays
        well damped), ``a`` the envelope's deceleration limit
        (what the tyres and motors give, :mod:`.envelope`; ``inf``: over 0.5 s), applied
        through the nominal model (``Mbar_o`` times it, plus :meth:`hold_wrench`), shaped to
        ``wheel_torque_limit``; the adaptive state is left alone. From 0.5 m/s on the paper's
        robot (1.21 m/s^2) it is at rest (|v| < 0.05 m/s) 0.4 s later; a time constant of
        0.5 s on the whole speed (the plant's brake, :func:`.model.braking_wrench`) took
        1.15 s. The node sends it when ``cmd_vel`` has gone stale and when it stops the
        robot (deactivated, a stop signal): the robust law asked for ``v_c = 0`` would keep
        adapting, and its boundary layer chatter about rest in a loaded real-time loop. The
        envelope forgets the commands it sent: the next one ramps from the velocity the robot
        has then.
        """
        g, nom = self.config.gains, self.config.nominal
        self.envelope.reset()   # commands that come back start from the velocity then
        mi = yaw_inertia(nom.mass, nom.inertia, nom.com_offset)
        out = []
        for x, inertia, lim in ((twist[0], nom.mass, self.envelope.linear),
                                (twist[1], mi, self.envelope.angular)):
            a = min(self._decel(x, lim), abs(x) / max(BRAKE_TAU_S, 5.0 * dt))
            out.append(-math.copysign(inertia * a, x))
        hold = self.hold_wrench(twist)
        force, torque, _ = shape_wrench(out[0] + hold[0], out[1] + hold[1], nom.wheel_radius,
                                        nom.half_axle_length, g.wheel_torque_limit,
                                        g.saturation, self.xp)
        return force, torque

    def stop_wrench(self, twist0, elapsed_s):
        """
        Return the open-loop wrench that stops a robot last seen at ``twist0`` ``elapsed_s`` ago.

        For a controller whose odometry has gone stale (a sensor or its driver stopped): no
        feedback to brake on, so each axis decelerates along the nominal model at the
        envelope's deceleration limit, ``F = -m_o a sign(v0)`` for ``|v0| / a`` seconds,
        ``N = -(I_o + m_o d_o^2) alpha sign(w0)`` for ``|w0| / alpha``, plus the
        :meth:`hold_wrench` of the velocity the nominal robot has then, then exactly zero: a
        ros2_control effort controller holds the last command it received, so that the
        effort path must end on zeros rather than go silent on a braking torque. A limit that
        is off (``inf``) brakes over 0.5 s. Shaped to the torque limit.
        """
        g, nom = self.config.gains, self.config.nominal
        mi = yaw_inertia(nom.mass, nom.inertia, nom.com_offset)
        out, now = [], []
        for x, inertia, lim in ((twist0[0], nom.mass, self.envelope.linear),
                                (twist0[1], mi, self.envelope.angular)):
            a = self._decel(x, lim)
            left = abs(x) - a * elapsed_s if a > 0.0 else 0.0
            out.append(-math.copysign(inertia * a, x) if left > 0.0 else 0.0)
            now.append(math.copysign(left, x) if left > 0.0 else 0.0)
        if out == [0.0, 0.0]:
            return 0.0, 0.0
        hold = self.hold_wrench(now)
        force, torque, _ = shape_wrench(out[0] + hold[0], out[1] + hold[1], nom.wheel_radius,
                                        nom.half_axle_length, g.wheel_torque_limit,
                                        g.saturation)
        return force, torque

    def measured_accel(self, twist, dt):
        """
        Return the low-pass filtered derivative of the measured ``twist`` (for ``psi_3``).

        A first-order filter of cut-off ``accel_filter_hz`` on the finite difference of
        successive samples; zero until two samples have been seen.
        """
        if self._prev_twist is None or dt <= 0.0:
            self._prev_twist = twist
            return self._accel
        raw = ((twist[0] - self._prev_twist[0]) / dt, (twist[1] - self._prev_twist[1]) / dt)
        alpha = 1.0 - math.exp(-2.0 * math.pi * self.config.gains.accel_filter_hz * dt)
        self._accel = tuple(a + alpha * (r - a) for a, r in zip(self._accel, raw))
        self._prev_twist = twist
        return self._accel

    def step(self, v_c, vdot_c, twist, dt, dead_time=0.0):
        """
        Compute the wrench for one control period of length ``dt`` [s].

        ``v_c`` passes the command envelope first (:class:`~.envelope.Envelope`): the law
        follows the limited command ``u`` and feeds forward its derivative (``vdot_c`` when
        the envelope left the command as it came; ``None``, a command without acceleration:
        the filtered rate of ``u``). ``dead_time`` [s]: how late the wrench acts after the
        measurement ``twist`` was taken (see :func:`control_law`).
        """
        cfg = self.config
        g = cfg.gains
        u, udot, _ = self.envelope.limit(v_c, vdot_c, twist, dt)
        measured = self.measured_accel(twist, dt)   # kept warm: psi3_source may change
        a = udot if g.psi3_source == 'commanded' else measured
        a_norm = self.xp.hypot(a[0], a[1])
        force, torque, mu_next, rho, eps_eff, demand = control_law(
            u[0], u[1], udot[0], udot[1], twist[0], twist[1], a_norm, self.mu_hat,
            cfg.nominal, g, dt, cfg.robust, xp=self.xp, dead_time=dead_time)
        out = ControlOutput(wrench=(force, torque), e=(u[0] - twist[0], u[1] - twist[1]),
                            mu_hat=self.mu_hat, rho_hat=rho, eps_eff=eps_eff, demand=demand,
                            command=u, command_rate=udot)
        self.mu_hat = mu_next
        return out
