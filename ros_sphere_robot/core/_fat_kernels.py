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
Compiled kernels of the FAT tracking controller (numba, ``cache=True``; private module).

One call of :func:`controller_step` does all the per-update arithmetic of
:meth:`~ros_sphere_robot.core.controller.FatTrackingController.update` after its Python-level
shape checks: the finiteness and singularity checks, the model blocks (H, h), the FAT basis
z(t) (Fourier or shifted Legendre, the scalar branches of
:class:`~ros_sphere_robot.core.fat.FourierBasis` and
:class:`~ros_sphere_robot.core.fat.LegendreBasis`), the estimates W^T z of the time-varying
and the bias estimator, the second-order derivative filter, the backstepping law
(:func:`control_kernel`), the rate observer, the exact zero-order-hold weight update with
leakage and norm projection (:meth:`~ros_sphere_robot.core.fat.FatEstimator.update`) and the
packed diagnostics. At these sizes one NumPy call costs more than its arithmetic, hence the
fusion. The operations and their order are those of the NumPy path, so the results agree
with it to rounding (a few ulps from the order of the sums in W^T z and in the norms;
``test/core/test_fat_kernels.py`` runs both side by side).

Packed arrays (index constants below)
-------------------------------------
* ``cfg`` (CFG_SIZE,): model parameters (6) and gravity (3) of ``core/dynamics.py``, the gains
  k_u and k_z2 (7 each), scalars of the law, and per estimator (time-varying, bias) the basis
  kind, order, window [s], gain, leakage [1/s] and weight bound
  (``FatEstimator._kernel_arrays``).
* ``mem`` (MEM_SIZE,): the controller's state besides the weights: derivative filter (2, 4),
  observer rates (4) [rad/s], filter-ready and observer-ready flags (0 or 1).
* ``out`` (OUT_SIZE,): torques and diagnostics, sliced by the controller into
  ``ControllerDiagnostics``.
* ``ref``: the reference layout of ``controller.reference_array`` (18,), quaternion not yet
  normalised, optionally followed by the shell residual (3,) [N m].
"""

from __future__ import annotations

import math

from numba import njit
import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core._dynamics_kernels import _blocks_kernel
from ros_sphere_robot.core._numerics_kernels import cross, rotation_into, solve

FloatArray = NDArray[np.float64]

#: Length of the packed reference (without the residual).
REF_SIZE = 18
#: Length of the scratch diagnostics of :func:`control_kernel`.
N_DIAG = 22

#: Basis kinds of ``FatEstimator._kernel_arrays``.
BASIS_FOURIER = 0
BASIS_LEGENDRE = 1
#: Per estimator: kind, order, window [s], gain, leakage [1/s], weight bound.
EST_SIZE = 6

# cfg layout
CFG_MODEL = 0          # (6,) params_array of the controller's model
CFG_GRAVITY = 6        # (3,) gravity [m/s^2]
CFG_K_U = 9            # (7,) k_u
CFG_K_A = 16           # (7,) k_z2
CFG_B = 23             # hoop coefficient b [-]
CFG_RADIUS = 24        # shell radius [m]
CFG_TORQUE_LIMIT = 25  # [N m]
CFG_LEAN_LIMIT = 26    # [rad]
CFG_OBSERVER_GAIN = 27  # L [1/s]
CFG_FILTER_W = 28      # derivative filter bandwidth 2 pi f [rad/s]
CFG_ADAPTIVE = 29      # 1: estimate and adapt
CFG_HOLD_MIDPOINT = 30  # 1: act on the state predicted to t + dt / 2
CFG_FAT = 31           # (EST_SIZE,) time-varying estimator
CFG_BIAS = CFG_FAT + EST_SIZE  # (EST_SIZE,) bias estimator
CFG_SIZE = CFG_BIAS + EST_SIZE

# mem layout
MEM_FILTER = 0         # (2, 4) filter state: value, rate
MEM_RATES = 8          # (4,) observer estimate of (omega_x, omega_y, sigma_dot_x, sigma_dot_y)
MEM_FILTER_READY = 12
MEM_OBSERVER_READY = 13
MEM_SIZE = 14

# out layout
OUT_TAU = 0            # (2,) torques [N m]
OUT_POSITION = 2       # (2,) position error [m]
OUT_OMEGA = 4          # (3,) omega error [rad/s]
OUT_LEAN = 7           # (2,) lean error [rad]
OUT_Q = 9              # (2,) wrapped gimbal angle error [rad]
OUT_ORIENTATION = 11   # orientation error [rad]
OUT_D_HAT = 12         # (4,) FAT estimate
OUT_ADAPTATION = 16    # (4,) observer prediction error [rad/s]
OUT_WEIGHT_NORM = 20   # Frobenius norm of all weights
OUT_TAU_UNSAT = 21     # (2,) torque before the limit [N m]
OUT_SATURATED = 23     # 1.0 if clipped
OUT_Q_DDOT = 24        # (2,) commanded gimbal acceleration [rad/s^2]
OUT_VELOCITY = 26      # (2,) z2 [rad/s]
OUT_SIZE = 28

# controller_step status codes (0: success)
OK = 0
BAD_STATE = 1
BAD_STATE_QUATERNION = 2
GIMBAL_SINGULAR = 3
BAD_REFERENCE = 4
BAD_REFERENCE_QUATERNION = 5
BAD_RESIDUAL = 6
BAD_ADAPTATION_ERROR = 7


@njit(cache=True)
def _pendulum_kinematics(quat: FloatArray, omega: FloatArray, q: FloatArray,
                         q_dot: FloatArray) -> tuple:  # pragma: no cover
    """Return (e, omega_p, e_dot, E (3, 2), beta) in floor axes."""
    rot = np.empty((3, 3))
    rotation_into(quat[0], quat[1], quat[2], quat[3], rot)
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
    e_dot = cross(omega_p, e)
    beta = cross(omega, w_rel) + cross(E[:, 0], E[:, 1]) * (q_dot[0] * q_dot[1])
    return e, omega_p, e_dot, E, beta


@njit(cache=True)
def control_kernel(x: FloatArray, ref: FloatArray, H: FloatArray, h: FloatArray,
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
    e_ddot_r = cross(omega_p_dot_r, er) + cross(omega_pr, e_dot_r)
    # partial feedback linearisation through the shell rows: omega_dot = -G q_ddot - g0
    Hoo = H[:3, :3].copy()
    rhs = np.empty((3, 3))
    rhs[:, 0] = H[:3, 3]
    rhs[:, 1] = H[:3, 4]
    rhs[:, 2] = h[:3]
    sol = solve(Hoo, rhs)
    G = sol[:, :2]
    g0 = sol[:, 2]
    # sigma_ddot = M q_ddot + n with sigma = P e, P = [[0, 1, 0], [-1, 0, 0]]
    Bq = E - G
    c0 = beta - g0
    centripetal = cross(omega_p, e_dot)
    M = np.empty((2, 2))
    n = np.empty(2)
    for k in range(2):
        col = cross(Bq[:, k], e)
        M[0, k] = col[1]
        M[1, k] = -col[0]
    base = cross(c0, e) + centripetal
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
    q_ddot = solve(M, rhs2)[:, 0]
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
    acc = solve(H, rhs5)[:, 0]
    omega_p_dot = acc[:3] + E[:, 0] * acc[3] + E[:, 1] * acc[4] + beta
    e_ddot = cross(omega_p_dot, e) + centripetal
    diag[16] = acc[0]
    diag[17] = acc[1]
    diag[18] = e_ddot[1]
    diag[19] = -e_ddot[0]
    diag[20] = e_dot[1]
    diag[21] = -e_dot[0]


# ------------------------------------------------------------------------------- FAT parts
@njit(cache=True)
def basis_into(kind: int, order: int, window: float, t: float,
               z: FloatArray) -> None:  # pragma: no cover
    """
    Fill z (size,) with the FAT basis at the scalar time t [s].

    Fourier (``order`` harmonics, size 2 n + 1) or shifted Legendre (degree ``order``, size
    n + 1) over the window [s], periodic beyond it; the operations of the scalar branches of
    ``FourierBasis.__call__`` and ``LegendreBasis.__call__``.
    """
    phase = t % window
    if kind == BASIS_FOURIER:
        arg = (2.0 * math.pi / window) * phase
        z[0] = 1.0 / math.sqrt(window)
        scale = math.sqrt(2.0 / window)
        for k in range(1, order + 1):
            z[2 * k - 1] = math.cos(arg * k) * scale
            z[2 * k] = math.sin(arg * k) * scale
        return
    s = 2.0 * phase / window - 1.0
    prev = 1.0
    cur = s
    z[0] = prev * math.sqrt(1.0 / window)
    if order >= 1:
        z[1] = cur * math.sqrt(3.0 / window)
    for k in range(1, order):
        nxt = ((2 * k + 1) * s * cur - k * prev) / (k + 1)
        z[k + 1] = nxt * math.sqrt((2.0 * (k + 1) + 1.0) / window)
        prev = cur
        cur = nxt


@njit(cache=True)
def estimate_add(w: FloatArray, z: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """Add W^T z to out (n_outputs,); W (size, n_outputs), z (size,)."""
    for j in range(w.shape[1]):
        acc = 0.0
        for i in range(w.shape[0]):
            acc += w[i, j] * z[i]
        out[j] += acc


@njit(cache=True)
def frobenius_norm(w: FloatArray) -> float:  # pragma: no cover
    """Return the Frobenius norm of W."""
    acc = 0.0
    for i in range(w.shape[0]):
        for j in range(w.shape[1]):
            acc += w[i, j] * w[i, j]
    return math.sqrt(acc)


@njit(cache=True)
def zoh_weight_update(w: FloatArray, z: FloatArray, e: FloatArray, dt: float, gain: float,
                      leakage: float, bound: float) -> None:  # pragma: no cover
    """
    Advance W in place by dt [s] > 0 with z and e held (``FatEstimator.update``).

    W <- exp(-a dt) W + (1 - exp(-a dt)) / a Gamma z e^T with a = leakage gain (dt Gamma z e^T
    for a = 0), then the radial projection onto ||W||_F <= bound.
    """
    a = leakage * gain
    if a > 0.0:
        decay = math.exp(-a * dt)
        drive = -math.expm1(-a * dt) / a
    else:
        decay = 1.0
        drive = dt
    c = drive * gain
    for i in range(w.shape[0]):
        for j in range(w.shape[1]):
            w[i, j] = w[i, j] * decay + c * (z[i] * e[j])
    norm = frobenius_norm(w)
    if norm > bound:
        f = bound / norm
        for i in range(w.shape[0]):
            for j in range(w.shape[1]):
                w[i, j] *= f


@njit(cache=True)
def _estimator_z(cfg: FloatArray, base: int, size: int,
                 t: float) -> FloatArray:  # pragma: no cover
    z = np.empty(size)
    basis_into(int(cfg[base]), int(cfg[base + 1]), cfg[base + 2], t, z)
    return z


@njit(cache=True)
def _update_estimator(cfg: FloatArray, base: int, w: FloatArray, z: FloatArray, e: FloatArray,
                      dt: float) -> None:  # pragma: no cover
    zoh_weight_update(w, z, e, dt, cfg[base + 3], cfg[base + 4], cfg[base + 5])


@njit(cache=True)
def _all_finite(v: FloatArray, n: int) -> bool:  # pragma: no cover
    for k in range(n):
        if not math.isfinite(v[k]):
            return False
    return True


@njit(cache=True)
def advance_to_midpoint(x: FloatArray, ref: FloatArray, half: float, radius: float,
                        x_out: FloatArray) -> None:  # pragma: no cover
    """
    Predict the measured state ``half`` seconds ahead, to first order; fill ``x_out`` (13,).

    The centre by the rolling constraint ``R (omega_y, -omega_x)``, the quaternion by
    ``q_dot = (omega, 0) * q / 2`` (floor-frame omega; renormalised); the gimbal angles by the
    reference's gimbal rates, and the rates (not measured to higher order) by the reference's
    accelerations ``omega_dot`` and ``q_ddot`` (``ref``: the packed reference at the same
    instant). Not by the measured gimbal rates: near the gimbal singularity (|cos q2| ~ 0.1,
    gimbal rates of tens of rad/s) that closed a loop through the law's gimbal-dependent
    input matrix at the sampling rate, and the gimbal chattered at +-100 rad/s in the stack.
    """
    for k in range(13):
        x_out[k] = x[k]
    wx = x[6]
    wy = x[7]
    wz = x[8]
    x_out[0] += half * radius * wy
    x_out[1] -= half * radius * wx
    qx = x[2]
    qy = x[3]
    qz = x[4]
    qw = x[5]
    c = 0.5 * half
    nx = qx + c * (qw * wx + wy * qz - wz * qy)
    ny = qy + c * (qw * wy + wz * qx - wx * qz)
    nz = qz + c * (qw * wz + wx * qy - wy * qx)
    nw = qw - c * (wx * qx + wy * qy + wz * qz)
    norm = math.sqrt(nx * nx + ny * ny + nz * nz + nw * nw)
    x_out[2] = nx / norm
    x_out[3] = ny / norm
    x_out[4] = nz / norm
    x_out[5] = nw / norm
    for k in range(3):
        x_out[6 + k] += half * ref[9 + k]
    for k in range(2):
        x_out[9 + k] += half * ref[14 + k]
        x_out[11 + k] += half * ref[16 + k]


@njit(cache=True)
def controller_step(t: float, dt: float, x: FloatArray, ref: FloatArray, cfg: FloatArray,
                    w_fat: FloatArray, w_bias: FloatArray, mem: FloatArray,
                    out: FloatArray) -> int:  # pragma: no cover
    """
    One update of the FAT tracking controller; fill ``out`` (OUT_SIZE,), advance the state.

    Parameters
    ----------
    t, dt : float
        Time and control period [s] (finite, dt >= 0: checked by the caller).
    x : ndarray, shape (13,)
        Measured state (layout of ``core/model.py``).
    ref : ndarray, shape (18,) or (21,)
        Packed reference (module docstring); its quaternion is normalised in place.
    cfg : ndarray, shape (CFG_SIZE,)
        Configuration (module docstring).
    w_fat, w_bias : ndarray, shape (size, 4) and (1, 4)
        The estimators' weights, advanced to t + dt in place.
    mem : ndarray, shape (MEM_SIZE,)
        Filter and observer state, advanced in place.
    out : ndarray, shape (OUT_SIZE,)
        Torques and diagnostics (layout above).

    Returns
    -------
    int
        ``OK``, or the code of the first failed input check; nothing is modified then, except
        for ``BAD_ADAPTATION_ERROR`` (a non-finite observer error, found after the observer
        step and before the weight update, where ``FatEstimator.update`` refuses it).

    """
    # input checks first: a refused input leaves every state untouched
    if not _all_finite(x, 13):
        return BAD_STATE
    qn = x[2] * x[2] + x[3] * x[3] + x[4] * x[4] + x[5] * x[5]
    if not 0.25 < qn < 4.0:
        return BAD_STATE_QUATERNION
    if abs(math.cos(x[10])) < 1e-3:
        return GIMBAL_SINGULAR
    if not _all_finite(ref, REF_SIZE):
        return BAD_REFERENCE
    rqn = ref[2] * ref[2] + ref[3] * ref[3] + ref[4] * ref[4] + ref[5] * ref[5]
    if not 0.25 < rqn < 4.0:
        return BAD_REFERENCE_QUATERNION
    use_residual = ref.shape[0] >= REF_SIZE + 3
    if use_residual and not _all_finite(ref[REF_SIZE:], 3):
        return BAD_RESIDUAL
    rn = math.sqrt(rqn)
    for k in range(2, 6):
        ref[k] /= rn
    # The torque is held over [t, t + dt]: the law acts on the state at the middle of that
    # interval (first-order prediction; the caller samples the reference there), not at its
    # start. The outputs' position, gimbal and orientation errors compare x with ref as given.
    xc = x
    if cfg[CFG_HOLD_MIDPOINT] != 0.0 and dt > 0.0:
        xc = np.empty(13)
        advance_to_midpoint(x, ref, 0.5 * dt, cfg[CFG_RADIUS], xc)
    H = np.empty((5, 5))
    h = np.empty(5)
    _blocks_kernel(cfg[CFG_MODEL:CFG_MODEL + 6], cfg[CFG_GRAVITY:CFG_GRAVITY + 3], xc, H, h)
    adaptive = cfg[CFG_ADAPTIVE] != 0.0
    # FAT estimate d_hat = W^T z(t) + w_0 (zero without adaptation)
    d_hat = np.zeros(4)
    z_fat = _estimator_z(cfg, CFG_FAT, w_fat.shape[0], t)
    z_bias = _estimator_z(cfg, CFG_BIAS, w_bias.shape[0], t)
    if adaptive:
        d_fat = np.zeros(4)
        estimate_add(w_fat, z_fat, d_fat)
        d_b = np.zeros(4)
        estimate_add(w_bias, z_bias, d_b)
        for k in range(4):
            d_hat[k] = d_fat[k] + d_b[k]
    # known shortfall of an inexact reference: -H_oo^-1 residual (horizontal part)
    d = d_hat.copy()
    if use_residual:
        r = ref[REF_SIZE:REF_SIZE + 3]
        if r[0] * r[0] + r[1] * r[1] + r[2] * r[2] != 0.0:
            rhs = np.empty((3, 1))
            for k in range(3):
                rhs[k, 0] = r[k]
            sol = solve(H[:3, :3].copy(), rhs)
            d[0] = d_hat[0] + -sol[0, 0]
            d[1] = d_hat[1] + -sol[1, 0]
    # d and its derivatives from the critically damped second-order filter (exact ZOH step)
    w = cfg[CFG_FILTER_W]
    filt = mem[MEM_FILTER:MEM_FILTER + 8]
    dd = np.empty((3, 4))
    if mem[MEM_FILTER_READY] == 0.0:
        for k in range(4):
            filt[k] = d[k]
            filt[4 + k] = 0.0
        mem[MEM_FILTER_READY] = 1.0
    elif dt > 0.0:
        decay = math.exp(-w * dt)
        for k in range(4):
            y = filt[k] - d[k]
            yd = filt[4 + k]
            filt[k] = decay * ((1.0 + w * dt) * y + dt * yd) + d[k]
            filt[4 + k] = decay * (-w * w * dt * y + (1.0 - w * dt) * yd)
    for k in range(4):
        dd[0, k] = d[k]
        dd[1, k] = filt[4 + k]
        dd[2, k] = w * w * (d[k] - filt[k]) - 2.0 * w * filt[4 + k]
    tau = np.empty(2)
    diag = np.empty(N_DIAG)
    control_kernel(xc, ref, H, h, cfg[CFG_K_U:CFG_K_U + 7], cfg[CFG_K_A:CFG_K_A + 7],
                   cfg[CFG_B], cfg[CFG_RADIUS], dd, cfg[CFG_TORQUE_LIMIT], cfg[CFG_LEAN_LIMIT],
                   tau, diag)
    # observer of r = (omega_x, omega_y, sigma_dot_x, sigma_dot_y):
    # r_hat_dot = r_dot_model(x, tau) + d_hat + L (r - r_hat); its error e drives the weights
    # The observer runs on the measured rates at t; with the hold midpoint, the model's
    # acceleration in diag[16:20] is the one at t + dt / 2 (the midpoint rule for its step).
    rates = np.empty(4)
    rates[0] = x[6]
    rates[1] = x[7]
    if xc is x:
        rates[2] = diag[20]
        rates[3] = diag[21]
    else:
        _, _, e_dot_x, _, _ = _pendulum_kinematics(x[2:6], x[6:9], x[9:11], x[11:13])
        rates[2] = e_dot_x[1]
        rates[3] = -e_dot_x[0]
    r_hat = mem[MEM_RATES:MEM_RATES + 4]
    if mem[MEM_OBSERVER_READY] == 0.0:
        for k in range(4):
            r_hat[k] = rates[k]
        mem[MEM_OBSERVER_READY] = 1.0
    err = np.empty(4)
    for k in range(4):
        err[k] = rates[k] - r_hat[k]
    if dt > 0.0:
        gain_l = cfg[CFG_OBSERVER_GAIN]
        for k in range(4):
            r_hat[k] += dt * (diag[16 + k] + d_hat[k] + gain_l * err[k])
    if adaptive and dt > 0.0:
        if not _all_finite(err, 4):
            return BAD_ADAPTATION_ERROR
        _update_estimator(cfg, CFG_FAT, w_fat, z_fat, err, dt)
        _update_estimator(cfg, CFG_BIAS, w_bias, z_bias, err, dt)
    # outputs
    out[OUT_TAU] = tau[0]
    out[OUT_TAU + 1] = tau[1]
    out[OUT_POSITION] = x[0] - ref[0]
    out[OUT_POSITION + 1] = x[1] - ref[1]
    out[OUT_OMEGA] = diag[2]
    out[OUT_OMEGA + 1] = diag[3]
    out[OUT_OMEGA + 2] = diag[15]
    out[OUT_LEAN] = diag[4]
    out[OUT_LEAN + 1] = diag[5]
    for k in range(2):
        out[OUT_Q + k] = (x[9 + k] - ref[12 + k] + math.pi) % (2.0 * math.pi) - math.pi
    out[OUT_ORIENTATION] = _orientation_error(x[2], x[3], x[4], x[5],
                                              ref[2], ref[3], ref[4], ref[5])
    for k in range(4):
        out[OUT_D_HAT + k] = d_hat[k]
        out[OUT_ADAPTATION + k] = err[k]
    out[OUT_WEIGHT_NORM] = math.hypot(frobenius_norm(w_fat), frobenius_norm(w_bias))
    out[OUT_TAU_UNSAT] = diag[10]
    out[OUT_TAU_UNSAT + 1] = diag[11]
    out[OUT_SATURATED] = diag[14]
    out[OUT_Q_DDOT] = diag[12]
    out[OUT_Q_DDOT + 1] = diag[13]
    out[OUT_VELOCITY] = diag[8]
    out[OUT_VELOCITY + 1] = diag[9]
    return OK


@njit(cache=True)
def _orientation_error(ax: float, ay: float, az: float, aw: float, bx: float, by: float,
                       bz: float, bw: float) -> float:  # pragma: no cover
    """Angle [rad] of conj(b) * a, as ``kinematics.orientation_error``."""
    w = ax * bx + ay * by + az * bz + aw * bw
    vx = bw * ax - aw * bx - (by * az - bz * ay)
    vy = bw * ay - aw * by - (bz * ax - bx * az)
    vz = bw * az - aw * bz - (bx * ay - by * ax)
    return 2.0 * math.atan2(math.sqrt(vx * vx + vy * vy + vz * vz), abs(w))
