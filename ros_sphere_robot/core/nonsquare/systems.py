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
Plants of the non-square examples (thesis Ch. 4): fewer inputs than states.

Conventions
-----------
A plant is control-affine, ``x_dot = f(x) + G(x) (u + d(t))`` with ``x`` in R^n (shape
``(n,)``), ``u`` in R^m (shape ``(m,)``), ``m < n``; ``d(t)`` is an input disturbance (matched:
it enters through the inputs). The goal is the origin. :class:`ControlAffineSystem` is the
protocol (``n_states``, ``n_inputs``, ``drift(x) = f(x)``, ``input_matrix(x) = G(x)``, shape
``(n, m)``); :class:`LinearisableSystem` adds ``linearisation() -> (A, B)`` at the goal.
State components listed in a plant's optional ``angle_indices`` are angles, wrapped to
``[-pi, pi)`` by :func:`~ros_sphere_robot.core.nonsquare.simulation.simulate`. Units are SI and
given per plant.

The three examples are ours (the thesis's are unknown): :class:`DoubleIntegrator` (linear),
:class:`InvertedCartPole` (nonlinear, underactuated; distinct from
:class:`ros_sphere_robot.core.reduced.CartPole`, whose pole hangs) and :class:`Unicycle`
(nonholonomic).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['ControlAffineSystem', 'LinearisableSystem', 'DoubleIntegrator', 'InvertedCartPole',
           'Unicycle']

Array = NDArray[np.float64]


class ControlAffineSystem(Protocol):
    """A plant x_dot = f(x) + G(x) (u + d) with ``n_states`` states and ``n_inputs`` inputs."""

    @property
    def n_states(self) -> int:
        """Return the state dimension n."""
        ...

    @property
    def n_inputs(self) -> int:
        """Return the input dimension m."""
        ...

    def drift(self, x: Array) -> Array:
        """Return f(x), shape (n,)."""
        ...

    def input_matrix(self, x: Array) -> Array:
        """Return G(x), shape (n, m)."""
        ...


class LinearisableSystem(ControlAffineSystem, Protocol):
    """A control-affine plant that also gives its linearisation at the goal (the origin)."""

    def linearisation(self) -> tuple[Array, Array]:
        """Return (A, B) = (df/dx, G) at x = 0."""
        ...


@dataclass(frozen=True)
class DoubleIntegrator:
    """
    Double integrator x1_dot = x2, x2_dot = u (+ d): state (position [m], velocity [m/s]).

    The linear non-square example (n = 2, m = 1); input in m/s^2.
    """

    @property
    def n_states(self) -> int:
        """Return 2."""
        return 2

    @property
    def n_inputs(self) -> int:
        """Return 1."""
        return 1

    def drift(self, x: Array) -> Array:
        """Return f(x) = (x2, 0)."""
        return np.array([x[1], 0.0])

    def input_matrix(self, x: Array) -> Array:
        """Return G = (0, 1)^T."""
        return np.array([[0.0], [1.0]])

    def linearisation(self) -> tuple[Array, Array]:
        """Return (A, B) (exact)."""
        return np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])


@dataclass(frozen=True)
class InvertedCartPole:
    """
    Inverted pendulum on a cart (point-mass bob, massless rod, no friction), balanced upright.

    The nonlinear underactuated example (n = 4, m = 1), chosen because it is the standard
    underactuated benchmark (e.g. Astrom and Furuta 2000; Tedrake, *Underactuated Robotics*,
    ch. 3) with a clear reference model, it is also the thesis's Ch. 3 example, and its
    state-dependent G(x) makes the problem genuinely nonlinear. State
    (cart position p [m], pole angle from upright theta [rad] (positive tips towards +p),
    p_dot [m/s], theta_dot [rad/s]); input: horizontal force on the cart [N]. From the
    Lagrangian::

        p_ddot     = (F + m sin(theta) (l theta_dot^2 - g cos(theta))) / (M + m sin^2(theta))
        theta_ddot = (g sin(theta) - cos(theta) p_ddot) / l

    Masses and length are ours (the cart-pole benchmark values of Barto et al. 1983). Not
    :class:`ros_sphere_robot.core.reduced.CartPole` (pole hanging, with inertia; a reduced
    system of the geometric-phase planner).
    """

    cart_mass: float = param(1.0, unit='kg', low=1e-3, high=1e3, description='Cart mass M.')
    pole_mass: float = param(0.1, unit='kg', low=1e-3, high=1e3,
                             description='Bob mass m at the end of the massless rod.')
    pole_length: float = param(0.5, unit='m', low=1e-3, high=100.0,
                               description='Rod length l (pivot to bob).')
    gravity: float = param(9.81, unit='m/s^2', low=0.0, high=100.0,
                           description='Gravitational acceleration g.')

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def n_states(self) -> int:
        """Return 4."""
        return 4

    @property
    def n_inputs(self) -> int:
        """Return 1."""
        return 1

    def drift(self, x: Array) -> Array:
        """Return f(x) (F = 0), shape (4,)."""
        mc, m, ell, g = self.cart_mass, self.pole_mass, self.pole_length, self.gravity
        s, c = math.sin(x[1]), math.cos(x[1])
        p_ddot = m * s * (ell * x[3] ** 2 - g * c) / (mc + m * s * s)
        return np.array([x[2], x[3], p_ddot, (g * s - c * p_ddot) / ell])

    def input_matrix(self, x: Array) -> Array:
        """Return G(x), shape (4, 1)."""
        s, c = math.sin(x[1]), math.cos(x[1])
        b = 1.0 / (self.cart_mass + self.pole_mass * s * s)
        return np.array([[0.0], [0.0], [b], [-c * b / self.pole_length]])

    def linearisation(self) -> tuple[Array, Array]:
        """Return (A, B) of the linearisation about the upright equilibrium."""
        mc, m, ell, g = self.cart_mass, self.pole_mass, self.pole_length, self.gravity
        A = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                      [0.0, -m * g / mc, 0.0, 0.0], [0.0, (mc + m) * g / (mc * ell), 0.0, 0.0]])
        B = np.array([[0.0], [0.0], [1.0 / mc], [-1.0 / (mc * ell)]])
        return A, B


@dataclass(frozen=True)
class Unicycle:
    """
    Unicycle x_dot = u cos(phi), y_dot = u sin(phi), phi_dot = omega (n = 3, m = 2).

    State (x [m], y [m], heading phi [rad]); inputs (forward speed u [m/s], turn rate omega
    [rad/s]); the disturbance adds to the inputs (wheel slip, radius errors). Goal: the origin
    with heading 0. Its linearisation at the goal is not controllable (the lateral direction),
    and no smooth static feedback stabilises it (Brockett 1983). The heading is wrapped to
    [-pi, pi) by :func:`simulate` (``angle_indices``).
    """

    angle_indices: ClassVar[tuple[int, ...]] = (2,)

    @property
    def n_states(self) -> int:
        """Return 3."""
        return 3

    @property
    def n_inputs(self) -> int:
        """Return 2."""
        return 2

    def drift(self, x: Array) -> Array:
        """Return f = 0."""
        return np.zeros(3)

    def input_matrix(self, x: Array) -> Array:
        """Return G(x), shape (3, 2)."""
        c, s = math.cos(x[2]), math.sin(x[2])
        return np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])
