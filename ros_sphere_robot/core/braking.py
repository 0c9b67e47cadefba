# Copyright 2026 ros_sphere_robot maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Planned braking reference: from any measured state to rest with the pendulum hanging.

The safe stop of the supervisor (``core/supervisor.py``, ``docs/control.md``) tracks this
reference instead of the running trajectory. It is ours (the thesis has no stop manoeuvre).

Method (the controller's linear model, exact at the hanging equilibrium)
------------------------------------------------------------------------
Per horizontal floor axis i in (x, y), with the controller's notation (``core/controller.py``):
the shell roll angle phi_i (phi_i_dot = omega_i; the centre moves by R (phi_y, -phi_x)) and
the pendulum lean sigma = (e_y, -e_x), the horizontal part of the pendulum body axis e_p
turned by 90 deg. The hoop pendulum linearised at the hanging equilibrium,
``phi_ddot = a sigma + b sigma_ddot`` (a = -22.93 1/s^2, b = 0.109 for the example robot), is
flat with the flat output zeta = phi - b sigma: zeta_ddot = a sigma. So a smooth profile of the
flat output's rate w(t) = zeta_dot fixes everything:

    sigma = w_dot / a,  phi_dot = w + b w_ddot / a,  phi_ddot = w_dot + b w_dddot / a.

w is the degree-6 polynomial in s = t / T with the measured start, w(0) = phi_dot - b sigma_dot,
w_dot(0) = a sigma, w_ddot(0) = a sigma_dot (the reference starts at the measured position,
speed, lean and lean rate, so the controller sees no error step, even mid-swing), and rest at
T: w = w_dot = w_ddot = w_dddot = 0 (speed, lean, lean rate and lean acceleration zero, so the
torque is continuous when the hold begins). The same polynomial basis serves both axes, so the
plan does not depend on the floor axes chosen: the shell decelerates along its velocity, and a
lateral lean or lean rate is brought back to hanging on the way.

The duration T is the shortest (on a 4 % grid from ``|v0| / max_deceleration``) for which the
planned centre deceleration stays within ``max_deceleration_mps2`` and the planned lean within
``max_lean_rad`` (each bound relaxed to the start value when the robot already exceeds it). The
stopping distance is therefore at least v0^2 / (2 a_max) and, for a start at steady speed, about
1.4 times that (the profile's peak deceleration is 1.9 times its mean).

The 3-D reference: omega = (phi_x_dot, phi_y_dot, 0) (no spin), the shell orientation
Rot(phi - phi_0) R_0 (exact rolling without slip for a straight deceleration; on the curve of a
lateral correction the orientation is an approximation, which changes only the reported
orientation error), the pendulum axis e_p from sigma (|e_p| = 1, hanging below), and the gimbal
angles from its shell-frame direction d = R^T e_p and the analytic d_dot, d_ddot, on the gimbal
branch of the measured state. Feedforward torque and shell residual from the full 3-D model
(``tau = H_po omega_dot + H_pp q_ddot + h_p``, ``r = H_oo omega_dot + H_op q_ddot + h_o``). The
linear model is not exact for large leans (sin and cos of the lean, the R theta_dot^2 term): the
residual is reported and the controller absorbs it (``test/core/test_braking.py`` measures it).

Conventions: floor frame REP 103, SI units, quaternions (x, y, z, w), the state layout of
``core/model.py``; time t [s] runs from 0 at the start of the brake (the caller subtracts the
stamp at which the stop began). After ``duration`` the reference holds rest at the stop pose
with the pendulum hanging; before 0 it holds the start.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.kinematics import (gimbal_axes, pendulum_axis, quats_from_rotvecs,
                                              quats_multiply, quats_to_matrices, wrap_angle)
from ros_sphere_robot.core.model import SphereParams, SphereState, STATE_SIZE
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.reduced import HoopPendulum
from ros_sphere_robot.core.reference import ReferenceSample
# One implementation of the gimbal angles and their derivatives from the shell-frame pendulum
# direction (the references use it too).
from ros_sphere_robot.core.reference.gimbal import gimbal_motion as _gimbal

__all__ = ['BrakeLimits', 'BrakeReference', 'plan_brake', 'steady_deceleration',
           'steady_lean']

FloatArray = NDArray[np.float64]

_STEP = 1e-3            # s: step of the reference model (its input is held over a step)
_SETTLED_SPEED = 1e-5   # m/s: the reference model has settled below these
_SETTLED_LEAN = 1e-5    # rad (sine of the lean)
_SETTLED_RATE = 1e-4    # rad/s
_Q1_GRID_DT = 0.01      # s: spacing of the q1 unwrapping grid (|dq1| << pi/2 per cell)


@dataclass(frozen=True)
class BrakeLimits:
    """
    Limits of the planned brake (they become ROS parameters ``brake.*`` of the controller).

    Defaults (ours, for the example robot and the controller's defaults): a steady
    deceleration of 1.0 m/s^2 needs a pendulum lean of 0.45 rad (26 deg) and a motor torque of
    about 0.32 N m (:func:`steady_lean`); the planned lean stays below ``max_lean_rad`` = 0.7
    rad (40 deg), far from the controller's lean barrier (``lean_command_limit`` 1.3 rad), and
    the lean acceleration below 150 rad/s^2 (about 0.5 N m of the 1.5 N m torque limit for the
    pendulum's 0.0032 kg m^2 about the pivot), which leaves the feedback room to correct errors
    while braking. The largest steady deceleration the example pendulum can produce at all is
    1.86 m/s^2 (lean 90 deg), so 1.0 m/s^2 keeps a 46 % margin on physics. The response rate p
    places the reference model's three poles at -p: 6 1/s is 1.5 to 2 times the controller's
    closed-loop poles (-2.9, -4.1 rad/s), fast enough to end the brake soon after the
    saturated deceleration and slow enough to be tracked at degraded control rates.
    """

    max_deceleration_mps2: float = param(1.0, unit='m/s^2', low=0.01, high=20.0,
                                         description='Largest planned deceleration of the '
                                                     'shell centre while braking (steady '
                                                     'lean for it: core.braking.steady_lean).')
    max_lean_rad: float = param(0.7, unit='rad', low=0.05, high=1.3,
                                description='Largest lean from the vertical the brake asks for '
                                            'to decelerate (a larger start lean is brought '
                                            'back).')
    max_lean_acceleration: float = param(150.0, unit='rad/s^2', low=1.0, high=1e4,
                                         description='Largest planned pendulum lean '
                                                     'acceleration (sets the torque the brake '
                                                     'needs).')
    response_rate: float = param(6.0, unit='1/s', low=0.5, high=50.0,
                                 description='Rate p of the brake reference model (triple '
                                             'pole at -p of its speed-lean chain).')
    max_duration_s: float = param(20.0, unit='s', low=0.1, high=600.0,
                                  description='Longest brake planned; the reference holds rest '
                                              'after it even if not yet settled (reported).')

    def __post_init__(self) -> None:
        check_fields(self)


def steady_deceleration(params: SphereParams, lean: float) -> float:
    """
    Return the steady centre deceleration a pendulum held at ``lean`` produces [m/s^2].

    From the hoop pendulum (straight rolling, exact): with theta_dot = theta_ddot = 0,
    ``phi_ddot = -m_p l g sin(theta) / (J_c - m_p R l cos(theta))``, times R.

    Parameters
    ----------
    params : SphereParams
        Robot.
    lean : float
        Pendulum angle from the vertical [rad], in [0, pi/2].

    Returns
    -------
    float
        Magnitude of the centre acceleration [m/s^2].

    """
    hoop = HoopPendulum.from_sphere(params)
    return abs(float(hoop.fibre_acceleration(lean, 0.0, 0.0))) * params.shell_radius


def steady_lean(params: SphereParams, deceleration: float) -> tuple[float, float]:
    """
    Return the steady lean [rad] and motor torque [N m] that hold a centre deceleration.

    Parameters
    ----------
    params : SphereParams
        Robot.
    deceleration : float
        Centre deceleration [m/s^2], >= 0.

    Returns
    -------
    lean : float
        Pendulum angle from the vertical [rad] (bisection on :func:`steady_deceleration`).
    torque : float
        Motor torque on the pendulum in that steady state [N m]: the pendulum's moment
        balance about the centre, m_p l (g sin(theta) + a cos(theta)), minus its inertia
        times the shell's angular acceleration is neglected (it is zero for the absolute
        angle held constant).

    Raises
    ------
    ParameterError
        The deceleration is negative or beyond what a horizontal pendulum produces.

    """
    a_max = steady_deceleration(params, 0.5 * math.pi)
    if not (0.0 <= deceleration <= a_max):
        raise ParameterError(f'deceleration {deceleration!r} m/s^2 is outside [0, {a_max:.4g}] '
                             f'(a horizontal pendulum produces at most {a_max:.4g} m/s^2)')
    lo, hi = 0.0, 0.5 * math.pi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if steady_deceleration(params, mid) < deceleration:
            lo = mid
        else:
            hi = mid
    lean = 0.5 * (lo + hi)
    m_l = params.pendulum_mass * params.pendulum_com
    torque = m_l * (params.gravity * math.sin(lean) + deceleration * math.cos(lean))
    return lean, torque


class BrakeReference:
    """
    A planned brake to rest (build it with :func:`plan_brake`; method in the module docstring).

    ``sample(t)`` returns a :class:`~ros_sphere_robot.core.reference.ReferenceSample` (the
    fields the controller reads, plus ``tau_ff`` and ``residual``), so the brake can replace a
    :class:`~ros_sphere_robot.core.reference.Trajectory` anywhere (harness, controller).

    Attributes
    ----------
    duration : float
        Time until the reference model has settled (speed below 1e-5 m/s, lean below 1e-5
        rad) [s]; the reference holds rest afterwards.
    rest_time : float
        Time at which the planned centre speed last drops below 0.01 m/s [s].
    start_state : ndarray, shape (13,)
        The state the brake starts from.
    initial_speed : float
        Shell centre speed at the start [m/s].
    stop_position : ndarray, shape (2,)
        Centre position at rest [m].
    stop_distance : float
        Distance from the start position to ``stop_position`` [m].
    peak_deceleration : float
        Largest planned |centre acceleration| [m/s^2].
    peak_lean : float
        Largest planned pendulum angle from the vertical [rad].
    settled : bool
        False when the reference model had not settled by ``max_duration_s``.

    """

    def __init__(self, params: SphereParams, x0: FloatArray, step: float, grid: FloatArray,
                 a: float, b: float, branch: float, q2_offset: float, settled: bool) -> None:
        self.params = params
        self.start_state = x0.copy()
        self._h = float(step)
        # grid rows k: zeta - zeta_0 (2), w (2), sigma (2), sigma_dot (2), u (2) at t = k h;
        # u is held over [t_k, t_k+1) (the model is integrated exactly with it)
        self._grid = grid
        self.duration = float(step * (grid.shape[0] - 1))
        self.settled = bool(settled)
        self._a = a
        self._b = b
        self._R = params.shell_radius
        self._p0 = x0[0:2].copy()
        self._quat0 = x0[2:6].copy()
        self._sigma0 = grid[0, 4:6].copy()
        self._branch = branch
        self._q2_offset = q2_offset
        self._model = CompiledDynamics(params)
        self.initial_speed = float(self._R * math.hypot(x0[6], x0[7]))
        sigma, sigma_dot, u = grid[:, 4:6], grid[:, 6:8], grid[:, 8:10]
        acc = self._R * np.hypot(*(a * sigma + b * u).T)
        speed = self._R * np.hypot(*(grid[:, 2:4] + b * sigma_dot).T)
        self.peak_deceleration = float(acc.max())
        self.peak_lean = float(np.arcsin(np.minimum(np.hypot(*sigma.T), 1.0)).max())
        moving = np.nonzero(speed >= 0.01)[0]
        self.rest_time = float(step * (moving[-1] + 1)) if moving.size else 0.0
        # unwrapping grid of q1 (the shell rolls under the pendulum: q1 turns with the roll)
        stride = max(1, int(round(_Q1_GRID_DT / step)))
        self._q1_times = np.arange(0, grid.shape[0], stride) * step
        q1 = np.empty(self._q1_times.size)
        prev = float(x0[9])
        for i, t in enumerate(self._q1_times):
            raw = float(self._kinematics(float(t))[4][0])
            prev = prev + float(wrap_angle(raw - prev))
            q1[i] = prev
        self._q1_grid = q1
        self.stop_position = self.sample(self.duration).position.copy()
        self.stop_distance = float(np.hypot(*(self.stop_position - self._p0)))

    def _flat(self, t: float) -> tuple[FloatArray, ...]:
        """Return phi - phi_0, phi_dot, phi_ddot, sigma, sigma_dot, sigma_ddot ((2,) each)."""
        g = self._grid
        n = g.shape[0] - 1
        tc = min(max(t, 0.0), self.duration)
        k = min(int(tc / self._h), n)
        tau = tc - k * self._h
        row = g[k]
        dz, w, sg, sg1 = row[0:2], row[2:4], row[4:6], row[6:8]
        u = row[8:10] if k < n else np.zeros(2)
        a, b = self._a, self._b
        t2, t3 = tau * tau / 2.0, tau ** 3 / 6.0
        sigma = sg + sg1 * tau + u * t2
        sigma_dot = sg1 + u * tau
        w_t = w + a * (sg * tau + sg1 * t2 + u * t3)
        z_t = dz + w * tau + a * (sg * t2 + sg1 * t3 + u * (tau ** 4 / 24.0))
        return (z_t + b * (sigma - self._sigma0), w_t + b * sigma_dot, a * sigma + b * u,
                sigma, sigma_dot, u)

    def _kinematics(self, t: float) -> tuple[FloatArray, ...]:
        """Return position, quaternion, omega, omega_dot, (q1_raw, q2), q_dot, q_ddot."""
        dphi, phi_dot, phi_ddot, sg, sg1, sg2 = self._flat(t)
        R = self._R
        pos = self._p0 + R * np.array([dphi[1], -dphi[0]])
        rot = quats_from_rotvecs(np.array([dphi[0], dphi[1], 0.0]))
        quat = quats_multiply(rot, self._quat0)
        quat = quat / np.linalg.norm(quat)
        omega = np.array([phi_dot[0], phi_dot[1], 0.0])
        omega_dot = np.array([phi_ddot[0], phi_ddot[1], 0.0])
        # pendulum axis in floor axes from sigma = (e_y, -e_x); it hangs below (e_z < 0)
        ss = min(float(sg @ sg), 1.0 - 1e-9)
        cz = math.sqrt(1.0 - ss)
        sd = float(sg @ sg1)
        e = np.array([-sg[1], sg[0], -cz])
        e1 = np.array([-sg1[1], sg1[0], sd / cz])
        e2 = np.array([-sg2[1], sg2[0], (float(sg1 @ sg1) + float(sg @ sg2)) / cz
                       + sd * sd / cz ** 3])
        # shell frame: e = R d, so R d_dot = e_dot - omega x e =: f, R d_ddot = f_dot - omega x f
        rt = quats_to_matrices(quat).T
        f = e1 - np.cross(omega, e)
        f_dot = e2 - np.cross(omega_dot, e) - np.cross(omega, e1)
        d = rt @ e
        d1 = rt @ f
        d2 = rt @ (f_dot - np.cross(omega, f))
        q1_raw, q2, q_dot, q_ddot, _ = _gimbal(self._branch, self._q2_offset, d[None, :],
                                               d1[None, :], d2[None, :])
        q = np.array([float(q1_raw[0]), float(q2[0])])
        return pos, quat, omega, omega_dot, q, q_dot[0], q_ddot[0]

    def sample(self, t: float) -> ReferenceSample:
        """
        Return the brake reference at time t from the start of the brake.

        Parameters
        ----------
        t : float
            Time since the brake began [s]; held at the start before 0, at rest after
            ``duration``.

        Returns
        -------
        ReferenceSample
            position (2,), quaternion (4,), omega, omega_dot (3,), q, q_dot, q_ddot (2,),
            tau_ff (2,) [N m] and residual (3,) [N m] of the full model; ``segment`` 0.

        Raises
        ------
        InvalidInputError
            Non-finite t.

        """
        if not math.isfinite(t):
            raise InvalidInputError(f't must be finite, got {t!r}')
        pos, quat, omega, omega_dot, q, q_dot, q_ddot = self._kinematics(float(t))
        # q1 continuous in time: unwrap against the plan-time grid
        tc = min(max(float(t), 0.0), self.duration)
        i = min(int(round(tc / (self._h * max(1, int(round(_Q1_GRID_DT / self._h)))))),
                self._q1_grid.size - 1)
        ref = float(self._q1_grid[i])
        q[0] = ref + float(wrap_angle(q[0] - ref))
        x = np.concatenate([pos, quat, omega, q, q_dot])
        H, h = self._model.blocks(x)
        out = H @ np.concatenate([omega_dot, q_ddot]) + h
        return ReferenceSample(t=float(t), position=pos, quaternion=quat, omega=omega,
                               omega_dot=omega_dot, q=q, q_dot=q_dot, q_ddot=q_ddot,
                               tau_ff=out[3:].copy(), residual=out[:3].copy(), segment=0)


def _state_array(state: Union[SphereState, ArrayLike]) -> FloatArray:
    if isinstance(state, SphereState):
        return state.to_array()
    x = np.array(state, dtype=float)
    if x.shape != (STATE_SIZE,) or not np.all(np.isfinite(x)):
        raise InvalidInputError(f'state must be a finite array of shape ({STATE_SIZE},)')
    n = float(np.linalg.norm(x[2:6]))
    if not 0.5 < n < 1.5:
        raise InvalidInputError(f'state quaternion must be (nearly) unit, got norm {n:.3g}')
    x[2:6] /= n
    if abs(math.cos(x[10])) < 1e-6:
        raise InvalidInputError(f'q2 = {x[10]:.6g} rad is at the gimbal singularity')
    return x


def _clip_norm(v: FloatArray, bound: float) -> FloatArray:
    n = math.hypot(v[0], v[1])
    return v * (bound / n) if n > bound else v


def plan_brake(state: Union[SphereState, ArrayLike], params: SphereParams = SphereParams(),
               limits: BrakeLimits = BrakeLimits()) -> BrakeReference:
    """
    Plan the brake from ``state`` to rest with the pendulum hanging, within ``limits``.

    Parameters
    ----------
    state : SphereState or array_like, shape (13,)
        Measured state at the start of the brake (any: rolling, leaning, mid-swing).
    params : SphereParams
        The controller's model of the robot (a, b of the flat output; feedforward torques).
    limits : BrakeLimits
        Deceleration, lean and lean-acceleration bounds, response rate, longest duration.

    Returns
    -------
    BrakeReference
        Starts at the measured position, speed, lean and lean rate; at rest after
        ``duration``.

    Raises
    ------
    InvalidInputError
        Wrongly shaped or non-finite state, non-unit quaternion, gimbal singularity.

    """
    if not isinstance(params, SphereParams):
        raise ParameterError(f'params must be a SphereParams, got {type(params).__name__}')
    if not isinstance(limits, BrakeLimits):
        raise ParameterError(f'limits must be a BrakeLimits, got {type(limits).__name__}')
    x0 = _state_array(state)
    hoop = HoopPendulum.from_sphere(params)
    a, b = hoop.a, hoop.b
    R = params.shell_radius
    quat, q, q_dot, omega = x0[2:6], x0[9:11], x0[11:13], x0[6:9]
    e = pendulum_axis(quat, q)
    e_dot = np.cross(omega + gimbal_axes(quat, float(q[0])) @ q_dot, e)
    sigma = np.array([e[1], -e[0]])
    sigma_dot = np.array([e_dot[1], -e_dot[0]])
    # reference model: w_dot = a sigma, sigma_ddot = u with
    # u = -k1 (sigma - sigma_des) - k2 sigma_dot, sigma_des = sat(-k_v w / a): unsaturated, the
    # characteristic polynomial is s^3 + k2 s^2 + k1 s + k1 k_v = (s + p)^3
    p = limits.response_rate
    k1, k2, kv = 3.0 * p * p, 3.0 * p, p / 3.0
    sigma_lim = min(math.sin(limits.max_lean_rad), limits.max_deceleration_mps2 / (R * abs(a)))
    u_lim = limits.max_lean_acceleration
    h = _STEP
    n_max = int(math.ceil(limits.max_duration_s / h))
    rows = np.empty((n_max + 1, 10))
    z = np.zeros(2)
    w = omega[:2] - b * sigma_dot
    sg = sigma.copy()
    sg1 = sigma_dot.copy()
    settled = False
    k = 0
    for k in range(n_max + 1):
        if (R * math.hypot(*(w + b * sg1)) < _SETTLED_SPEED
                and math.hypot(*sg) < _SETTLED_LEAN and math.hypot(*sg1) < _SETTLED_RATE):
            settled = True
            rows[k] = (z[0], z[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            break
        sigma_des = _clip_norm(-kv * w / a, sigma_lim)
        u = _clip_norm(-k1 * (sg - sigma_des) - k2 * sg1, u_lim)
        rows[k] = (z[0], z[1], w[0], w[1], sg[0], sg[1], sg1[0], sg1[1], u[0], u[1])
        if k == n_max:
            break
        # exact step of the chain with u held (zeta_dot = w, w_dot = a sigma, sigma_ddot = u)
        z = z + w * h + a * (sg * h * h / 2.0 + sg1 * h ** 3 / 6.0 + u * h ** 4 / 24.0)
        w = w + a * (sg * h + sg1 * h * h / 2.0 + u * h ** 3 / 6.0)
        sg = sg + sg1 * h + u * h * h / 2.0
        sg1 = sg1 + u * h
    grid = rows[:k + 1].copy()
    # the gimbal branch of the measured state (cos q2 > 0 or < 0) and its multiple of 2 pi
    branch = 1.0 if math.cos(float(q[1])) > 0.0 else -1.0
    d = quats_to_matrices(quat).T @ e
    zero = np.zeros((1, 3))
    _, q2_raw, _, _, _ = _gimbal(branch, 0.0, d[None, :], zero, zero)
    q2_offset = 2.0 * math.pi * round((float(q[1]) - float(q2_raw[0])) / (2.0 * math.pi))
    return BrakeReference(params, x0, h, grid, a, b, branch, q2_offset, settled)
