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
Reduced base/fibre systems: hoop-pendulum, cart-pole and planar ballbot.

Common form (THESIS_NOTES Sec. 3)
---------------------------------
Each system has a *base* coordinate ``theta`` (the actuated, collocated one after partial
feedback linearisation, PFL) and a *fibre* coordinate ``phi`` that nothing acts on directly.
After PFL the dynamics read::

    theta_ddot = u
    phi_ddot   = F(theta, theta_dot, u) = f0(theta, theta_dot) + f1(theta) u

with no dependence on ``phi`` or ``phi_dot`` (the systems are *base-free* in the fibre).
``F`` is odd in ``(theta, u)`` jointly and even in ``theta_dot``, which is what makes the
geometric-phase planner (:mod:`ros_sphere_robot.core.planner`) end every swing at rest.
Linearised at rest: ``phi_ddot ~ a theta + b u``.

State of every reduced system: ``(theta, phi, theta_dot, phi_dot)`` [rad or m, rad/s or m/s],
shape ``(4,)`` or ``(4, n)`` (vectorised along the last axis).

Systems
-------
* :class:`HoopPendulum` (thesis eqs. (2.22)-(2.27), with the bracket of (2.25) restored,
  THESIS_NOTES Sec. 1.3): ``phi`` the shell (hoop) rolling angle about the axis normal to the
  plane of travel, ``theta = phi + q1`` the absolute pendulum angle from the downward
  vertical. Centre displacement ``R phi`` along the travel direction. Physical input: the
  motor torque ``tau_theta`` [N m] (``= tau1`` when rolling along the shell's x axis).
  :meth:`HoopPendulum.from_sphere` maps the 3-D robot's parameters (exact in straight rolling).
* :class:`CartPole` (pole hanging): ``phi = x`` the cart position [m], ``theta`` the pole
  angle from the downward vertical; the physical input is the force on the cart [N]. PFL is
  non-collocated in the physical sense (``theta_ddot = u`` is imposed through the cart force)
  and singular at ``|theta| = pi/2``.
* :class:`PlanarBallbot` (body above the ball): the hoop-pendulum with ``l -> -l``;
  ``phi`` the ball angle, ``theta`` the body tilt from the upward vertical, input the motor
  torque between body and ball [N m]; admissible ``|theta| < pi/2``.

The thesis's Chapter 3 parameter values are unknown (THESIS_NOTES Sec. 8); the defaults of
:class:`CartPole` and :class:`PlanarBallbot` are ours.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core import _planner_kernels as _kernels
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.model import HoopParams, SphereParams
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['BaseFibreSystem', 'HoopPendulum', 'CartPole', 'PlanarBallbot']

FloatArray = NDArray[np.float64]


def _state(x: ArrayLike) -> FloatArray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim < 1 or arr.shape[0] != 4:
        raise InvalidInputError(f'state must have shape (4,) or (4, n) as (theta, phi, '
                                f'theta_dot, phi_dot), got {arr.shape}')
    return arr


class BaseFibreSystem(abc.ABC):
    """
    A reduced system in collocated-PFL base/fibre form (module docstring).

    Subclasses provide ``fibre_terms`` (``f0``, ``f1`` with ``F = f0 + f1 u``), their partial
    derivatives, the linearisation ``a``, ``b``, the physical input of a motion and the full
    dynamics driven by the physical input.
    """

    #: Short name used in tables and messages.
    name: str = 'system'
    #: Unit of the fibre coordinate.
    fibre_unit: str = 'rad'
    #: Unit of the physical input.
    input_unit: str = 'N m'

    # -- PFL form -------------------------------------------------------------------------
    @abc.abstractmethod
    def fibre_terms(self, theta: ArrayLike,
                    theta_dot: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """
        Return ``(f0, f1)`` with ``F(theta, theta_dot, u) = f0 + f1 u`` (broadcast shapes).

        Parameters
        ----------
        theta : array_like
            Base angle [rad].
        theta_dot : array_like
            Base rate [rad/s].

        Returns
        -------
        f0, f1 : ndarray
            Drift [fibre unit / s^2] and input gain [fibre unit / rad].

        """

    def fibre_acceleration(self, theta: ArrayLike, theta_dot: ArrayLike,
                           u: ArrayLike) -> FloatArray:
        """
        Return the fibre acceleration ``phi_ddot = F(theta, theta_dot, u)`` (vectorised).

        Parameters
        ----------
        theta : array_like
            Base angle [rad].
        theta_dot : array_like
            Base rate [rad/s].
        u : array_like
            Base acceleration ``theta_ddot`` (the PFL input) [rad/s^2].

        Returns
        -------
        ndarray
            ``phi_ddot`` [fibre unit / s^2], broadcast shape of the arguments.

        """
        f0, f1 = self.fibre_terms(theta, theta_dot)
        return f0 + f1 * np.asarray(u, dtype=float)

    @abc.abstractmethod
    def fibre_jet(self, theta: ArrayLike, theta_dot: ArrayLike, u: ArrayLike
                  ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """
        Return ``F`` and its partial derivatives ``(F, F_theta, F_theta_dot, F_u)``.

        Parameters
        ----------
        theta : array_like
            Base angle [rad].
        theta_dot : array_like
            Base rate [rad/s].
        u : array_like
            Base acceleration [rad/s^2].

        Returns
        -------
        tuple of ndarray
            Broadcast shapes (used in the planner's quadratures and the optimal-control
            solvers; ``F_u = f1``).

        """

    def _kernel_spec(self) -> tuple[int, FloatArray] | None:
        """Return ``(kind, parameters)`` of the planner's compiled ``F`` (None: no kernel)."""
        return None

    @property
    @abc.abstractmethod
    def a(self) -> float:
        """Linearisation ``phi_ddot ~ a theta + b u``: coefficient ``a`` [1/s^2]."""

    @property
    @abc.abstractmethod
    def b(self) -> float:
        """Linearisation ``phi_ddot ~ a theta + b u``: coefficient ``b`` [-]."""

    @property
    @abc.abstractmethod
    def base_limit(self) -> float:
        """Admissible base range ``|theta| < base_limit`` [rad] (``inf``: unrestricted)."""

    @property
    @abc.abstractmethod
    def speed_scale(self) -> float:
        """Factor from fibre rate to linear speed (``R`` for rolling systems, 1 for a cart)."""

    # -- physical layer -------------------------------------------------------------------
    @abc.abstractmethod
    def physical_input(self, theta: ArrayLike, theta_dot: ArrayLike,
                       u: ArrayLike) -> FloatArray:
        """
        Return the physical input that realises ``theta_ddot = u`` (the PFL inverse).

        Parameters
        ----------
        theta : array_like
            Base angle [rad].
        theta_dot : array_like
            Base rate [rad/s].
        u : array_like
            Base acceleration [rad/s^2].

        Returns
        -------
        ndarray
            Motor torque [N m] or cart force [N] (:attr:`input_unit`).

        """

    @abc.abstractmethod
    def full_dynamics(self, state: ArrayLike, physical_input: ArrayLike) -> FloatArray:
        """
        Return the state derivative under the physical input (for simulation).

        Parameters
        ----------
        state : array_like, shape (4,) or (4, n)
            ``(theta, phi, theta_dot, phi_dot)``.
        physical_input : array_like, shape () or (n,)
            Motor torque [N m] or cart force [N].

        Returns
        -------
        ndarray, shape of ``state``
            ``(theta_dot, phi_dot, theta_ddot, phi_ddot)``.

        """

    @abc.abstractmethod
    def energy(self, state: ArrayLike) -> FloatArray:
        """
        Return the total mechanical energy [J] of ``state`` (shape (4,) or (4, n)).

        Parameters
        ----------
        state : array_like
            ``(theta, phi, theta_dot, phi_dot)``.

        Returns
        -------
        ndarray
            Kinetic plus potential energy.

        """

    @abc.abstractmethod
    def input_power(self, state: ArrayLike, physical_input: ArrayLike) -> FloatArray:
        """
        Return the power [W] the physical input feeds into the system (``dE/dt``).

        Parameters
        ----------
        state : array_like
            ``(theta, phi, theta_dot, phi_dot)``.
        physical_input : array_like
            Motor torque [N m] or cart force [N].

        Returns
        -------
        ndarray
            Power; equals the time derivative of :meth:`energy` along the full dynamics.

        """


class _RollingPendulum(BaseFibreSystem):
    """
    Hoop-pendulum algebra with a signed lever ``lam`` (``+l`` hanging, ``-l`` above the ball).

    (J_c - m_p R lam cos th) phi_dd + (J_p - m_p R lam cos th) th_dd
        + m_p lam sin th (g + R th_d^2) = 0                                         (2.22)
    -m_p R lam cos th phi_dd + J_p th_dd + m_p g lam sin th = tau                   (2.23)
    """

    _J_c: float
    _J_p: float
    _m_p: float
    _lam: float
    _R: float
    _g: float

    def _setup(self, J_c: float, J_p: float, m_p: float, lam: float, R: float,
               g: float) -> None:
        # Hanging pendulum: the PFL denominator J_c - m_p R l cos(theta) must stay positive for
        # every theta. Above the ball (lam < 0) it is positive on the admissible |theta| < pi/2.
        if lam > 0.0 and J_c <= m_p * R * lam:
            raise ParameterError(f'{type(self).__name__}: J_c = {J_c:.6g} kg m^2 must exceed '
                                 f'm_p R l = {m_p * R * abs(lam):.6g} kg m^2 (PFL defined '
                                 f'globally)')
        for key, value in (('_J_c', J_c), ('_J_p', J_p), ('_m_p', m_p), ('_lam', lam),
                           ('_R', R), ('_g', g)):
            object.__setattr__(self, key, float(value))

    def fibre_terms(self, theta: ArrayLike,
                    theta_dot: ArrayLike) -> tuple[FloatArray, FloatArray]:
        th = np.asarray(theta, dtype=float)
        thd = np.asarray(theta_dot, dtype=float)
        k = self._m_p * self._R * self._lam
        c = np.cos(th)
        den = self._J_c - k * c
        f0 = -self._m_p * self._lam * np.sin(th) * (self._g + self._R * thd * thd) / den
        f1 = -(self._J_p - k * c) / den
        return f0, f1 + 0.0 * thd

    def fibre_jet(self, theta: ArrayLike, theta_dot: ArrayLike, u: ArrayLike
                  ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        th = np.asarray(theta, dtype=float)
        thd = np.asarray(theta_dot, dtype=float)
        uu = np.asarray(u, dtype=float)
        k = self._m_p * self._R * self._lam
        ml = self._m_p * self._lam
        c, s = np.cos(th), np.sin(th)
        inv = 1.0 / (self._J_c - k * c)
        q = self._g + self._R * thd * thd
        gain = (k * c - self._J_p) * inv          # F_u = f1
        F = gain * uu - ml * s * q * inv
        # F = -N / den with N = ml s q + (J_p - k c) u and d(den)/dtheta = k s.
        F_th = -(ml * c * q + k * s * uu + F * k * s) * inv
        F_thd = (-2.0 * ml * self._R) * s * thd * inv
        return F, F_th, F_thd, gain

    def _kernel_spec(self) -> tuple[int, FloatArray] | None:
        # Only when fibre_jet is this class's closed form (a subclass may redefine it).
        if type(self).fibre_jet is not _RollingPendulum.fibre_jet:
            return None
        return _kernels.KIND_ROLLING, np.array([self._J_c, self._J_p, self._m_p, self._lam,
                                                self._R, self._g])

    @property
    def a(self) -> float:
        return -self._m_p * self._g * self._lam / (self._J_c - self._m_p * self._R * self._lam)

    @property
    def b(self) -> float:
        k = self._m_p * self._R * self._lam
        return -(self._J_p - k) / (self._J_c - k)

    @property
    def speed_scale(self) -> float:
        return self._R

    def physical_input(self, theta: ArrayLike, theta_dot: ArrayLike,
                       u: ArrayLike) -> FloatArray:
        th = np.asarray(theta, dtype=float)
        uu = np.asarray(u, dtype=float)
        phi_dd = self.fibre_acceleration(th, theta_dot, uu)
        k = self._m_p * self._R * self._lam
        return -k * np.cos(th) * phi_dd + self._J_p * uu + self._m_p * self._g * self._lam * \
            np.sin(th)

    def full_dynamics(self, state: ArrayLike, physical_input: ArrayLike) -> FloatArray:
        x = _state(state)
        th, thd, phid = x[0], x[2], x[3]
        tau = np.asarray(physical_input, dtype=float)
        k = self._m_p * self._R * self._lam
        c, s = np.cos(th), np.sin(th)
        # [[m11, m12], [m21, m22]] [phi_dd, th_dd] = [r1, r2]
        m11 = self._J_c - k * c
        m12 = self._J_p - k * c
        m21 = -k * c
        m22 = self._J_p
        r1 = -self._m_p * self._lam * s * (self._g + self._R * thd * thd)
        r2 = tau - self._m_p * self._g * self._lam * s
        det = m11 * m22 - m12 * m21
        phi_dd = (r1 * m22 - m12 * r2) / det
        th_dd = (m11 * r2 - m21 * r1) / det
        return np.array([thd, phid, th_dd, phi_dd + 0.0 * th_dd])

    def energy(self, state: ArrayLike) -> FloatArray:
        x = _state(state)
        th, thd, phid = x[0], x[2], x[3]
        k = self._m_p * self._R * self._lam
        c = np.cos(th)
        return (0.5 * self._J_c * phid ** 2 - k * c * phid * thd + 0.5 * self._J_p * thd ** 2
                - self._m_p * self._g * self._lam * c)

    def input_power(self, state: ArrayLike, physical_input: ArrayLike) -> FloatArray:
        x = _state(state)
        # The motor acts on the relative angle theta - phi (pendulum against shell).
        return np.asarray(physical_input, dtype=float) * (x[2] - x[3])


@dataclass(frozen=True)
class HoopPendulum(_RollingPendulum):
    """
    Hoop-pendulum of the spherical robot in straight rolling (thesis eqs. (2.22)-(2.27)).

    ``phi`` is the shell rolling angle [rad] (centre displacement ``R phi``), ``theta`` the
    absolute pendulum angle from the downward vertical [rad] (``theta = phi + q1``), the
    physical input the motor torque ``tau_theta`` [N m] on the pendulum (its negative on the
    shell). PFL (2.24)-(2.25) with the restored bracket::

        phi_ddot = -[m_p l sin(theta) (g + R theta_dot^2) + (J_p - m_p R l cos(theta)) u]
                   / (J_c - m_p R l cos(theta))

    Linearisation (2.29): ``a = -m_p g l / (J_c - m_p R l)``,
    ``b = -(J_p - m_p R l) / (J_c - m_p R l)``. Defaults: our example robot (``a = -22.93``,
    ``b = +0.109``). The base range is unrestricted; the planner still keeps swings below pi.
    """

    J_c: float = param(0.031666666666666667, unit='kg m^2', low=1e-9, high=1e6,
                       description='Shell inertia about the contact point plus total mass at '
                                   'the centre, J_o + (m + m_p) R^2.')
    J_p: float = param(0.0032, unit='kg m^2', low=1e-12, high=1e6,
                       description='Pendulum inertia about the pivot (shell centre).')
    m_p: float = param(1.5, unit='kg', low=1e-6, high=1e6, description='Pendulum mass.')
    l: float = param(0.04, unit='m', low=1e-6, high=100.0,
                     description='Pendulum COM distance from the shell centre.')
    R: float = param(0.1, unit='m', low=1e-6, high=100.0, description='Shell radius.')
    g: float = param(9.81, unit='m/s^2', low=1e-6, high=100.0,
                     description='Gravitational acceleration.')

    name = 'hoop-pendulum'
    fibre_unit = 'rad'
    input_unit = 'N m'

    def __post_init__(self) -> None:
        check_fields(self)
        self._setup(self.J_c, self.J_p, self.m_p, self.l, self.R, self.g)

    @classmethod
    def from_hoop(cls, hoop: HoopParams) -> HoopPendulum:
        """Build from :class:`~ros_sphere_robot.core.model.HoopParams`."""
        return cls(J_c=hoop.J_c, J_p=hoop.J_p, m_p=hoop.m_p, l=hoop.l, R=hoop.R, g=hoop.g)

    @classmethod
    def from_sphere(cls, params: SphereParams) -> HoopPendulum:
        """
        Reduce the 3-D robot to its hoop-pendulum (exact in straight rolling).

        Parameters
        ----------
        params : SphereParams
            3-D robot; uses ``params.hoop()``: ``J_c = (2/3) m R^2 + (m + m_p) R^2``,
            ``J_p = J_t + m_p l_c^2``, ``l = l_c`` (THESIS_NOTES Sec. 2).

        Returns
        -------
        HoopPendulum
            The reduced system; its physical input is ``tau1`` when rolling along the shell's
            x axis.

        """
        return cls.from_hoop(params.hoop())

    @property
    def base_limit(self) -> float:
        return math.inf


@dataclass(frozen=True)
class PlanarBallbot(_RollingPendulum):
    """
    Planar ballbot: a body balancing above a ball, the hoop-pendulum with ``l -> -l``.

    ``phi`` is the ball rolling angle [rad] (displacement ``R phi``), ``theta`` the absolute
    body tilt from the upward vertical [rad], the physical input the motor torque between body
    and ball [N m]. ``a = m_p g l / (J_c + m_p R l) > 0``; admissible ``|theta| < pi/2``.
    Default values are ours (the thesis's Chapter 3 values are unknown).
    """

    ball_mass: float = param(2.0, unit='kg', low=1e-6, high=1e6, description='Ball mass.')
    ball_radius: float = param(0.1, unit='m', low=1e-6, high=100.0, description='Ball radius.')
    ball_inertia: float = param(0.008, unit='kg m^2', low=0.0, high=1e6,
                                description='Ball central inertia (solid ball: 2/5 m R^2).')
    body_mass: float = param(5.0, unit='kg', low=1e-6, high=1e6, description='Body mass.')
    body_com: float = param(0.3, unit='m', low=1e-6, high=100.0,
                            description='Body COM height above the ball centre.')
    body_inertia: float = param(0.6, unit='kg m^2', low=1e-12, high=1e6,
                                description='Body inertia about the ball centre (pivot).')
    gravity: float = param(9.81, unit='m/s^2', low=1e-6, high=100.0,
                           description='Gravitational acceleration.')

    name = 'planar ballbot'
    fibre_unit = 'rad'
    input_unit = 'N m'

    def __post_init__(self) -> None:
        check_fields(self)
        J_c = self.ball_inertia + (self.ball_mass + self.body_mass) * self.ball_radius ** 2
        self._setup(J_c, self.body_inertia, self.body_mass, -self.body_com, self.ball_radius,
                    self.gravity)

    @property
    def base_limit(self) -> float:
        return 0.5 * math.pi


@dataclass(frozen=True)
class CartPole(BaseFibreSystem):
    """
    Cart-pole with the pole hanging: cart position ``phi = x`` [m] is the fibre.

    ``theta`` is the pole angle from the downward vertical [rad]; the physical input is the
    horizontal force on the cart [N]. Equations (pole COM at ``x + l sin(theta)``,
    ``-l cos(theta)``)::

        (M + m) x_dd + m l cos(th) th_dd - m l sin(th) th_d^2 = f
        m l cos(th) x_dd + J_p th_dd + m g l sin(th) = 0

    so ``x_dd = -(J_p u + m g l sin(theta)) / (m l cos(theta))``, singular at
    ``|theta| = pi/2``; ``a = -g``, ``b = -J_p / (m l)``. Defaults are ours.
    """

    cart_mass: float = param(1.0, unit='kg', low=1e-6, high=1e6, description='Cart mass M.')
    pole_mass: float = param(0.2, unit='kg', low=1e-6, high=1e6, description='Pole mass m.')
    pole_com: float = param(0.3, unit='m', low=1e-6, high=100.0,
                            description='Pole COM distance l from the pivot.')
    pole_inertia: float = param(0.024, unit='kg m^2', low=1e-12, high=1e6,
                                description='Pole inertia about the pivot (uniform rod of '
                                            'length 2 l: m (2 l)^2 / 3).')
    gravity: float = param(9.81, unit='m/s^2', low=1e-6, high=100.0,
                           description='Gravitational acceleration.')

    name = 'cart-pole'
    fibre_unit = 'm'
    input_unit = 'N'

    def __post_init__(self) -> None:
        check_fields(self)
        ml = self.pole_mass * self.pole_com
        if self.pole_inertia < ml * self.pole_com * (1.0 - 1e-12):
            raise ParameterError(f'CartPole.pole_inertia = {self.pole_inertia:.6g} kg m^2 is '
                                 f'below m l^2 = {ml * self.pole_com:.6g} kg m^2')

    def fibre_terms(self, theta: ArrayLike,
                    theta_dot: ArrayLike) -> tuple[FloatArray, FloatArray]:
        th = np.asarray(theta, dtype=float)
        thd = np.asarray(theta_dot, dtype=float)
        ml_c = self.pole_mass * self.pole_com * np.cos(th)
        f0 = -self.pole_mass * self.gravity * self.pole_com * np.sin(th) / ml_c
        f1 = -self.pole_inertia / ml_c
        return f0 + 0.0 * thd, f1 + 0.0 * thd

    def fibre_jet(self, theta: ArrayLike, theta_dot: ArrayLike, u: ArrayLike
                  ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        th = np.asarray(theta, dtype=float)
        uu = np.asarray(u, dtype=float)
        c, s = np.cos(th), np.sin(th)
        inv_c = 1.0 / c
        r = self.pole_inertia / (self.pole_mass * self.pole_com)
        gain = -r * inv_c
        F = gain * uu - self.gravity * s * inv_c
        F_th = -(self.gravity + r * uu * s) * inv_c * inv_c
        return F, F_th, 0.0 * F, gain

    def _kernel_spec(self) -> tuple[int, FloatArray] | None:
        if type(self).fibre_jet is not CartPole.fibre_jet:
            return None
        return _kernels.KIND_CART, np.array([
            self.pole_inertia / (self.pole_mass * self.pole_com), self.gravity])

    @property
    def a(self) -> float:
        return -self.gravity

    @property
    def b(self) -> float:
        return -self.pole_inertia / (self.pole_mass * self.pole_com)

    @property
    def base_limit(self) -> float:
        return 0.5 * math.pi

    @property
    def speed_scale(self) -> float:
        return 1.0

    def physical_input(self, theta: ArrayLike, theta_dot: ArrayLike,
                       u: ArrayLike) -> FloatArray:
        th = np.asarray(theta, dtype=float)
        thd = np.asarray(theta_dot, dtype=float)
        uu = np.asarray(u, dtype=float)
        x_dd = self.fibre_acceleration(th, thd, uu)
        ml = self.pole_mass * self.pole_com
        return ((self.cart_mass + self.pole_mass) * x_dd + ml * np.cos(th) * uu
                - ml * np.sin(th) * thd * thd)

    def full_dynamics(self, state: ArrayLike, physical_input: ArrayLike) -> FloatArray:
        x = _state(state)
        th, thd, xd = x[0], x[2], x[3]
        f = np.asarray(physical_input, dtype=float)
        ml = self.pole_mass * self.pole_com
        c, s = np.cos(th), np.sin(th)
        m11 = self.cart_mass + self.pole_mass
        m12 = ml * c
        m22 = self.pole_inertia
        r1 = f + ml * s * thd * thd
        r2 = -ml * self.gravity * s
        det = m11 * m22 - m12 * m12
        x_dd = (r1 * m22 - m12 * r2) / det
        th_dd = (m11 * r2 - m12 * r1) / det
        return np.array([thd, xd, th_dd, x_dd + 0.0 * th_dd])

    def energy(self, state: ArrayLike) -> FloatArray:
        x = _state(state)
        th, thd, xd = x[0], x[2], x[3]
        ml = self.pole_mass * self.pole_com
        return (0.5 * (self.cart_mass + self.pole_mass) * xd ** 2 + ml * np.cos(th) * xd * thd
                + 0.5 * self.pole_inertia * thd ** 2 - ml * self.gravity * np.cos(th))

    def input_power(self, state: ArrayLike, physical_input: ArrayLike) -> FloatArray:
        x = _state(state)
        return np.asarray(physical_input, dtype=float) * x[3]
