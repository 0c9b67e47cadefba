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

Spin about the vertical and the orientation are not controlled beyond the rolling kinematics:
at rest the pendulum cannot exert a vertical moment on the shell, and while rolling straight the
spin is decoupled. The orientation error is reported as a diagnostic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Protocol

from numba import njit
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.fat import FatEstimator, FatParams
from ros_sphere_robot.core.kinematics import orientation_error, wrap_angle
from ros_sphere_robot.core.model import SphereParams, STATE_SIZE
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.reduced import HoopPendulum

__all__ = ['ControllerParams', 'ControllerDiagnostics', 'ReferenceLike', 'FatTrackingController',
           'backstepping_gains', 'hoop_coefficients', 'reference_array']

FloatArray = NDArray[np.float64]

# Packed reference layout used by the kernel (see reference_array).
REF_SIZE = 18
N_DIAG = 22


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
    if not np.all(np.isfinite(out)):
        raise InvalidInputError('reference holds non-finite values')
    qn = out[2:6] @ out[2:6]
    if not 0.25 < qn < 4.0:
        raise InvalidInputError('reference.quaternion must be (nearly) unit')
    out[2:6] /= math.sqrt(qn)
    return out


# --------------------------------------------------------------------------- compiled kernel
@njit(cache=True)
def _rotation(qx: float, qy: float, qz: float, qw: float,
              rot: FloatArray) -> None:  # pragma: no cover
    s = 2.0 / (qx * qx + qy * qy + qz * qz + qw * qw)
    rot[0, 0] = 1.0 - s * (qy * qy + qz * qz)
    rot[0, 1] = s * (qx * qy - qz * qw)
    rot[0, 2] = s * (qx * qz + qy * qw)
    rot[1, 0] = s * (qx * qy + qz * qw)
    rot[1, 1] = 1.0 - s * (qx * qx + qz * qz)
    rot[1, 2] = s * (qy * qz - qx * qw)
    rot[2, 0] = s * (qx * qz - qy * qw)
    rot[2, 1] = s * (qy * qz + qx * qw)
    rot[2, 2] = 1.0 - s * (qx * qx + qy * qy)


@njit(cache=True)
def _cross(a: FloatArray, b: FloatArray) -> FloatArray:  # pragma: no cover
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True)
def _solve(A: FloatArray, B: FloatArray) -> FloatArray:  # pragma: no cover
    """Return X with A X = B (n x n, n x m) by Gaussian elimination with partial pivoting."""
    n = A.shape[0]
    m = B.shape[1]
    a = A.copy()
    x = B.copy()
    for c in range(n):
        piv = c
        best = abs(a[c, c])
        for r in range(c + 1, n):
            if abs(a[r, c]) > best:
                best = abs(a[r, c])
                piv = r
        if piv != c:
            for j in range(n):
                tmp = a[c, j]
                a[c, j] = a[piv, j]
                a[piv, j] = tmp
            for j in range(m):
                tmp = x[c, j]
                x[c, j] = x[piv, j]
                x[piv, j] = tmp
        inv = 1.0 / a[c, c] if a[c, c] != 0.0 else np.nan
        for r in range(c + 1, n):
            f = a[r, c] * inv
            for j in range(c, n):
                a[r, j] -= f * a[c, j]
            for j in range(m):
                x[r, j] -= f * x[c, j]
    for c in range(n - 1, -1, -1):
        for j in range(m):
            acc = x[c, j]
            for k in range(c + 1, n):
                acc -= a[c, k] * x[k, j]
            x[c, j] = acc / a[c, c]
    return x


@njit(cache=True)
def _pendulum_kinematics(quat: FloatArray, omega: FloatArray, q: FloatArray,
                         q_dot: FloatArray) -> tuple:  # pragma: no cover
    """Return (e, omega_p, e_dot, E (3, 2), beta) in floor axes."""
    rot = np.empty((3, 3))
    _rotation(quat[0], quat[1], quat[2], quat[3], rot)
    c1 = math.cos(q[0])
    s1 = math.sin(q[0])
    c2 = math.cos(q[1])
    s2 = math.sin(q[1])
    d = np.array([-s1 * c2, s2, -c1 * c2])
    e = rot @ d
    E = np.empty((3, 2))
    E[:, 0] = rot[:, 1]
    E[:, 1] = c1 * rot[:, 0] - s1 * rot[:, 2]
    w_rel = E[:, 0] * q_dot[0] + E[:, 1] * q_dot[1]
    omega_p = omega + w_rel
    e_dot = _cross(omega_p, e)
    beta = _cross(omega, w_rel) + _cross(E[:, 0], E[:, 1]) * (q_dot[0] * q_dot[1])
    return e, omega_p, e_dot, E, beta


@njit(cache=True)
def _control_kernel(x: FloatArray, ref: FloatArray, H: FloatArray, h: FloatArray,
                    k_u: FloatArray, k_a: FloatArray, b: float, radius: float,
                    d_hat: FloatArray, torque_limit: float, lean_limit: float,
                    tau: FloatArray, diag: FloatArray) -> None:  # pragma: no cover
    """
    Evaluate the control law; fill ``tau`` (2,) and ``diag`` (N_DIAG,).

    diag: e_phi (2), e_omega (2), e_sigma (2), e_sigma_dot (2), tau_a (2), tau_unsat (2),
    q_ddot_cmd (2), saturated flag, |omega_z error| placeholder.
    """
    quat = x[2:6]
    omega = x[6:9]
    q = x[9:11]
    q_dot = x[11:13]
    e, omega_p, e_dot, E, beta = _pendulum_kinematics(quat, omega, q, q_dot)
    er, omega_pr, e_dot_r, Er, beta_r = _pendulum_kinematics(ref[2:6], ref[6:9], ref[12:14],
                                                             ref[14:16])
    # reference lean and its derivatives (pure kinematics of the consistent reference)
    omega_p_dot_r = ref[9:12] + Er[:, 0] * ref[16] + Er[:, 1] * ref[17] + beta_r
    e_ddot_r = _cross(omega_p_dot_r, er) + _cross(omega_pr, e_dot_r)
    # partial feedback linearisation through the shell rows: omega_dot = -G q_ddot - g0
    Hoo = H[:3, :3].copy()
    rhs = np.empty((3, 3))
    rhs[:, 0] = H[:3, 3]
    rhs[:, 1] = H[:3, 4]
    rhs[:, 2] = h[:3]
    sol = _solve(Hoo, rhs)
    G = sol[:, :2]
    g0 = sol[:, 2]
    # sigma_ddot = M q_ddot + n with sigma = P e, P = [[0, 1, 0], [-1, 0, 0]]
    Bq = E - G
    c0 = beta - g0
    centripetal = _cross(omega_p, e_dot)
    M = np.empty((2, 2))
    n = np.empty(2)
    for k in range(2):
        col = _cross(Bq[:, k], e)
        M[0, k] = col[1]
        M[1, k] = -col[0]
    base = _cross(c0, e) + centripetal
    n[0] = base[1]
    n[1] = -base[0]
    # errors per floor axis (x, y)
    e_phi0 = -(x[1] - ref[1]) / radius
    e_phi1 = (x[0] - ref[0]) / radius
    e_w0 = omega[0] - ref[6]
    e_w1 = omega[1] - ref[7]
    s0 = e[1] - er[1]
    s1 = -(e[0] - er[0])
    sd0 = e_dot[1] - e_dot_r[1]
    sd1 = -(e_dot[0] - e_dot_r[0])
    sdd_r0 = e_ddot_r[1]
    sdd_r1 = -e_ddot_r[0]
    # d_hat rows: estimate, its first and second time derivatives; columns: shell
    # acceleration (x, y), lean acceleration (x, y). zeta_ddot gets d_w - b d_s.
    v0 = np.empty(7)
    v1 = np.empty(7)
    v0[0] = e_phi0 - b * s0
    v0[1] = e_w0 - b * sd0
    v0[2] = s0
    v0[3] = sd0
    v1[0] = e_phi1 - b * s1
    v1[1] = e_w1 - b * sd1
    v1[2] = s1
    v1[3] = sd1
    for k in range(3):
        v0[4 + k] = d_hat[k, 0] - b * d_hat[k, 2]
        v1[4 + k] = d_hat[k, 1] - b * d_hat[k, 3]
    u0 = 0.0
    u1 = 0.0
    ta0 = 0.0
    ta1 = 0.0
    for k in range(7):
        u0 += k_u[k] * v0[k]
        u1 += k_u[k] * v1[k]
        ta0 += k_a[k] * v0[k]
        ta1 += k_a[k] * v1[k]
    cmd = np.array([sdd_r0 + u0 - d_hat[0, 2], sdd_r1 + u1 - d_hat[0, 3]])
    # Lean barrier: the pendulum angle lam from the vertical (cos lam = -e_z) may not be
    # accelerated outwards faster than lam_ddot_max = -100 (lam - lam_max) - 20 lam_dot, a
    # critically damped (10 rad/s) approach to lean_limit; only the radial part of the command
    # is clipped (sigma_r = sin lam, sigma_r_ddot = cos lam lam_ddot - sin lam lam_dot^2).
    r = math.sqrt(e[0] * e[0] + e[1] * e[1])
    if r > 1e-9:
        lam = math.acos(max(-1.0, min(1.0, -e[2])))
        lam_dot = e_dot[2] / r
        lam_ddot_max = -100.0 * (lam - lean_limit) - 20.0 * lam_dot
        radial_max = max(math.cos(lam), 0.05) * lam_ddot_max - r * lam_dot * lam_dot
        ux = e[1] / r
        uy = -e[0] / r
        radial = ux * cmd[0] + uy * cmd[1]
        if radial > radial_max:
            cmd[0] += (radial_max - radial) * ux
            cmd[1] += (radial_max - radial) * uy
    rhs2 = np.empty((2, 1))
    rhs2[0, 0] = cmd[0] - n[0]
    rhs2[1, 0] = cmd[1] - n[1]
    q_ddot = _solve(M, rhs2)[:, 0]
    omega_dot = np.empty(3)
    for r in range(3):
        omega_dot[r] = -(G[r, 0] * q_ddot[0] + G[r, 1] * q_ddot[1]) - g0[r]
    tau_u = np.empty(2)
    for r in range(2):
        tau_u[r] = (H[3 + r, 0] * omega_dot[0] + H[3 + r, 1] * omega_dot[1]
                    + H[3 + r, 2] * omega_dot[2] + H[3 + r, 3] * q_ddot[0]
                    + H[3 + r, 4] * q_ddot[1] + h[3 + r])
    sat = 0.0
    for k in range(2):
        tau[k] = tau_u[k]
        if tau[k] > torque_limit:
            tau[k] = torque_limit
            sat = 1.0
        elif tau[k] < -torque_limit:
            tau[k] = -torque_limit
            sat = 1.0
    diag[0] = e_phi0
    diag[1] = e_phi1
    diag[2] = e_w0
    diag[3] = e_w1
    diag[4] = s0
    diag[5] = s1
    diag[6] = sd0
    diag[7] = sd1
    diag[8] = ta0
    diag[9] = ta1
    diag[10] = tau_u[0]
    diag[11] = tau_u[1]
    diag[12] = q_ddot[0]
    diag[13] = q_ddot[1]
    diag[14] = sat
    diag[15] = omega[2] - ref[8]
    # the model's shell acceleration under the applied (clipped) torque, for the FAT observer
    rhs5 = np.empty((5, 1))
    for k in range(3):
        rhs5[k, 0] = -h[k]
    rhs5[3, 0] = tau[0] - h[3]
    rhs5[4, 0] = tau[1] - h[4]
    acc = _solve(H, rhs5)[:, 0]
    omega_p_dot = acc[:3] + E[:, 0] * acc[3] + E[:, 1] * acc[4] + beta
    e_ddot = _cross(omega_p_dot, e) + centripetal
    diag[16] = acc[0]
    diag[17] = acc[1]
    diag[18] = e_ddot[1]
    diag[19] = -e_ddot[0]
    diag[20] = e_dot[1]
    diag[21] = -e_dot[0]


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
    >>> tau, diag = ctrl.update(t, 0.005, state, trajectory.sample(t))  # doctest: +SKIP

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
        self._H = np.empty((5, 5))
        self._h = np.empty(5)
        self._tau = np.zeros(2)
        self._diag = np.zeros(N_DIAG)
        self._radius = p.model.shell_radius
        self._d_hat = np.zeros((3, 4))
        self._filt = np.zeros((2, 4))
        self._filter_ready = False
        self._rates_hat = np.zeros(4)
        self._observer_ready = False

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

    def reset(self) -> None:
        """Forget the adaptive state (FAT weights to zero, observer re-initialised)."""
        self._fat.reset()
        self._bias.reset()
        self._rates_hat[:] = 0.0
        self._observer_ready = False
        self._filt[:] = 0.0
        self._filter_ready = False
        self._d_hat[:] = 0.0

    def _disturbance_with_derivatives(self, d: FloatArray, dt: float) -> None:
        """
        Fill the chain's disturbance d and its first two time derivatives (rows of _d_hat).

        The weights move fast (the estimate of a constant is a constant only because W_hat
        cancels the oscillation of z), so the derivatives of W^T z with W frozen are wrong;
        the derivatives come from a critically damped second-order filter of d with
        bandwidth ``derivative_filter_hz`` (exact zero-order-hold step, closed form).
        """
        self._d_hat[0] = d
        if not self._filter_ready:
            self._filt[0] = d
            self._filt[1] = 0.0
            self._filter_ready = True
        elif dt > 0.0:
            # exact ZOH step of y'' = w^2 (d - y) - 2 w y' (double pole at -w):
            # x(t + dt) = Phi(dt) (x - (d, 0)) + (d, 0), Phi = e^(-w dt) [[1 + w dt, dt],
            # [-w^2 dt, 1 - w dt]] (closed form: cheap for any dt, no matrix exponential)
            w = 2.0 * math.pi * self._params.derivative_filter_hz
            decay = math.exp(-w * dt)
            y = self._filt[0] - d
            yd = self._filt[1].copy()
            self._filt[0] = decay * ((1.0 + w * dt) * y + dt * yd) + d
            self._filt[1] = decay * (-w * w * dt * y + (1.0 - w * dt) * yd)
        w = 2.0 * math.pi * self._params.derivative_filter_hz
        self._d_hat[1] = self._filt[1]
        self._d_hat[2] = w * w * (d - self._filt[0]) - 2.0 * w * self._filt[1]

    def _reference_disturbance(self, reference: ReferenceLike) -> FloatArray:
        """
        Return the known shell-acceleration shortfall of an inexact reference (4,).

        A reference with a shell residual r = H_oo omega_dot_ref + H_op q_ddot_ref + h_o != 0
        (rolling through curves) asks for a shell acceleration the pendulum rows do not
        produce: under the model the shell falls short by -H_oo^-1 r. It is fed forward like
        d_hat (the pendulum pre-leans against its horizontal part; the vertical part, a spin
        moment, cannot be produced).
        """
        out = np.zeros(4)
        residual = getattr(reference, 'residual', None)
        if residual is None or not self._params.residual_feedforward:
            return out
        r = np.asarray(residual, dtype=float)
        if r.shape != (3,) or not np.all(np.isfinite(r)):
            raise InvalidInputError('reference.residual must be 3 finite values [N m]')
        if r @ r == 0.0:
            return out
        out[:2] = -np.linalg.solve(self._H[:3, :3], r)[:2]
        return out

    def update(self, t: float, dt: float, state: ArrayLike, reference: ReferenceLike
               ) -> tuple[FloatArray, ControllerDiagnostics]:
        """
        Compute the gimbal torques for the measured state and the reference at time t.

        The torque is meant to be held (zero-order hold) over [t, t + dt]; the FAT weights are
        advanced to t + dt with the error measured at t.

        Parameters
        ----------
        t : float
            Time [s] (the reference's time base; the FAT basis is evaluated at it).
        dt : float
            Control period [s], >= 0 (0: compute without adapting).
        state : array_like, shape (13,)
            Measured state (layout in ``core/model.py``).
        reference : ReferenceLike
            Reference sample at t (``Trajectory.sample(t)``).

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
        if x.shape != (STATE_SIZE,) or not np.all(np.isfinite(x)):
            raise InvalidInputError(f'state must be a finite array of shape ({STATE_SIZE},)')
        qn = float(x[2:6] @ x[2:6])
        if not 0.25 < qn < 4.0:
            raise InvalidInputError('state quaternion must be (nearly) unit')
        if abs(math.cos(x[10])) < 1e-3:
            raise InvalidInputError(f'q2 = {x[10]:.4g} rad is at the gimbal singularity')
        ref = reference_array(reference)
        p = self._params
        self._model.blocks_into(x, self._H, self._h)
        if p.adaptive:
            d_hat = self._fat.estimate(t) + self._bias.estimate(t)
        else:
            d_hat = np.zeros(4)
        self._disturbance_with_derivatives(d_hat + self._reference_disturbance(reference), dt)
        _control_kernel(x, ref, self._H, self._h, self._k_u, self._k_a, self._b, self._radius,
                        self._d_hat, p.torque_limit, p.lean_command_limit, self._tau,
                        self._diag)
        dg = self._diag
        # FAT observer of the rates r = (omega_x, omega_y, sigma_dot_x, sigma_dot_y):
        # r_hat_dot = r_dot_model(x, tau) + d_hat + L (r - r_hat); the prediction error drives W
        rates = np.concatenate([x[6:8], dg[20:22]])
        if not self._observer_ready:
            self._rates_hat[:] = rates
            self._observer_ready = True
        tau_a = rates - self._rates_hat
        if dt > 0.0:
            self._rates_hat += dt * (dg[16:20] + d_hat + p.observer_gain * tau_a)
        if p.adaptive and dt > 0.0:
            self._fat.update(t, dt, tau_a)
            self._bias.update(t, dt, tau_a)
        diag = ControllerDiagnostics(
            position_error=x[0:2] - ref[0:2],
            omega_error=np.array([dg[2], dg[3], dg[15]]),
            lean_error=dg[4:6].copy(),
            q_error=wrap_angle(x[9:11] - ref[12:14]),
            orientation_error=orientation_error(x[2:6], ref[2:6]),
            disturbance_estimate=np.array(d_hat, dtype=float),
            adaptation_error=tau_a,
            weight_norm=self.weight_norm,
            torque_unsaturated=dg[10:12].copy(),
            saturated=bool(dg[14] > 0.0),
            q_ddot_command=dg[12:14].copy(),
            velocity_error=dg[8:10].copy())
        return self._tau.copy(), diag
