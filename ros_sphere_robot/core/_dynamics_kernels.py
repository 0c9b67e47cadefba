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
Compiled kernels of the full 3-D ball-pendulum model (numba, ``cache=True``; private module).

The flat scalar code behind ``core/dynamics.py`` (its module docstring holds the model, the
conventions and the state layout): the mass matrix and bias blocks (``_blocks_kernel``), the
accelerations and right-hand side, the state check, the fixed-step RK4 loops and the plant's
packed buffer (``plant_buffer``, ``_plant_step``: one call per plant step of
``core/simulation.py``), and the energy. ``CompiledDynamics`` in ``core/dynamics.py`` is their
unchecked public fast path; the controller's kernel (``core/_fat_kernels.py``) calls
``_blocks_kernel`` directly.
"""

from __future__ import annotations

import math
from typing import Optional

from numba import njit
import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core._numerics_kernels import rotation_scalars, solve_inplace
from ros_sphere_robot.core.actuator import axis_torque, N_ACTUATOR
from ros_sphere_robot.core.model import STATE_SIZE


N_PERTURBATION = 10  # length of Perturbations.as_array()
_NO_PERTURBATION = np.zeros(N_PERTURBATION)


# --------------------------------------------------------------------------- compiled kernels
@njit(cache=True)
def _gimbal_frame(x: NDArray[np.float64]) -> tuple[float, ...]:  # pragma: no cover
    """
    Return the gimbal axes a1, a2 and the pendulum axis e_p (floor axes) of state ``x``.

    a1 = R_o (0, 1, 0), a2 = R_o (cos q1, 0, -sin q1), e_p = R_o (-s1 c2, s2, -c1 c2); the
    quaternion x[2:6] need not be exactly unit. Returned as 9 floats (no array, no allocation).
    """
    qx = x[2]
    qy = x[3]
    qz = x[4]
    qw = x[5]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_scalars(qx, qy, qz, qw)
    c1 = math.cos(x[9])
    s1 = math.sin(x[9])
    c2 = math.cos(x[10])
    s2 = math.sin(x[10])
    dx = -s1 * c2
    dz = -c1 * c2
    return (r01, r11, r21,
            c1 * r00 - s1 * r02, c1 * r10 - s1 * r12, c1 * r20 - s1 * r22,
            r00 * dx + r01 * s2 + r02 * dz, r10 * dx + r11 * s2 + r12 * dz,
            r20 * dx + r21 * s2 + r22 * dz)


@njit(cache=True)
def _blocks_kernel(p: NDArray[np.float64], g: NDArray[np.float64], x: NDArray[np.float64],
                   H: NDArray[np.float64], h: NDArray[np.float64]) -> None:  # pragma: no cover
    """Fill H (5, 5) and h (5,) for params ``p`` (6,), gravity ``g`` (3,) and state ``x``."""
    m = p[0]
    R = p[1]
    mp = p[2]
    lc = p[3]
    Jt = p[4]
    k = p[5] - Jt
    wx = x[6]
    wy = x[7]
    wz = x[8]
    qd1 = x[11]
    qd2 = x[12]
    a1x, a1y, a1z, a2x, a2y, a2z, ex, ey, ez = _gimbal_frame(x)
    # relative and pendulum angular velocity
    vx = qd1 * a1x + qd2 * a2x
    vy = qd1 * a1y + qd2 * a2y
    vz = qd1 * a1z + qd2 * a2z
    px = wx + vx
    py = wy + vy
    pz = wz + vz
    # beta = omega x omega_rel + (a1 x a2) qd1 qd2
    qq = qd1 * qd2
    bx = wy * vz - wz * vy + (a1y * a2z - a1z * a2y) * qq
    by = wz * vx - wx * vz + (a1z * a2x - a1x * a2z) * qq
    bz = wx * vy - wy * vx + (a1x * a2y - a1y * a2x) * qq
    # rho = R e_z + l_c e_p
    rx = lc * ex
    ry = lc * ey
    rz = R + lc * ez
    rr = rx * rx + ry * ry + rz * rz
    mR2 = m * R * R
    diag = 2.0 / 3.0 * mR2 + mR2 + mp * rr + Jt
    H[0, 0] = diag - mp * rx * rx + k * ex * ex
    H[1, 1] = diag - mp * ry * ry + k * ey * ey
    H[2, 2] = diag - mR2 - mp * rz * rz + k * ez * ez
    H[0, 1] = -mp * rx * ry + k * ex * ey
    H[0, 2] = -mp * rx * rz + k * ex * ez
    H[1, 2] = -mp * ry * rz + k * ey * ez
    H[1, 0] = H[0, 1]
    H[2, 0] = H[0, 2]
    H[2, 1] = H[1, 2]
    # H_op[:, k] = a_k (J_t + m_p l_c (rho . e)) + e (k (e . a_k) - m_p l_c (rho . a_k))
    mpl = mp * lc
    re = rx * ex + ry * ey + rz * ez
    ea1 = ex * a1x + ey * a1y + ez * a1z
    ea2 = ex * a2x + ey * a2y + ez * a2z
    ra1 = rx * a1x + ry * a1y + rz * a1z
    ra2 = rx * a2x + ry * a2y + rz * a2z
    fa = Jt + mpl * re
    f1 = k * ea1 - mpl * ra1
    f2 = k * ea2 - mpl * ra2
    H[0, 3] = a1x * fa + ex * f1
    H[1, 3] = a1y * fa + ey * f1
    H[2, 3] = a1z * fa + ez * f1
    H[0, 4] = a2x * fa + ex * f2
    H[1, 4] = a2y * fa + ey * f2
    H[2, 4] = a2z * fa + ez * f2
    for i in range(3):
        H[3, i] = H[i, 3]
        H[4, i] = H[i, 4]
    a11 = a1x * a1x + a1y * a1y + a1z * a1z
    a22 = a2x * a2x + a2y * a2y + a2z * a2z
    a12 = a1x * a2x + a1y * a2y + a1z * a2z
    ml2 = mpl * lc
    H[3, 3] = Jt * a11 + k * ea1 * ea1 + ml2 * (a11 - ea1 * ea1)
    H[4, 4] = Jt * a22 + k * ea2 * ea2 + ml2 * (a22 - ea2 * ea2)
    H[3, 4] = Jt * a12 + k * ea1 * ea2 + ml2 * (a12 - ea1 * ea2)
    H[4, 3] = H[3, 4]
    # bias terms
    pe = px * ex + py * ey + pz * ez
    pp = px * px + py * py + pz * pz
    # f = a_r0 - g, a_r0 = -l_c e x beta + l_c (omega_p (omega_p . e) - e |omega_p|^2)
    fx = -lc * (ey * bz - ez * by) + lc * (px * pe - ex * pp) - g[0]
    fy = -lc * (ez * bx - ex * bz) + lc * (py * pe - ey * pp) - g[1]
    fz = -lc * (ex * by - ey * bx) + lc * (pz * pe - ez * pp) - g[2]
    # L = J_p beta + omega_p x J_p omega_p = J_t beta + k (e . beta) e + k (e . w_p) w_p x e
    eb = ex * bx + ey * by + ez * bz
    Lx = Jt * bx + k * eb * ex + k * pe * (py * ez - pz * ey)
    Ly = Jt * by + k * eb * ey + k * pe * (pz * ex - px * ez)
    Lz = Jt * bz + k * eb * ez + k * pe * (px * ey - py * ex)
    mR = m * R
    h[0] = mR * g[1] + mp * (ry * fz - rz * fy) + Lx
    h[1] = -mR * g[0] + mp * (rz * fx - rx * fz) + Ly
    h[2] = mp * (rx * fy - ry * fx) + Lz
    tx = Lx + mpl * (ey * fz - ez * fy)
    ty = Ly + mpl * (ez * fx - ex * fz)
    tz = Lz + mpl * (ex * fy - ey * fx)
    h[3] = a1x * tx + a1y * ty + a1z * tz
    h[4] = a2x * tx + a2y * ty + a2z * tz


@njit(cache=True)
def _accel_kernel(p: NDArray[np.float64], g: NDArray[np.float64], pert: NDArray[np.float64],
                  x: NDArray[np.float64], tau: NDArray[np.float64], t: float,
                  H: NDArray[np.float64], h: NDArray[np.float64],
                  acc: NDArray[np.float64]) -> None:  # pragma: no cover
    """Generalized acceleration (5,) into ``acc``, with the perturbation torques ``pert``."""
    _blocks_kernel(p, g, x, H, h)
    sn = math.sin(pert[8] * t + pert[9])
    h[0] = pert[2] + pert[5] * sn - pert[0] * x[6] - h[0]
    h[1] = pert[3] + pert[6] * sn - pert[0] * x[7] - h[1]
    h[2] = pert[4] + pert[7] * sn - pert[1] * x[8] - h[2]
    h[3] = tau[0] - h[3]
    h[4] = tau[1] - h[4]
    solve_inplace(H, h, acc)


@njit(cache=True)
def _rhs_kernel(p: NDArray[np.float64], g: NDArray[np.float64], pert: NDArray[np.float64],
                x: NDArray[np.float64], tau: NDArray[np.float64], t: float,
                H: NDArray[np.float64], h: NDArray[np.float64], acc: NDArray[np.float64],
                xdot: NDArray[np.float64]) -> None:  # pragma: no cover
    """
    State derivative (13,) into ``xdot``.

    Repeats the few lines of :func:`_accel_kernel` instead of calling it: one nesting level
    less (fewer array arguments passed and reference-counted) makes an RK4 step ~25 % faster.
    """
    _blocks_kernel(p, g, x, H, h)
    wx = x[6]
    wy = x[7]
    wz = x[8]
    sn = math.sin(pert[8] * t + pert[9])
    h[0] = pert[2] + pert[5] * sn - pert[0] * wx - h[0]
    h[1] = pert[3] + pert[6] * sn - pert[0] * wy - h[1]
    h[2] = pert[4] + pert[7] * sn - pert[1] * wz - h[2]
    h[3] = tau[0] - h[3]
    h[4] = tau[1] - h[4]
    solve_inplace(H, h, acc)
    R = p[1]
    qx = x[2]
    qy = x[3]
    qz = x[4]
    qw = x[5]
    xdot[0] = R * wy
    xdot[1] = -R * wx
    xdot[2] = 0.5 * (qw * wx + wy * qz - wz * qy)
    xdot[3] = 0.5 * (qw * wy + wz * qx - wx * qz)
    xdot[4] = 0.5 * (qw * wz + wx * qy - wy * qx)
    xdot[5] = -0.5 * (wx * qx + wy * qy + wz * qz)
    xdot[6] = acc[0]
    xdot[7] = acc[1]
    xdot[8] = acc[2]
    xdot[9] = x[11]
    xdot[10] = x[12]
    xdot[11] = acc[3]
    xdot[12] = acc[4]


@njit(cache=True)
def _check_state(x: NDArray[np.float64], omega_max: float, q_dot_max: float,
                 cos_q2_min: float) -> int:  # pragma: no cover
    """Return 0 for a good state, else 1 non-finite, 2 omega, 3 q_dot, 4 gimbal singular."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return 1
    if x[6] * x[6] + x[7] * x[7] + x[8] * x[8] > omega_max * omega_max:
        return 2
    if x[11] * x[11] + x[12] * x[12] > q_dot_max * q_dot_max:
        return 3
    if abs(math.cos(x[10])) < cos_q2_min:
        return 4
    return 0


WORK_SIZE = 25 + 5 + 5 + 5 * STATE_SIZE  # scratch floats of the RK4 kernels


@njit(cache=True)
def _rk4_inplace(p: NDArray[np.float64], g: NDArray[np.float64], pert: NDArray[np.float64],
                 xc: NDArray[np.float64], tau: NDArray[np.float64], t0: float, hstep: float,
                 n: int, limits: NDArray[np.float64],
                 work: NDArray[np.float64]) -> int:  # pragma: no cover
    """
    Take ``n`` RK4 steps of ``hstep`` on ``xc`` in place; stop at the first bad state.

    The quaternion is renormalised after every step. On failure ``xc`` holds the bad state and
    the status of :func:`_check_state` is returned; 0 when all steps succeeded.
    """
    N = xc.shape[0]
    H = work[0:25].reshape((5, 5))
    h = work[25:30]
    acc = work[30:35]
    k1 = work[35:35 + N]
    k2 = work[35 + N:35 + 2 * N]
    k3 = work[35 + 2 * N:35 + 3 * N]
    k4 = work[35 + 3 * N:35 + 4 * N]
    xt = work[35 + 4 * N:35 + 5 * N]
    half = 0.5 * hstep
    sixth = hstep / 6.0
    for step in range(n):
        t = t0 + step * hstep
        _rhs_kernel(p, g, pert, xc, tau, t, H, h, acc, k1)
        for i in range(N):
            xt[i] = xc[i] + half * k1[i]
        _rhs_kernel(p, g, pert, xt, tau, t + half, H, h, acc, k2)
        for i in range(N):
            xt[i] = xc[i] + half * k2[i]
        _rhs_kernel(p, g, pert, xt, tau, t + half, H, h, acc, k3)
        for i in range(N):
            xt[i] = xc[i] + hstep * k3[i]
        _rhs_kernel(p, g, pert, xt, tau, t + hstep, H, h, acc, k4)
        for i in range(N):
            xc[i] += sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        nq = math.sqrt(xc[2] * xc[2] + xc[3] * xc[3] + xc[4] * xc[4] + xc[5] * xc[5])
        if nq > 0.0:
            for i in range(2, 6):
                xc[i] /= nq
        status = _check_state(xc, limits[0], limits[1], limits[2])
        if status != 0:
            return status
    return 0


@njit(cache=True)
def _rk4_kernel(p: NDArray[np.float64], g: NDArray[np.float64], pert: NDArray[np.float64],
                x: NDArray[np.float64], tau: NDArray[np.float64], t0: float, hstep: float,
                n: int, limits: NDArray[np.float64], work: NDArray[np.float64],
                out: NDArray[np.float64]) -> int:  # pragma: no cover
    """
    Take ``n`` RK4 steps of size ``hstep`` from ``x`` at ``t0`` with constant ``tau``.

    ``out`` receives the final state (``x`` is not modified); on failure (non-zero status of
    :func:`_check_state`) ``out`` holds the bad state and the caller keeps ``x``.
    ``work`` is scratch of at least ``WORK_SIZE`` floats.
    """
    for i in range(x.shape[0]):
        out[i] = x[i]
    return _rk4_inplace(p, g, pert, out, tau, t0, hstep, n, limits, work)


# Layout of the single buffer of a plant (one array argument instead of six: the numba call
# overhead of a step is dominated by unboxing the arguments).
PLANT_P = slice(0, 6)
PLANT_G = slice(6, 9)
PLANT_PERT = slice(9, 9 + N_PERTURBATION)
PLANT_LIMITS = slice(19, 22)
PLANT_X = slice(22, 22 + STATE_SIZE)
PLANT_BACKUP = slice(22 + STATE_SIZE, 22 + 2 * STATE_SIZE)
PLANT_WORK = slice(22 + 2 * STATE_SIZE, 22 + 2 * STATE_SIZE + WORK_SIZE)
_ACT = 22 + 2 * STATE_SIZE + WORK_SIZE
PLANT_ACTUATOR = slice(_ACT, _ACT + N_ACTUATOR)   # ActuatorParams.as_array()
PLANT_APPLIED = slice(_ACT + N_ACTUATOR, _ACT + N_ACTUATOR + 2)  # out: torque of the last step
PLANT_LIMITED = _ACT + N_ACTUATOR + 2              # out: steps in which the actuator limited
PLANT_SIZE = _ACT + N_ACTUATOR + 3


def plant_buffer(p: NDArray[np.float64], g: NDArray[np.float64], pert: NDArray[np.float64],
                 limits: NDArray[np.float64], x: NDArray[np.float64],
                 actuator: Optional[NDArray[np.float64]] = None) -> NDArray[np.float64]:
    """
    Pack params, gravity, perturbations, limits, state, actuator for :func:`_plant_step`.

    ``actuator`` is ``ActuatorParams.as_array()``; None (zeros) is the ideal actuator.
    """
    buf = np.zeros(PLANT_SIZE)
    buf[PLANT_P] = p
    buf[PLANT_G] = g
    buf[PLANT_PERT] = pert
    buf[PLANT_LIMITS] = limits
    buf[PLANT_X] = x
    if actuator is not None:
        buf[PLANT_ACTUATOR] = actuator
    return buf


@njit(cache=True)
def _plant_step(buf: NDArray[np.float64], tau: NDArray[np.float64], t0: float, hstep: float,
                n: int) -> int:  # pragma: no cover
    """
    Advance the state held in ``buf`` (layout ``PLANT_*``) by ``n`` RK4 steps of ``hstep``.

    With the actuator enabled (``buf[PLANT_ACTUATOR][0]`` non-zero) the command ``tau`` is
    limited before every step with the gimbal rates at its start (``actuator.axis_torque``) and
    held over the step. ``buf[PLANT_APPLIED]`` receives the torque of the last step and
    ``buf[PLANT_LIMITED]`` the number of steps in which it differed from ``tau``. On failure
    the state is restored to its value before the call and the non-zero status of
    :func:`_check_state` is returned.
    """
    x = buf[22:22 + STATE_SIZE]
    backup = buf[22 + STATE_SIZE:22 + 2 * STATE_SIZE]
    for i in range(STATE_SIZE):
        backup[i] = x[i]
    p = buf[0:6]
    g = buf[6:9]
    pert = buf[9:19]
    limits = buf[19:22]
    work = buf[22 + 2 * STATE_SIZE:_ACT]
    act = buf[_ACT:_ACT + N_ACTUATOR]
    applied = buf[_ACT + N_ACTUATOR:_ACT + N_ACTUATOR + 2]
    if act[0] == 0.0:
        status = _rk4_inplace(p, g, pert, x, tau, t0, hstep, n, limits, work)
        applied[0] = tau[0]
        applied[1] = tau[1]
        buf[_ACT + N_ACTUATOR + 2] = 0.0
    else:
        limited = 0
        status = 0
        for step in range(n):
            applied[0] = axis_torque(tau[0], x[11], act[1], act[2], act[3])
            applied[1] = axis_torque(tau[1], x[12], act[1], act[2], act[3])
            if applied[0] != tau[0] or applied[1] != tau[1]:
                limited += 1
            status = _rk4_inplace(p, g, pert, x, applied, t0 + step * hstep, hstep, 1, limits,
                                  work)
            if status != 0:
                break
        buf[_ACT + N_ACTUATOR + 2] = limited
    if status != 0:
        for i in range(STATE_SIZE):
            x[i] = backup[i]
    return status


@njit(cache=True)
def _rk4_samples(p: NDArray[np.float64], g: NDArray[np.float64], pert: NDArray[np.float64],
                 tau: NDArray[np.float64], times: NDArray[np.float64], substeps: int,
                 limits: NDArray[np.float64], work: NDArray[np.float64],
                 out: NDArray[np.float64]) -> int:  # pragma: no cover
    """
    Fill ``out[k]`` (k >= 1) from ``out[0]`` with ``substeps`` RK4 steps per sample interval.

    Constant torque. Returns -1 on success, else the index k of the first failed sample
    (``status`` is then found by :func:`_check_state` on ``out[k]``).
    """
    xc = out[0].copy()
    for k in range(times.shape[0] - 1):
        hstep = (times[k + 1] - times[k]) / substeps
        status = _rk4_inplace(p, g, pert, xc, tau, times[k], hstep, substeps, limits, work)
        for i in range(xc.shape[0]):
            out[k + 1, i] = xc[i]
        if status != 0:
            return k + 1
    return -1


@njit(cache=True)
def _energy_kernel(p: NDArray[np.float64], g: NDArray[np.float64],
                   x: NDArray[np.float64]) -> float:  # pragma: no cover
    """Total energy (kinetic + potential) [J]."""
    m = p[0]
    R = p[1]
    mp = p[2]
    lc = p[3]
    Jt = p[4]
    k = p[5] - Jt
    wx = x[6]
    wy = x[7]
    wz = x[8]
    a1x, a1y, a1z, a2x, a2y, a2z, ex, ey, ez = _gimbal_frame(x)
    px = wx + x[11] * a1x + x[12] * a2x
    py = wy + x[11] * a1y + x[12] * a2y
    pz = wz + x[11] * a1z + x[12] * a2z
    vcx = R * wy
    vcy = -R * wx
    vrx = vcx + lc * (py * ez - pz * ey)
    vry = vcy + lc * (pz * ex - px * ez)
    vrz = lc * (px * ey - py * ex)
    pe = px * ex + py * ey + pz * ez
    kin = 0.5 * m * (vcx * vcx + vcy * vcy)
    kin += (1.0 / 3.0) * m * R * R * (wx * wx + wy * wy + wz * wz)
    kin += 0.5 * mp * (vrx * vrx + vry * vry + vrz * vrz)
    kin += 0.5 * (Jt * (px * px + py * py + pz * pz) + k * pe * pe)
    cx = x[0]
    cy = x[1]
    pot = -(m + mp) * (g[0] * cx + g[1] * cy + g[2] * R)
    pot -= mp * lc * (g[0] * ex + g[1] * ey + g[2] * ez)
    return kin + pot
