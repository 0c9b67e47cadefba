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
FAT adaptive backstepping tracking controller of the pendulum-driven spherical robot.

Thesis Sec. 2.4 (architecture only; the law below is ours, derived in ``docs/control.md``):
backstepping from the contact point to the pendulum torques, with the Function Approximation
Technique (FAT) compensating a time-varying disturbance d(t) ~ W^T z(t).

Why the pendulum lean is the virtual input (not the shell acceleration)
-----------------------------------------------------------------------
Regulating the shell's angular acceleration directly (tau = B^+ [...], q internal) leaves the
pendulum as zero dynamics. From the reduced hoop equations, holding phi_ddot = v gives
``theta_ddot = -[m_p l sin(theta) (g + R theta_dot^2) + (J_c - m_p R l cos theta) v]
/ (J_p - m_p R l cos theta)``; with J_p < m_p R l (example robot: 0.0032 < 0.006) the
denominator is negative near theta = 0, so theta_ddot ~ +210 theta: unstable. The robot is a
ballbot in reverse: the pendulum lean accelerates the shell. So the cascade goes through the
lean.

Conventions
-----------
* Floor frame, REP 103; state layout of ``core/model.py``; gravity as in ``core/dynamics.py``.
* Per horizontal floor axis i in (x, y): the shell's roll angle phi_i (phi_i_dot = omega_i),
  and the pendulum lean sigma = (e_y, -e_x), the horizontal part of the pendulum body axis e_p
  (floor axes) rotated by 90 deg, so sigma_i ~ the pendulum's absolute angle about floor axis
  i. The position error maps to roll-angle errors e_phi = (-(p_y - p_y_ref), p_x - p_x_ref)/R.
* Linearised per axis at the hanging equilibrium (the hoop pendulum, THESIS_NOTES Sec. 3):
  ``omega_i_dot = a sigma_i + b sigma_i_ddot + d_i(t)``, a = -m_p l g / (J_c - m_p R l) < 0,
  b = -(J_p - m_p R l) / (J_c - m_p R l); the flat output zeta = phi - b sigma obeys
  zeta_ddot = a sigma + d. d collects model error, friction, slope and disturbances.

Control law (per axis, errors relative to the reference; exact for the linear model)
-----------------------------------------------------------------------------------
x1 = e_phi - b e_sigma, x2 = e_omega - b e_sigma_dot, x3 = e_sigma, x4 = e_sigma_dot, so
x1_dot = x2, x2_dot = a x3 + d, x3_dot = x4, x4_dot = u (u: lean-acceleration error)::

    z1 = x1                                  (kinematic step: contact point)
    z2 = x2 + c1 x1                          (velocity step: omega_c = omega_ref - c1 ...)
    z3 = z2_dot + z1 + c2 z2                 (lean step: contains a x3 + d_hat)
    z4 = z3_dot + z2 + c3 z3                 (lean-rate step)
    u  such that z4_dot = -z3 - c4 z4

with d_hat and its derivatives in place of d. Then z_dot = (-diag(c) + skew) z + (d - d_hat)
terms, V = |z|^2 / 2, V_dot = -sum c_k z_k^2 when d_hat = d. The law is linear:
u = k_u . (x1, x2, x3, x4, d_hat, d_hat_dot, d_hat_ddot) (:func:`backstepping_gains`).
sigma_ddot_cmd = sigma_ddot_ref + u - d_hat_sigma; the 3-D model (the controller's own
SphereParams) gives the gimbal acceleration that produces it exactly (partial feedback
linearisation through rows 0:3 of H a + h = 0: omega_dot = -H_oo^-1 (H_op q_ddot + h_o)), and the
torque tau = H_po omega_dot + H_pp q_ddot + h_p, clipped to the torque limit.

FAT compensation
----------------
d_hat = (W_hat^T z(t) + w_0) in R^4: shell-acceleration disturbance (floor x, y) and
lean-acceleration disturbance (x, y) relative to the controller's model under the applied
torque. The weights are adapted by the Lyapunov law of
:class:`~ros_sphere_robot.core.fat.FatEstimator` from the prediction error e = r - r_hat of an
observer of the rates r = (omega_x, omega_y, sigma_dot_x, sigma_dot_y):
r_hat_dot = r_dot_model(x, tau) + d_hat + L e, so e_dot = -L e + (d - d_hat) and
V_o = |e|^2 / 2 + tr(W~^T Gamma^-1 W~) / 2 gives V_o_dot = -L |e|^2 (no leakage). A separate
constant basis function w_0 (gain ``fat_bias_gain``, no leakage) holds the slowly varying part;
the time-varying weights have sigma-modification (forgetting) and projection (bounded). The
derivatives of d_hat come from a second-order filter. Driving the weights by the tracking
error z2 instead is too slow at 200 Hz for this fourth-order chain (docs/control.md).

The zero-order hold
-------------------
The torque computed at t_k is held over [t_k, t_k + dt] (200 Hz), so a law evaluated at t_k
lags the continuous one by dt / 2 on average. With ``hold_midpoint`` (the default) the law
acts on the measured state predicted to t_k + dt / 2 (to first order by its own rates,
:func:`~ros_sphere_robot.core._fat_kernels.advance_to_midpoint`) and the reference sampled
there (:meth:`FatTrackingController.reference_time`). A Taylor step of the reference was
not enough: its accelerations, the law's feedforward, must be taken at the midpoint too. The
lag mattered most for the shell's attitude, which integrates every lateral millimetre of
tracking deviation (1/R = 10 rad per metre): on 10 random goal poses in the in-process loop
(the shipped plan limits) the final attitude error fell from 0.0013-0.034 rad (median 0.006)
to 0.0001-0.0005 rad, and the largest tracking error from 0.7-2.4 mm to 0.03-0.06 mm
(``docs/control.md``, "The zero-order hold"). The FAT observer runs on the measured rates at
t, with the model's acceleration at the midpoint (the midpoint rule for its step).

Spin about the vertical and the orientation are not controlled beyond the rolling kinematics:
at rest the pendulum cannot exert a vertical moment on the shell, and while rolling straight the
spin is decoupled. The orientation error is reported as a diagnostic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core import _fat_kernels as K
from ros_sphere_robot.core._fat_kernels import REF_SIZE
from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.fat import FatEstimator, FatParams
from ros_sphere_robot.core.model import QUAT, SphereParams, STATE_SIZE
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.reduced import HoopPendulum

__all__ = ['ControllerParams', 'ControllerDiagnostics', 'ReferenceLike', 'FatTrackingController',
           'backstepping_gains', 'hoop_coefficients', 'reference_array']

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ControllerParams:
    """
    Parameters of :class:`FatTrackingController` (they become the controller node's ROS params).

    The gains are the backstepping rates c1..c4 of the module docstring; the defaults (ours,
    the thesis's are unknown) place the closed-loop poles of the linearised error chain at
    about -2.9 +- 0.8j and -4.1 +- 0.8j rad/s, and keep them stable with the 200 Hz zero-order
    hold. The FAT fields build the :class:`~ros_sphere_robot.core.fat.FatParams` of the
    estimator (flat here so that the controller's own defaults reach the ROS layer).
    """

    adaptive: bool = param(True, unit='-',
                           description='Apply the FAT compensation and adapt its weights; '
                                       'false: the same backstepping law without it.')
    position_gain: float = param(2.0, unit='1/s', low=0.01, high=100.0,
                                 description='Backstepping rate c1 of the contact-point '
                                             '(kinematic) step.')
    velocity_gain: float = param(3.0, unit='1/s', low=0.01, high=100.0,
                                 description='Backstepping rate c2 of the shell angular-velocity '
                                             'step.')
    lean_gain: float = param(4.0, unit='1/s', low=0.01, high=200.0,
                             description='Backstepping rate c3 of the pendulum-lean step.')
    lean_rate_gain: float = param(5.0, unit='1/s', low=0.01, high=200.0,
                                  description='Backstepping rate c4 of the pendulum lean-rate '
                                              'step.')
    torque_limit: float = param(1.5, unit='N m', low=0.0, high=100.0,
                                description='Saturation of each gimbal motor torque.')
    fat_basis: str = param('fourier', unit='', choices=('fourier', 'legendre'), read_only=True,
                           description='FAT orthonormal basis of time.')
    fat_order: int = param(10, unit='-', low=0, high=50, read_only=True,
                           description='FAT basis order: harmonics (fourier, size 2n+1) or '
                                       'highest degree (legendre, size n+1).')
    fat_window_s: float = param(10.0, unit='s', low=0.01, high=1e6, read_only=True,
                                description='FAT window (period) of the basis.')
    fat_gain: float = param(600.0, unit='', low=0.0, high=1e8,
                            description='FAT adaptation gain Gamma (times identity).')
    fat_leakage: float = param(0.001, unit='1/s', low=0.0, high=1e3,
                               description='FAT sigma-modification leakage sigma '
                                           '(W_dot = Gamma z e - sigma Gamma W).')
    fat_bias_gain: float = param(400.0, unit='', low=0.0, high=1e8,
                                 description='Adaptation gain of the constant (bias) basis '
                                             'function, which has no leakage.')
    observer_gain: float = param(20.0, unit='1/s', low=0.0, high=150.0,
                                 description='Gain L of the FAT observer of the shell angular '
                                             'velocity and the lean rate.')
    fat_weight_bound: float = param(200.0, unit='', low=1e-6, high=1e12,
                                    description='Projection bound on the Frobenius norm of the '
                                                'FAT weights.')
    residual_feedforward: bool = param(False, unit='-',
                                       description='Feed forward the shell residual of an '
                                                   'inexact reference (rolling through '
                                                   'curves) as a known disturbance; helps '
                                                   'slow curves, destabilises fast ones.')
    derivative_filter_hz: float = param(5.0, unit='Hz', low=0.1, high=50.0,
                                        description='Bandwidth of the filter that '
                                                    'differentiates the FAT estimate for '
                                                    'the backstepping feedforward.')
    lean_command_limit: float = param(1.3, unit='rad', low=0.05, high=1.5,
                                      description='Pendulum angle from the vertical beyond '
                                                  'which the controller brakes the lean '
                                                  '(keeps the pendulum from swinging over).')
    hold_midpoint: bool = param(True, unit='-',
                                description='Compute the torque for the middle of its hold '
                                            'interval (the state predicted by dt / 2, the '
                                            'reference sampled there): removes the '
                                            "zero-order hold's lag.")
    model: SphereParams = field(default_factory=SphereParams)

    def __post_init__(self) -> None:
        check_fields(self)
        if not isinstance(self.model, SphereParams):
            raise ParameterError('ControllerParams.model must be a SphereParams')

    def fat_params(self) -> FatParams:
        """Return the :class:`FatParams` of the estimator."""
        return FatParams(basis=self.fat_basis, basis_order=self.fat_order,
                         window_s=self.fat_window_s, gain=self.fat_gain,
                         leakage=self.fat_leakage, weight_bound=self.fat_weight_bound,
                         enabled=self.adaptive)


@dataclass(frozen=True)
class ControllerDiagnostics:
    """
    Per-update diagnostics of :class:`FatTrackingController`.

    Attributes
    ----------
    position_error : ndarray, shape (2,)
        Shell centre minus reference (x, y) [m].
    omega_error : ndarray, shape (3,)
        Shell angular velocity minus reference, floor axes [rad/s].
    lean_error : ndarray, shape (2,)
        Pendulum lean sigma minus reference (floor axes x, y) [rad].
    q_error : ndarray, shape (2,)
        Gimbal angles minus reference [rad].
    orientation_error : float
        Angle of the shell's rotation relative to the reference orientation [rad].
    disturbance_estimate : ndarray, shape (4,)
        FAT estimate d_hat: shell angular acceleration (floor x, y) and pendulum lean
        acceleration (x, y) [rad/s^2]; zero without adaptation.
    adaptation_error : ndarray, shape (4,)
        Observer prediction error e of (omega_x, omega_y, sigma_dot_x, sigma_dot_y) [rad/s]
        that drives the weights.
    velocity_error : ndarray, shape (2,)
        Backstepping velocity-step error z2 per floor axis [rad/s].
    weight_norm : float
        Frobenius norm of the FAT weights.
    torque_unsaturated : ndarray, shape (2,)
        Torque before the limit [N m].
    saturated : bool
        Whether a torque was clipped.
    q_ddot_command : ndarray, shape (2,)
        Commanded gimbal acceleration [rad/s^2].

    """

    position_error: FloatArray
    omega_error: FloatArray
    lean_error: FloatArray
    q_error: FloatArray
    orientation_error: float
    disturbance_estimate: FloatArray
    adaptation_error: FloatArray
    weight_norm: float
    torque_unsaturated: FloatArray
    saturated: bool
    q_ddot_command: FloatArray
    velocity_error: FloatArray

    @property
    def position_error_norm(self) -> float:
        """Return the Euclidean norm of the position error [m]."""
        return float(math.hypot(self.position_error[0], self.position_error[1]))


class ReferenceLike(Protocol):
    """What the controller reads from a reference sample (``core.reference.ReferenceSample``)."""

    position: FloatArray
    quaternion: FloatArray
    omega: FloatArray
    omega_dot: FloatArray
    q: FloatArray
    q_dot: FloatArray
    q_ddot: FloatArray


def hoop_coefficients(params: SphereParams) -> tuple[float, float]:
    """
    Return (a, b) of the linearised hoop pendulum, phi_ddot = a theta + b theta_ddot.

    Parameters
    ----------
    params : SphereParams
        Model parameters.

    Returns
    -------
    a : float
        -m_p l g / (J_c - m_p R l) [1/s^2] (negative: a forward lean decelerates).
    b : float
        -(J_p - m_p R l) / (J_c - m_p R l) [-].

    """
    hoop = HoopPendulum.from_sphere(params)
    return hoop.a, hoop.b


def backstepping_gains(a: float, c: tuple[float, float, float, float]
                       ) -> tuple[FloatArray, FloatArray]:
    """
    Return the linear gains of the backstepping law over v = (x1, x2, x3, x4, d, d1, d2).

    Every error variable z_k of the module docstring is linear in v, so it is represented by
    its coefficient row, and its time derivative by ``z_k @ A`` with the model v_dot = A v
    (x1_dot = x2, x2_dot = a x3 + d, x3_dot = x4; d1, d2 the first and second time derivatives
    of the estimate d_hat, its third derivative neglected) plus the input u = x4_dot.
    Recursively z1 = x1, z2 = x2 + c1 x1, z3 = z2_dot + z1 + c2 z2, z4 = z3_dot + z2 + c3 z3
    and z4_dot = -z3 - c4 z4, so z_dot = (-diag(c) + skew(1)) z: exponentially stable, with
    V = |z|^2 / 2 and V_dot = -sum c_k z_k^2 when d_hat = d.

    Parameters
    ----------
    a : float
        Hoop coefficient a [1/s^2] (non-zero).
    c : tuple of 4 float
        Backstepping rates c1..c4 [1/s].

    Returns
    -------
    k_u : ndarray, shape (7,)
        u = k_u . v, the lean-acceleration error command [rad/s^2].
    k_z2 : ndarray, shape (7,)
        z2 = k_z2 . v, the velocity-step error (a diagnostic).

    Raises
    ------
    ParameterError
        If ``a`` is zero or not finite.

    """
    if not math.isfinite(a) or a == 0.0:
        raise ParameterError(f'hoop coefficient a must be finite and non-zero, got {a!r}')
    c1, c2, c3, c4 = (float(v) for v in c)
    A = np.zeros((7, 7))
    A[0, 1] = 1.0
    A[1, 2] = a
    A[1, 4] = 1.0
    A[2, 3] = 1.0
    A[4, 5] = 1.0
    A[5, 6] = 1.0
    eye = np.eye(7)
    x1, x2 = eye[0], eye[1]
    z1 = x1
    z2 = x2 + c1 * x1
    z3 = z2 @ A + z1 + c2 * z2
    z4 = z3 @ A + z2 + c3 * z3
    # z4_dot = z4 @ A + z4[3] u  (x4_dot = u is the only place u enters)
    k_u = -(z4 @ A + z3 + c4 * z4) / z4[3]
    return k_u, z2


def _reference_fields(reference: ReferenceLike) -> FloatArray:
    """Return the fields of ``reference`` packed (REF_SIZE,); shapes checked, values not."""
    out = np.empty(REF_SIZE)
    i = 0
    for name, n in (('position', 2), ('quaternion', 4), ('omega', 3), ('omega_dot', 3),
                    ('q', 2), ('q_dot', 2), ('q_ddot', 2)):
        try:
            value = np.asarray(getattr(reference, name), dtype=float)
        except AttributeError as exc:
            raise InvalidInputError(f'reference has no field {name!r}') from exc
        if value.shape != (n,):
            raise InvalidInputError(f'reference.{name} must have shape ({n},), '
                                    f'got {value.shape}')
        out[i:i + n] = value
        i += n
    return out


def reference_array(reference: ReferenceLike) -> FloatArray:
    """
    Pack a reference sample for the kernel.

    Layout (18,): position (2), quaternion (4), omega (3), omega_dot (3), q (2), q_dot (2),
    q_ddot (2).

    Raises
    ------
    InvalidInputError
        If a field is missing, has the wrong shape, or is not finite.

    """
    out = _reference_fields(reference)
    if not np.all(np.isfinite(out)):
        raise InvalidInputError('reference holds non-finite values')
    qn = out[2:6] @ out[2:6]
    if not 0.25 < qn < 4.0:
        raise InvalidInputError('reference.quaternion must be (nearly) unit')
    out[2:6] /= math.sqrt(qn)
    return out


class FatTrackingController:
    """
    FAT adaptive backstepping tracking controller (module docstring for the law).

    Parameters
    ----------
    params : ControllerParams
        Gains, FAT settings, torque limit and the controller's own model ``params.model``
        (plant/model mismatch is configuration).

    Examples
    --------
    >>> ctrl = FatTrackingController(ControllerParams())  # doctest: +SKIP
    >>> ref = trajectory.sample(ctrl.reference_time(t, 0.005))  # doctest: +SKIP
    >>> tau, diag = ctrl.update(t, 0.005, state, ref)  # doctest: +SKIP

    """

    def __init__(self, params: ControllerParams | None = None) -> None:
        self._params = ControllerParams() if params is None else params
        if not isinstance(self._params, ControllerParams):
            raise ParameterError('params must be a ControllerParams')
        p = self._params
        self._a, self._b = hoop_coefficients(p.model)
        self._k_u, self._k_a = backstepping_gains(
            self._a, (p.position_gain, p.velocity_gain, p.lean_gain, p.lean_rate_gain))
        self._model = CompiledDynamics(p.model)
        self._fat = FatEstimator(p.fat_params(), n_outputs=4)
        self._bias = FatEstimator(FatParams(basis='fourier', basis_order=0, window_s=1.0,
                                            gain=p.fat_bias_gain, leakage=0.0,
                                            weight_bound=p.fat_weight_bound,
                                            enabled=p.adaptive), n_outputs=4)
        # the compiled update (core/_fat_kernels.py) works on the estimators' live weights
        self._w_fat, fat_spec = self._fat._kernel_arrays()
        self._w_bias, bias_spec = self._bias._kernel_arrays()
        cfg = np.zeros(K.CFG_SIZE)
        cfg[K.CFG_MODEL:K.CFG_MODEL + 6] = self._model.p
        cfg[K.CFG_GRAVITY:K.CFG_GRAVITY + 3] = self._model.g
        cfg[K.CFG_K_U:K.CFG_K_U + 7] = self._k_u
        cfg[K.CFG_K_A:K.CFG_K_A + 7] = self._k_a
        cfg[K.CFG_B] = self._b
        cfg[K.CFG_RADIUS] = p.model.shell_radius
        cfg[K.CFG_TORQUE_LIMIT] = p.torque_limit
        cfg[K.CFG_LEAN_LIMIT] = p.lean_command_limit
        cfg[K.CFG_OBSERVER_GAIN] = p.observer_gain
        cfg[K.CFG_FILTER_W] = 2.0 * math.pi * p.derivative_filter_hz
        cfg[K.CFG_ADAPTIVE] = 1.0 if p.adaptive else 0.0
        cfg[K.CFG_HOLD_MIDPOINT] = 1.0 if p.hold_midpoint else 0.0
        cfg[K.CFG_FAT:K.CFG_FAT + K.EST_SIZE] = fat_spec
        cfg[K.CFG_BIAS:K.CFG_BIAS + K.EST_SIZE] = bias_spec
        self._cfg = cfg
        # derivative filter (2, 4), observer rates (4), ready flags (layout: _fat_kernels MEM_*)
        self._mem = np.zeros(K.MEM_SIZE)

    @property
    def params(self) -> ControllerParams:
        """Return the parameters."""
        return self._params

    @property
    def gains(self) -> tuple[FloatArray, FloatArray]:
        """Return copies of (k_u, k_z2), the linear gains over (x1..x4, d, d_dot, d_ddot)."""
        return self._k_u.copy(), self._k_a.copy()

    @property
    def hoop(self) -> tuple[float, float]:
        """Return (a, b) of the controller's model."""
        return self._a, self._b

    @property
    def estimator(self) -> FatEstimator:
        """Return the time-varying FAT weight estimator; its weights are the adaptive state."""
        return self._fat

    @property
    def weight_norm(self) -> float:
        """Return the Frobenius norm of all FAT weights (time-varying and bias parts)."""
        return math.hypot(self._fat.weight_norm, self._bias.weight_norm)

    def reference_time(self, t: float, dt: float) -> float:
        """
        Return the instant at which :meth:`update` wants the reference for the hold [t, t + dt].

        ``t + dt / 2`` with ``hold_midpoint`` (the law acts on the state predicted to the
        middle of the hold interval), else ``t``.
        """
        return t + 0.5 * dt if self._params.hold_midpoint else t

    def reset(self) -> None:
        """Forget the adaptive state (FAT weights to zero, observer re-initialised)."""
        self._fat.reset()
        self._bias.reset()
        self._mem[:] = 0.0

    def _packed_reference(self, reference: ReferenceLike) -> FloatArray | None:
        """
        Return the reference packed for ``controller_step``, or None if it needs the slow path.

        Fast path: every field an ndarray of the right shape (values are checked in the
        kernel). The shell residual (3,) is appended when it is fed forward.
        """
        try:
            parts = (reference.position, reference.quaternion, reference.omega,
                     reference.omega_dot, reference.q, reference.q_dot, reference.q_ddot)
            if not (parts[0].shape == (2,) and parts[1].shape == (4,)
                    and parts[2].shape == (3,) and parts[3].shape == (3,)
                    and parts[4].shape == (2,) and parts[5].shape == (2,)
                    and parts[6].shape == (2,)):
                return None
            if self._params.residual_feedforward:
                residual = getattr(reference, 'residual', None)
                if residual is not None:
                    r = np.asarray(residual, dtype=float)
                    if r.shape != (3,):
                        return None
                    parts = parts + (r,)
            return np.concatenate(parts, dtype=float)
        except (AttributeError, TypeError, ValueError):
            return None

    def _check_inputs(self, x: FloatArray, reference: ReferenceLike) -> None:
        """
        Run the input checks of :meth:`update` one by one and raise the first failure.

        The slow path, taken only when the fast checks fail: it names the offending input.
        """
        if x.shape != (STATE_SIZE,) or not np.all(np.isfinite(x)):
            raise InvalidInputError(f'state must be a finite array of shape ({STATE_SIZE},)')
        qn = float(x[QUAT] @ x[QUAT])
        if not 0.25 < qn < 4.0:
            raise InvalidInputError('state quaternion must be (nearly) unit')
        if abs(math.cos(x[10])) < 1e-3:
            raise InvalidInputError(f'q2 = {x[10]:.4g} rad is at the gimbal singularity')
        reference_array(reference)
        residual = getattr(reference, 'residual', None)
        if residual is not None and self._params.residual_feedforward:
            r = np.asarray(residual, dtype=float)
            if r.shape != (3,) or not np.all(np.isfinite(r)):
                raise InvalidInputError('reference.residual must be 3 finite values [N m]')

    def update(self, t: float, dt: float, state: ArrayLike, reference: ReferenceLike
               ) -> tuple[FloatArray, ControllerDiagnostics]:
        """
        Compute the gimbal torques for the measured state and the reference at time t.

        The torque is meant to be held (zero-order hold) over [t, t + dt]; the FAT weights are
        advanced to t + dt with the error measured at t. With ``hold_midpoint`` the law acts on
        the state predicted to t + dt / 2, so the reference is to be sampled there
        (:meth:`reference_time`).

        Parameters
        ----------
        t : float
            Time [s] (the reference's time base; the FAT basis is evaluated at it).
        dt : float
            Control period [s], >= 0 (0: compute without adapting).
        state : array_like, shape (13,)
            Measured state (layout in ``core/model.py``).
        reference : ReferenceLike
            Reference sample at ``reference_time(t, dt)``
            (``Trajectory.sample(ctrl.reference_time(t, dt))``).

        Returns
        -------
        torques : ndarray, shape (2,)
            (tau1, tau2) [N m], within the torque limit.
        diagnostics : ControllerDiagnostics
            Tracking errors, FAT estimate and weight norm, saturation.

        Raises
        ------
        InvalidInputError
            Wrong shapes, non-finite values, negative dt, a state at the gimbal singularity.

        """
        if not (math.isfinite(t) and math.isfinite(dt) and dt >= 0.0):
            raise InvalidInputError(f't and dt must be finite with dt >= 0, got {t!r}, {dt!r}')
        x = np.ascontiguousarray(state, dtype=float)
        ref = self._packed_reference(reference)
        if ref is None or x.shape != (STATE_SIZE,):
            self._check_inputs(x, reference)
            ref = _reference_fields(reference)
            residual = getattr(reference, 'residual', None)
            if residual is not None and self._params.residual_feedforward:
                ref = np.concatenate([ref, np.asarray(residual, dtype=float)])
        # one compiled call: value checks, estimate, filter, law, observer, weight update
        out = np.empty(K.OUT_SIZE)
        status = K.controller_step(float(t), float(dt), x, ref, self._cfg, self._w_fat,
                                   self._w_bias, self._mem, out)
        if status != K.OK:
            self._check_inputs(x, reference)
            raise InvalidInputError('the FAT observer error is not finite (the model '
                                    'diverged); reset the controller')
        # views of one fresh array (layout: _fat_kernels OUT_*)
        diag = ControllerDiagnostics(
            position_error=out[2:4],
            omega_error=out[4:7],
            lean_error=out[7:9],
            q_error=out[9:11],
            orientation_error=float(out[11]),
            disturbance_estimate=out[12:16],
            adaptation_error=out[16:20],
            weight_norm=float(out[20]),
            torque_unsaturated=out[21:23],
            saturated=bool(out[23] > 0.0),
            q_ddot_command=out[24:26],
            velocity_error=out[26:28])
        return out[0:2], diag
