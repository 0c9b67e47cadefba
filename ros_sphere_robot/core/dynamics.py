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
Full 3-D ball-pendulum model (thesis Sec. 2.2, with the corrections of THESIS_NOTES Sec. 1).

A thin spherical shell rolls without slipping on a plane (spin about the vertical free), with a
2-DOF pendulum hung at its centre and driven by two gimbal motors.

Conventions (see also ``core/model.py`` for the state layout and ``docs/dynamics.md``)
-------------------------------------------------------------------------------------
* Floor frame: x, y on the floor, z up; the shell centre c = (p_x, p_y, R). Gravity ``g_vec``
  is (0, 0, -g) on a level floor; a slope tilts it (``perturbations.gravity_vector``).
* Shell: mass m, radius R, central inertia J_o = (2/3) m R^2 I; orientation R_o (quaternion,
  scalar-last), angular velocity omega in floor axes. Rolling: v_c = omega x (R e_z), so the
  material contact point c - R e_z has zero velocity; a_c = omega_dot x (R e_z).
* Pendulum: gimbal R_y(q1) R_x(q2) relative to the shell, axes (floor axes)
  a1 = R_o (0, 1, 0), a2 = R_o (cos q1, 0, -sin q1), E = [a1 | a2]; body axis
  e_p = R_o R_y(q1) R_x(q2) (0, 0, -1); COM r = c + l_c e_p; central inertia
  J_p = J_t I + (J_a - J_t) e_p e_p^T; omega_p = omega + E q_dot.
* Generalized acceleration ``a = [omega_dot (3), q_ddot (2)]`` and the model
  ``H(x) a + h(x, g_vec) = [tau_ext (3), tau1, tau2]`` where tau_ext is an external torque on
  the shell (perturbations; zero in :func:`dynamics_blocks`).

Derivation (Newton-Euler; the tests check it against independent references)
---------------------------------------------------------------------------
(angular momentum about the moving contact point and Lagrange's equations of q, both by finite
differences of plainly computed momenta and energies; energy conservation; and the thesis's
(2.12)-(2.14) implemented literally with the corrections of THESIS_NOTES Sec. 1.)

With rho = c - P = R e_z + l_c e_p the pendulum COM seen from the contact point P,
omega_p_dot = omega_dot + E q_ddot + beta and the relative-acceleration bias
``beta = omega x (E q_dot) + (a1 x a2) q1_dot q2_dot`` (the omega_o x omega_rel term that the
printed (2.14) lacks), the pendulum COM acceleration is
``a_r = -rho x omega_dot - l_c e_p x (E q_ddot) + a_r0``,
``a_r0 = -l_c e_p x beta + l_c omega_p x (omega_p x e_p)``.

* Rows 0:3 (moment balance of shell + pendulum about the contact point; the contact force and
  the internal gimbal forces and motor torques drop out)::

      J_o omega_dot + m R e_z x (a_c - g_vec) + m_p rho x (a_r - g_vec)
          + J_p omega_p_dot + omega_p x J_p omega_p = tau_ext

* Rows 3:5 (the pendulum's angular-momentum balance about the centre, projected on a1, a2;
  the constraint torque of the gimbal is orthogonal to both axes, the motors supply tau_k)::

      a_k . [J_p omega_p_dot + omega_p x J_p omega_p + m_p l_c e_p x (a_r - g_vec)] = tau_k

These are Kane's equations with the generalized speeds (omega, q_dot), so H is the symmetric
positive-definite mass matrix of the kinetic energy. Blocks (ARCHITECTURE.md)::

    H_oo = J_o I + m R^2 (I - e_z e_z^T) + m_p (|rho|^2 I - rho rho^T) + J_p
    H_op[:, k] = J_p a_k - m_p l_c rho x (e_p x a_k),          H_po = H_op^T
    H_pp[j, k] = a_j . J_p a_k + m_p l_c^2 (a_j . a_k - (e_p . a_j)(e_p . a_k))
    h_o = -m R e_z x g_vec + m_p rho x (a_r0 - g_vec) + J_p beta + omega_p x J_p omega_p
    h_p[k] = a_k . [J_p beta + omega_p x J_p omega_p + m_p l_c e_p x (a_r0 - g_vec)]

Energy: E = 1/2 m |v_c|^2 + 1/2 J_o |omega|^2 + 1/2 m_p |v_r|^2 + 1/2 omega_p . J_p omega_p
- (m c + m_p r) . g_vec, with dE/dt = tau . q_dot + tau_ext . omega.

Performance: the kernels (``core/_dynamics_kernels.py``) are flat scalar code compiled by
numba (``cache=True``, so the compilation of the first call is reused by later processes).
:class:`CompiledDynamics` is the unchecked fast path for controllers and plants
(``blocks_into`` does not allocate).
"""

from __future__ import annotations

import functools
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core._dynamics_kernels import (_accel_kernel, _blocks_kernel,
                                                     _energy_kernel, _NO_PERTURBATION,
                                                     _rhs_kernel, N_PERTURBATION, WORK_SIZE)
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.model import (_vec as _vector, OMEGA, Q, QDOT, QUAT, SphereParams,
                                         STATE_SIZE)
from ros_sphere_robot.core.perturbations import Perturbations

__all__ = ['dynamics_blocks', 'accelerations', 'state_derivative', 'energy', 'power',
           'CompiledDynamics', 'params_array', 'gravity_of', 'contact_point_velocity',
           'pendulum_com', 'N_PERTURBATION', 'WORK_SIZE']


# --------------------------------------------------------------------------- python API
def params_array(params: SphereParams) -> NDArray[np.float64]:
    """Pack ``params`` for the kernels: (m, R, m_p, l_c, J_t, J_a) (a fresh array)."""
    if not isinstance(params, SphereParams):
        raise InvalidInputError(f'params must be a SphereParams, got {type(params).__name__}')
    return _params_array_cached(params).copy()


def _checked_params(params: SphereParams) -> NDArray[np.float64]:
    if not isinstance(params, SphereParams):
        raise InvalidInputError(f'params must be a SphereParams, got {type(params).__name__}')
    return _params_array_cached(params)


@functools.lru_cache(maxsize=64)
def _params_array_cached(params: SphereParams) -> NDArray[np.float64]:
    arr = np.array([params.shell_mass, params.shell_radius, params.pendulum_mass,
                    params.pendulum_com, params.pendulum_inertia_transverse,
                    params.pendulum_inertia_axial], dtype=float)
    return arr


@functools.lru_cache(maxsize=64)
def _perturbation_array_cached(perturbations: Perturbations) -> NDArray[np.float64]:
    arr = perturbations.as_array()
    return arr


def gravity_of(params: SphereParams, gravity: Optional[ArrayLike] = None,
               perturbations: Optional[Perturbations] = None) -> NDArray[np.float64]:
    """
    Return the gravity vector (3,) [m/s^2] in the floor frame.

    An explicit ``gravity`` wins; else the slope of ``perturbations``; else (0, 0, -g).
    """
    if gravity is not None:
        return _vector('gravity', gravity, 3)
    if perturbations is not None:
        return perturbations.gravity(params.gravity)
    return np.array([0.0, 0.0, -params.gravity])


def _state(x: ArrayLike) -> NDArray[np.float64]:
    arr = _vector('x', x, STATE_SIZE)
    if not 0.5 < float(np.dot(arr[QUAT], arr[QUAT])) < 2.0:
        raise InvalidInputError('x: the quaternion x[2:6] must be (nearly) unit')
    return arr


def dynamics_blocks(params: SphereParams, x: ArrayLike,
                    gravity: Optional[ArrayLike] = None
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """
    Return the mass matrix and bias of the full model, ``H a + h = [0, 0, 0, tau1, tau2]``.

    Parameters
    ----------
    params : SphereParams
        Physical parameters.
    x : array_like, shape (13,)
        State (layout in ``core/model.py``).
    gravity : array_like, shape (3,), optional
        Gravity in the floor frame [m/s^2]; default (0, 0, -g). A slope tilts it.

    Returns
    -------
    H : ndarray, shape (5, 5)
        Symmetric positive-definite mass matrix for ``a = [omega_dot, q_ddot]``
        [kg m^2]; blocks H_oo = H[:3, :3], H_op = H[:3, 3:], H_po = H[3:, :3], H_pp = H[3:, 3:].
    h : ndarray, shape (5,)
        Gravity, centripetal and gyroscopic terms [N m]; rows 0:3 the moment balance about the
        contact point, rows 3:5 the gimbal equations.

    Raises
    ------
    InvalidInputError
        Wrong shapes or non-finite values.

    Notes
    -----
    The feedforward torque of a consistent motion is ``tau = H[3:] @ a + h[3:]`` and its
    residual ``H[:3] @ a + h[:3]`` (THESIS_NOTES Sec. 4). For repeated calls use
    :class:`CompiledDynamics`, which skips validation and allocation.

    """
    H = np.empty((5, 5))
    h = np.empty(5)
    _blocks_kernel(_checked_params(params), gravity_of(params, gravity), _state(x), H, h)
    return H, h


def accelerations(params: SphereParams, x: ArrayLike, tau: ArrayLike,
                  gravity: Optional[ArrayLike] = None,
                  tau_ext: Optional[ArrayLike] = None) -> NDArray[np.float64]:
    """
    Return the generalized acceleration ``a = [omega_dot (3), q_ddot (2)]``.

    Parameters
    ----------
    params : SphereParams
        Physical parameters.
    x : array_like, shape (13,)
        State.
    tau : array_like, shape (2,)
        Gimbal motor torques [N m].
    gravity : array_like, shape (3,), optional
        Gravity in the floor frame [m/s^2]; default (0, 0, -g).
    tau_ext : array_like, shape (3,), optional
        External torque on the shell, floor axes [N m]; default zero.

    Returns
    -------
    ndarray, shape (5,)
        [rad/s^2].

    """
    pert = _NO_PERTURBATION.copy()
    if tau_ext is not None:
        pert[2:5] = _vector('tau_ext', tau_ext, 3)
    H = np.empty((5, 5))
    h = np.empty(5)
    acc = np.empty(5)
    _accel_kernel(_checked_params(params), gravity_of(params, gravity), pert, _state(x),
                  _vector('tau', tau, 2), 0.0, H, h, acc)
    return acc


def state_derivative(x: ArrayLike, tau: ArrayLike, params: SphereParams,
                     perturbations: Optional[Perturbations] = None,
                     t: float = 0.0) -> NDArray[np.float64]:
    """
    Return the state derivative of the full model.

    Parameters
    ----------
    x : array_like, shape (13,)
        State (layout in ``core/model.py``).
    tau : array_like, shape (2,)
        Gimbal motor torques (tau1, tau2) [N m].
    params : SphereParams
        Physical parameters of the plant.
    perturbations : Perturbations, optional
        Rolling resistance, spin friction, slope and disturbance torque (noise is ignored
        here; it only affects measurements).
    t : float
        Time [s] (for the time-varying disturbance).

    Returns
    -------
    ndarray, shape (13,)
        (p_dot, quat_dot, omega_dot, q_dot, q_ddot) in the state layout.

    Raises
    ------
    InvalidInputError
        Wrong shapes or non-finite values.

    """
    if perturbations is None:
        pert = _NO_PERTURBATION
    elif isinstance(perturbations, Perturbations):
        pert = _perturbation_array_cached(perturbations)
    else:
        raise InvalidInputError('perturbations must be a Perturbations or None, got '
                                f'{type(perturbations).__name__}')
    H = np.empty((5, 5))
    h = np.empty(5)
    acc = np.empty(5)
    xdot = np.empty(STATE_SIZE)
    _rhs_kernel(_checked_params(params), gravity_of(params, None, perturbations), pert,
                _state(x), _vector('tau', tau, 2), float(t), H, h, acc, xdot)
    return xdot


def energy(params: SphereParams, x: ArrayLike, gravity: Optional[ArrayLike] = None) -> float:
    """
    Return the total mechanical energy, kinetic plus potential [J].

    Parameters
    ----------
    params : SphereParams
        Physical parameters.
    x : array_like, shape (13,)
        State.
    gravity : array_like, shape (3,), optional
        Gravity in the floor frame [m/s^2]; default (0, 0, -g). The potential is
        ``-(m c + m_p r) . g_vec`` with c = (p_x, p_y, R) and r the pendulum COM (floor
        frame origin at floor level), i.e. (m + m_p) g R - m_p g l_c at hanging rest on a
        level floor.

    Returns
    -------
    float

    """
    return float(_energy_kernel(_checked_params(params), gravity_of(params, gravity),
                                _state(x)))


def power(x: ArrayLike, tau: ArrayLike, tau_ext: Optional[ArrayLike] = None) -> float:
    """Return the power of the motors and external torques, tau . q_dot + tau_ext . omega [W]."""
    arr = _state(x)
    out = float(np.dot(_vector('tau', tau, 2), arr[QDOT]))
    if tau_ext is not None:
        out += float(np.dot(_vector('tau_ext', tau_ext, 3), arr[OMEGA]))
    return out


def pendulum_com(params: SphereParams, x: ArrayLike) -> NDArray[np.float64]:
    """Return the pendulum COM r = c + l_c e_p (3,) [m] in the floor frame."""
    from ros_sphere_robot.core.kinematics import pendulum_axis
    arr = _state(x)
    c = np.array([arr[0], arr[1], params.shell_radius])
    return c + params.pendulum_com * pendulum_axis(arr[QUAT], arr[Q])


def contact_point_velocity(params: SphereParams, x: ArrayLike,
                           x_dot: ArrayLike) -> NDArray[np.float64]:
    """
    Return the velocity (3,) [m/s] of the shell's material point in contact with the floor.

    ``v_c + omega x (-R e_z)`` with v_c = (p_x_dot, p_y_dot, 0) taken from ``x_dot``; zero for
    rolling without slipping.
    """
    arr = _state(x)
    xd = _vector('x_dot', x_dot, STATE_SIZE)
    R = params.shell_radius
    w = arr[OMEGA]
    return np.array([xd[0], xd[1], 0.0]) + np.cross(w, np.array([0.0, 0.0, -R]))


class CompiledDynamics:
    """
    Allocation-free fast path to the compiled model (for controllers and plants).

    Inputs are not validated: pass contiguous float64 arrays of the right shapes.

    Parameters
    ----------
    params : SphereParams
        Physical parameters.
    gravity : array_like, shape (3,), optional
        Gravity in the floor frame [m/s^2]; default (0, 0, -g).
    perturbations : Perturbations, optional
        Torque perturbations used by :meth:`derivative` and :meth:`accelerations`; its slope
        sets the gravity when ``gravity`` is not given.

    Examples
    --------
    >>> model = CompiledDynamics(SphereParams())
    >>> H, h = model.blocks(SphereState().to_array())  # doctest: +SKIP

    """

    def __init__(self, params: SphereParams, gravity: Optional[ArrayLike] = None,
                 perturbations: Optional[Perturbations] = None) -> None:
        self.params = params
        self.p = params_array(params)
        self.g = gravity_of(params, gravity, perturbations)
        self.pert = (_NO_PERTURBATION.copy() if perturbations is None
                     else perturbations.as_array())
        self._H = np.empty((5, 5))
        self._h = np.empty(5)
        self._acc = np.empty(5)

    def blocks(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return fresh (H (5, 5), h (5,)) as :func:`dynamics_blocks` (no perturbations)."""
        H = np.empty((5, 5))
        h = np.empty(5)
        _blocks_kernel(self.p, self.g, x, H, h)
        return H, h

    def blocks_into(self, x: NDArray[np.float64], H: NDArray[np.float64],
                    h: NDArray[np.float64]) -> None:
        """Fill caller-owned H (5, 5) and h (5,) in place (the cheapest call)."""
        _blocks_kernel(self.p, self.g, x, H, h)

    def accelerations(self, x: NDArray[np.float64], tau: NDArray[np.float64],
                      t: float = 0.0) -> NDArray[np.float64]:
        """Return a = [omega_dot, q_ddot] (5,) including the torque perturbations at ``t``."""
        acc = np.empty(5)
        _accel_kernel(self.p, self.g, self.pert, x, tau, t, self._H, self._h, acc)
        return acc

    def derivative(self, x: NDArray[np.float64], tau: NDArray[np.float64],
                   t: float = 0.0) -> NDArray[np.float64]:
        """Return the time derivative x_dot (13,), as :func:`state_derivative` does."""
        xdot = np.empty(STATE_SIZE)
        _rhs_kernel(self.p, self.g, self.pert, x, tau, t, self._H, self._h, self._acc, xdot)
        return xdot

    def energy(self, x: NDArray[np.float64]) -> float:
        """Return the total energy [J] (gravity of this model)."""
        return float(_energy_kernel(self.p, self.g, x))
