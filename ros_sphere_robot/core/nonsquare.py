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
FAT control of non-square systems (thesis Ch. 4): fewer inputs than states.

Plant (control-affine, point stabilisation at the origin)::

    x_dot = f(x) + G(x) (u + d(t)),    x in R^n,  u in R^m,  m < n,

with d(t) an unknown time-varying input disturbance (matched). What the thesis states
(Sec. 1.2.3, THESIS_NOTES Sec. 7): an auxiliary input v of the state's dimension turns the
plant into a square system plus its deviation from the original, the deviation is treated as an
uncertainty and approximated by basis functions with adaptive weights (FAT), the update law is
Lyapunov-based, and Sec. 4.2.3 selects weight matrices. Its exact law, weight-matrix rule and
nonlinear example are unknown; the design below is ours and is stated as such.

Control law (``mode='matched'``, the default; sound)
----------------------------------------------------
The auxiliary input v = -Lambda x (n-dimensional) defines the square target system x_dot = v.
The non-square plant realises it through the weight matrix M (m x n), u_0 = M v = -K x with
K = M Lambda; the deviation of the real closed loop from the square one,
f(x) + G u_0 - v, is known here and is kept in the nominal model, so only the unknown d(t) is
approximated: d = W^T z(t) + eps. Then::

    u     = M v - W_hat^T z(t)             (linear nominal; for the unicycle u_0 is Aicardi's law)
    W_hat_dot = Gamma z(t) (L_G V(x))^T    (with sigma-modification and projection, core.fat)

where L_G V = G(x)^T grad V(x) is the derivative of the nominal Lyapunov function V along the
input vector fields. For the linear nominal V = 1/2 x^T P x, so L_G V = G^T P x. With
W_tilde = W - W_hat and V_a = V + 1/2 tr(W_tilde^T Gamma^-1 W_tilde), the update law cancels
the cross term L_G V W_tilde^T z and V_a_dot = V_dot_nominal + L_G V eps <= 0 for eps = 0:
asymptotic stability of the linearisation (local for the nonlinear plant), bounded weights.

Thesis-literal variant (``mode='auxiliary'``)
--------------------------------------------
The square system x_dot = v + delta with v = -Lambda x - W_hat^T z(t) and the whole deviation
delta = f + G u + G d - v approximated as W^T z(t), u = M v, W_hat_dot = Gamma z (P_a x)^T with
P_a from (-Lambda)^T P_a + P_a (-Lambda) = -Q_l. Since delta depends on x and on W_hat itself
the Lyapunov argument is only formal; whether it works depends on M (THESIS_NOTES Sec. 7:
A - G M Lambda must be Hurwitz; for the double integrator M = [1 2] converges, M = B^T does
not). It is provided for comparison, linear nominal only.

Weight-matrix selection rule (ours)
-----------------------------------
:func:`design_weight_matrices`: K from continuous-time LQR on the linearisation (A, B) at the
goal (Q = q I, R = r I unless given), Lambda = lambda I (the square system's convergence rate),
M = K Lambda^-1, so A - G M Lambda = A - B K is Hurwitz by construction (checked). P solves the
Lyapunov equation (A - B K)^T P + P (A - B K) = -q_l I rather than taking the Riccati solution:
it makes the adaptation signal G^T P x independent of the LQR weights (any stabilising K works,
e.g. pole placement via ``gain=``) and scales with q_l only.

Unicycle
--------
Brockett's condition rules out smooth static state feedback for the unicycle's point
stabilisation, so :class:`PolarNominal` uses the discontinuous polar-coordinate change of
Aicardi, Casalino, Bicchi and Balestrino (1995): distance e, goal-vector angle theta,
heading error alpha = theta - phi, with u = gamma cos(alpha) e,
omega = k alpha + gamma cos(alpha) sin(alpha) / alpha (alpha + h theta) and
V = 1/2 (lambda e^2 + alpha^2 + h theta^2), V_dot = -lambda gamma cos^2(alpha) e^2 - k alpha^2.
Two additions of ours, needed in simulation: near e = 0 theta is ill-defined, so inside
``dock_radius`` the law docks (longitudinal error and heading, V = 1/2 (lambda e^2 + phi^2))
until the robot leaves ``undock_radius`` (hysteresis); and by default FAT adapts only while
docking, because the polar gradient has 1/e terms and a discontinuous theta and adapting there
made the weights wander. The disturbance acts on the inputs (u + d_v, omega + d_omega).

Simulation
----------
:func:`simulate` integrates the plant with a fixed-step classical RK4 at the controller rate,
the control held over each step (zero-order hold) and d(t) evaluated inside the stages, like a
sampled controller on a continuous plant (and like ``core/simulation.py``'s fixed-step mode).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Callable, cast, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, SimulationError
from ros_sphere_robot.core.fat import FatEstimator, FatParams
from ros_sphere_robot.core.kinematics import wrap_angle
from ros_sphere_robot.core.parameters import check_fields, param
import scipy.linalg

__all__ = ['ControlAffineSystem', 'LinearisableSystem', 'DoubleIntegrator', 'CartPole',
           'Unicycle', 'NonSquareParams', 'WeightMatrices', 'design_weight_matrices',
           'NominalLaw', 'LinearNominal', 'PolarGains', 'PolarNominal', 'polar_coordinates',
           'NonSquareDiagnostics', 'FatNonSquareController', 'SimulationResult', 'simulate',
           'convergence_time', 'residual_error', 'Scenario', 'scenarios']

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
class CartPole:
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

    Masses and length are ours (the cart-pole benchmark values of Barto et al. 1983).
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


@dataclass(frozen=True)
class NonSquareParams:
    """
    Parameters of :class:`FatNonSquareController` and the weight-matrix design (ours).

    The design weights are scalars times identity; :func:`design_weight_matrices` also accepts
    full matrices.
    """

    mode: str = param('matched', unit='', choices=('matched', 'auxiliary'), read_only=True,
                      description='matched: estimate the input disturbance (sound); '
                                  'auxiliary: thesis-literal n-dimensional deviation estimate.')
    aux_rate: float = param(1.0, unit='1/s', low=1e-3, high=1e3,
                            description='Rate lambda of the auxiliary square system '
                                        'x_dot = v = -lambda x (Lambda = lambda I).')
    state_weight: float = param(1.0, unit='', low=1e-9, high=1e9,
                                description='LQR state weight q (Q = q I).')
    input_weight: float = param(1.0, unit='', low=1e-9, high=1e9,
                                description='LQR input weight r (R = r I).')
    lyapunov_weight: float = param(1.0, unit='', low=1e-9, high=1e9,
                                   description='q_l of the Lyapunov equation '
                                               'A_cl^T P + P A_cl = -q_l I.')
    fat: FatParams = field(default_factory=FatParams)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class WeightMatrices:
    """
    Weight matrices of the linear nominal law (see the module docstring).

    Attributes
    ----------
    K : ndarray, shape (m, n)
        State feedback u_0 = -K x.
    M : ndarray, shape (m, n)
        Weight matrix mapping the auxiliary input to the plant input, u_0 = M v.
    Lambda : ndarray, shape (n, n)
        Auxiliary square system x_dot = v = -Lambda x.
    P : ndarray, shape (n, n)
        Solution of (A - B K)^T P + P (A - B K) = -q_l I (matched adaptation).
    P_aux : ndarray, shape (n, n)
        Solution of (-Lambda)^T P + P (-Lambda) = -q_l I (auxiliary adaptation).
    poles : ndarray, shape (n,), complex
        Eigenvalues of A - G M Lambda.

    """

    K: Array
    M: Array
    Lambda: Array
    P: Array
    P_aux: Array
    poles: NDArray[np.complex128]


def design_weight_matrices(A: ArrayLike, B: ArrayLike, params: NonSquareParams | None = None,
                           *, Q: ArrayLike | None = None, R: ArrayLike | None = None,
                           gain: ArrayLike | None = None) -> WeightMatrices:
    """
    Select K, M, Lambda and P from the linearisation (A, B) (our rule, module docstring).

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix of the linearisation at the goal.
    B : array_like, shape (n, m)
        Input matrix G(0).
    params : NonSquareParams, optional
        Scalar weights q, r, lambda, q_l (defaults if omitted).
    Q, R : array_like, optional
        Full LQR weights (n, n) and (m, m), overriding ``q I`` and ``r I``.
    gain : array_like, shape (m, n), optional
        A stabilising gain K to use instead of LQR (e.g. from pole placement).

    Returns
    -------
    WeightMatrices
        The design.

    Raises
    ------
    ParameterError
        Inconsistent shapes, (A, B) not stabilisable, or A - B K not Hurwitz.

    """
    p = params if params is not None else NonSquareParams()
    A_ = np.asarray(A, dtype=float)
    B_ = np.asarray(B, dtype=float)
    if A_.ndim != 2 or A_.shape[0] != A_.shape[1] or B_.ndim != 2 or B_.shape[0] != A_.shape[0]:
        raise ParameterError(f'A must be (n, n) and B (n, m), got {A_.shape} and {B_.shape}')
    n, m = B_.shape
    if gain is None:
        Q_ = p.state_weight * np.eye(n) if Q is None else np.asarray(Q, dtype=float)
        R_ = p.input_weight * np.eye(m) if R is None else np.asarray(R, dtype=float)
        if Q_.shape != (n, n) or R_.shape != (m, m):
            raise ParameterError(f'Q must be ({n}, {n}) and R ({m}, {m}), '
                                 f'got {Q_.shape} and {R_.shape}')
        try:
            S = scipy.linalg.solve_continuous_are(A_, B_, Q_, R_)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ParameterError(f'LQR design failed (is (A, B) stabilisable?): {exc}') from exc
        K = np.linalg.solve(R_, B_.T @ S)
    else:
        K = np.asarray(gain, dtype=float)
        if K.shape != (m, n):
            raise ParameterError(f'gain must have shape ({m}, {n}), got {K.shape}')
    lam = p.aux_rate
    Lambda = lam * np.eye(n)
    M = K / lam
    A_cl = A_ - B_ @ M @ Lambda
    poles = np.linalg.eigvals(A_cl)
    if not np.all(poles.real < 0.0):
        raise ParameterError(f'A - G M Lambda is not Hurwitz (poles {np.round(poles, 4)}); '
                             f'choose M so that it is')
    q_l = p.lyapunov_weight
    P = scipy.linalg.solve_continuous_lyapunov(A_cl.T, -q_l * np.eye(n))
    P = 0.5 * (P + P.T)
    P_aux = q_l / (2.0 * lam) * np.eye(n)
    return WeightMatrices(K=K, M=M, Lambda=Lambda, P=P, P_aux=P_aux, poles=poles)


class NominalLaw(Protocol):
    """A nominal stabilising law u_0(x) with a Lyapunov function V(x) of its closed loop."""

    def reset(self) -> None:
        """Forget any internal mode."""
        ...

    def update_mode(self, x: Array) -> None:
        """Update any discrete mode from the state (called once per step, before the rest)."""
        ...

    def control(self, x: Array) -> Array:
        """Return u_0(x), shape (m,)."""
        ...

    def lyapunov(self, x: Array) -> float:
        """Return V(x)."""
        ...

    def gradient(self, x: Array) -> Array:
        """
        Return the gradient of V the adaptation uses, shape (n,).

        Normally grad V(x); a law may regularise it or return zeros where it does not adapt.
        """
        ...


class LinearNominal:
    """
    Linear nominal law u_0 = M v, v = -Lambda x (so u_0 = -K x), V = 1/2 x^T P x.

    Parameters
    ----------
    weights : WeightMatrices
        From :func:`design_weight_matrices`.

    """

    def __init__(self, weights: WeightMatrices) -> None:
        self.weights = weights

    def reset(self) -> None:
        """Do nothing (no internal mode)."""

    def update_mode(self, x: Array) -> None:
        """Do nothing (no internal mode)."""

    def auxiliary_input(self, x: Array) -> Array:
        """Return the auxiliary input v = -Lambda x, shape (n,)."""
        return -self.weights.Lambda @ x

    def control(self, x: Array) -> Array:
        """Return u_0 = M v, shape (m,)."""
        return self.weights.M @ self.auxiliary_input(x)

    def lyapunov(self, x: Array) -> float:
        """Return V = 1/2 x^T P x."""
        return 0.5 * float(x @ self.weights.P @ x)

    def gradient(self, x: Array) -> Array:
        """Return grad V = P x."""
        return self.weights.P @ x


@dataclass(frozen=True)
class PolarGains:
    """Gains of Aicardi et al.'s (1995) unicycle law, its Lyapunov function and docking (ours)."""

    gamma: float = param(1.0, unit='1/s', low=1e-6, high=1e3,
                         description='Distance gain gamma: u = gamma cos(alpha) e.')
    k: float = param(3.0, unit='1/s', low=1e-6, high=1e3,
                     description='Heading-error gain k.')
    h: float = param(2.0, unit='', low=1e-6, high=1e3,
                     description='Weight h of the goal-vector angle theta.')
    distance_weight: float = param(3.0, unit='1/m^2', low=1e-6, high=1e6,
                                   description='lambda in V = 1/2 (lambda e^2 + alpha^2 + '
                                               'h theta^2); only the adaptation uses it.')
    regularisation: float = param(0.05, unit='m', low=0.0, high=10.0,
                                  description='e_r: 1/e in grad V is replaced by '
                                              'e / (e^2 + e_r^2) (bounded adaptation near the '
                                              'goal).')
    dock_radius: float = param(0.03, unit='m', low=0.0, high=10.0,
                               description='Entering this distance switches to docking '
                                           '(longitudinal and heading regulation), since the '
                                           'goal-vector angle is ill-defined near e = 0 '
                                           '(0: never).')
    undock_radius: float = param(0.1, unit='m', low=0.0, high=10.0,
                                 description='Leaving this distance switches back to the polar '
                                             'law (hysteresis; must be >= dock_radius).')
    adapt_outside_dock: bool = param(False, unit='-',
                                     description='Adapt also under the polar law (true) or '
                                                 'only while docking (false: the polar '
                                                 'gradient has 1/e terms and a discontinuous '
                                                 'theta, and transients excite the weights).')

    def __post_init__(self) -> None:
        check_fields(self)
        if self.undock_radius < self.dock_radius:
            raise ParameterError(f'PolarGains.undock_radius = {self.undock_radius} m must be '
                                 f'>= dock_radius = {self.dock_radius} m')


def polar_coordinates(x: ArrayLike) -> tuple[float, float, float]:
    """
    Return Aicardi's (e, alpha, theta) of a unicycle state (x, y, phi), goal at the origin.

    e = |(x, y)| [m]; theta = atan2(-y, -x), direction of the vector from the robot to the goal
    [rad]; alpha = theta - phi wrapped to [-pi, pi) [rad]. At e = 0, theta = 0 and
    alpha = -phi (wrapped).
    """
    arr = np.asarray(x, dtype=float)
    e = math.hypot(arr[0], arr[1])
    theta = math.atan2(-arr[1], -arr[0]) if e > 0.0 else 0.0
    return e, wrap_angle(theta - arr[2]), theta


class PolarNominal:
    """
    Aicardi et al. (1995) unicycle point stabiliser in polar coordinates, with docking.

    In (e, alpha, theta): e_dot = -u cos(alpha), alpha_dot = u sin(alpha) / e - omega,
    theta_dot = u sin(alpha) / e. The law u = gamma cos(alpha) e,
    omega = k alpha + gamma cos(alpha) sinc(alpha) (alpha + h theta) gives
    V_dot = -lambda gamma cos^2(alpha) e^2 - k alpha^2 <= 0 for
    V = 1/2 (lambda e^2 + alpha^2 + h theta^2), and (e, alpha, theta) -> 0 from any e > 0.

    Docking (ours; inside ``dock_radius`` until the robot leaves ``undock_radius``):
    u = -gamma p with p = x cos(phi) + y sin(phi) the longitudinal error and
    omega = -(k + gamma) phi, which continues the polar law's heading gain at theta = 0, and
    V = 1/2 (lambda e^2 + phi^2) gives V_dot = -lambda gamma p^2 - (k + gamma) phi^2 <= 0; the
    lateral error (below ``dock_radius``) is left as it is. The mode is a discrete state
    updated by :meth:`update_mode` and cleared by :meth:`reset`.

    Parameters
    ----------
    gains : PolarGains
        gamma, k, h, lambda and the 1/e regularisation of the gradient.

    References
    ----------
    M. Aicardi, G. Casalino, A. Bicchi, A. Balestrino, "Closed loop steering of unicycle-like
    vehicles via Lyapunov techniques", IEEE Robotics & Automation Magazine 2(1), 1995.

    """

    def __init__(self, gains: PolarGains | None = None) -> None:
        self.gains = gains if gains is not None else PolarGains()
        self._docked = False

    def reset(self) -> None:
        """Leave the docking mode."""
        self._docked = False

    def update_mode(self, x: Array) -> None:
        """Switch between the polar law and docking (hysteresis on the distance e)."""
        e = math.hypot(x[0], x[1])
        if self._docked:
            self._docked = e <= self.gains.undock_radius
        else:
            self._docked = e < self.gains.dock_radius

    @property
    def docked(self) -> bool:
        """Return whether the law is in docking mode."""
        return self._docked

    def control(self, x: Array) -> Array:
        """Return (u [m/s], omega [rad/s])."""
        g = self.gains
        if self._docked:
            phi = wrap_angle(x[2])
            longitudinal = x[0] * math.cos(phi) + x[1] * math.sin(phi)
            return np.array([-g.gamma * longitudinal, -(g.k + g.gamma) * phi])
        e, alpha, theta = polar_coordinates(x)
        ca = math.cos(alpha)
        sinc = math.sin(alpha) / alpha if alpha != 0.0 else 1.0
        return np.array([g.gamma * ca * e,
                         g.k * alpha + g.gamma * ca * sinc * (alpha + g.h * theta)])

    def lyapunov(self, x: Array) -> float:
        """Return V = 1/2 (lambda e^2 + alpha^2 + h theta^2); docking: 1/2 (lambda e^2 + phi^2)."""
        g = self.gains
        if self._docked:
            return 0.5 * (g.distance_weight * (x[0] ** 2 + x[1] ** 2) + wrap_angle(x[2]) ** 2)
        e, alpha, theta = polar_coordinates(x)
        return 0.5 * (g.distance_weight * e * e + alpha * alpha + g.h * theta * theta)

    def gradient(self, x: Array) -> Array:
        """
        Return the gradient the adaptation uses, in (x, y, phi) coordinates.

        Docking: grad of 1/2 (lambda e^2 + phi^2). Polar law: zero unless
        ``adapt_outside_dock``, then grad V with 1/e regularised (see :class:`PolarGains`).
        """
        g = self.gains
        if self._docked:
            return np.array([g.distance_weight * x[0], g.distance_weight * x[1], wrap_angle(x[2])])
        if not g.adapt_outside_dock:
            return np.zeros(3)
        e, alpha, theta = polar_coordinates(x)
        if e == 0.0:
            return np.array([0.0, 0.0, -alpha])
        inv_e = e / (e * e + g.regularisation ** 2)
        ex, ey = x[0] / e, x[1] / e          # grad e
        tx, ty = -ey * inv_e, ex * inv_e     # grad theta = (-y, x) / e^2
        c_theta = alpha + g.h * theta         # alpha and theta both move with theta
        return np.array([g.distance_weight * e * ex + c_theta * tx,
                         g.distance_weight * e * ey + c_theta * ty, -alpha])


@dataclass(frozen=True)
class NonSquareDiagnostics:
    """
    What one control step computed.

    Attributes
    ----------
    u_nominal : ndarray, shape (m,)
        Nominal input u_0(x) (for the linear law M v).
    estimate : ndarray, shape (m,) or (n,)
        W_hat^T z(t): the input-disturbance estimate (matched) or the deviation estimate
        (auxiliary).
    adaptation_error : ndarray, shape (m,) or (n,)
        Error fed to the update law, L_G V = G^T grad V (matched) or P_a x (auxiliary).
    weight_norm : float
        ||W_hat||_F after the update.
    lyapunov : float
        Nominal V(x).

    """

    u_nominal: Array
    estimate: Array
    adaptation_error: Array
    weight_norm: float
    lyapunov: float


class FatNonSquareController:
    """
    FAT adaptive point stabiliser for a non-square control-affine plant (module docstring).

    Parameters
    ----------
    system : ControlAffineSystem
        The plant model (f, G) used for the adaptation signal.
    nominal : NominalLaw
        Nominal law with its Lyapunov function; :class:`LinearNominal` for ``mode='auxiliary'``.
    params : NonSquareParams
        Mode and FAT parameters (``params.fat``; ``enabled=False`` gives the non-adaptive law).

    Raises
    ------
    ParameterError
        ``mode='auxiliary'`` with a non-linear nominal law.

    """

    def __init__(self, system: ControlAffineSystem, nominal: NominalLaw,
                 params: NonSquareParams | None = None) -> None:
        self.params = params if params is not None else NonSquareParams()
        self.system = system
        self.nominal = nominal
        if self.params.mode == 'auxiliary':
            if not isinstance(nominal, LinearNominal):
                raise ParameterError('mode auxiliary needs a LinearNominal law (M, Lambda)')
            outputs = system.n_states
        else:
            outputs = system.n_inputs
        self.estimator = FatEstimator(self.params.fat, outputs)

    @classmethod
    def linear(cls, system: LinearisableSystem, params: NonSquareParams | None = None,
               *, Q: ArrayLike | None = None, R: ArrayLike | None = None,
               gain: ArrayLike | None = None) -> FatNonSquareController:
        """
        Build the controller with the linear nominal law designed on ``system.linearisation()``.

        Parameters
        ----------
        system : LinearisableSystem
            Any plant with ``linearisation() -> (A, B)`` (e.g. DoubleIntegrator, CartPole).
        params : NonSquareParams, optional
            Parameters (defaults if omitted).
        Q, R, gain : array_like, optional
            Passed to :func:`design_weight_matrices`.

        Returns
        -------
        FatNonSquareController
            The controller.

        """
        p = params if params is not None else NonSquareParams()
        A, B = system.linearisation()
        weights = design_weight_matrices(A, B, p, Q=Q, R=R, gain=gain)
        return cls(system, LinearNominal(weights), p)

    def reset(self) -> None:
        """Reset the adaptive weights to zero and the nominal law's mode."""
        self.estimator.reset()
        self.nominal.reset()

    def update(self, t: float, dt: float, x: ArrayLike) -> tuple[Array, NonSquareDiagnostics]:
        """
        Compute the input for the state ``x`` at time ``t`` and advance the weights to t + dt.

        Parameters
        ----------
        t : float
            Time [s].
        dt : float
            Control period [s], >= 0 (the weights are integrated over it).
        x : array_like, shape (n,)
            Measured state.

        Returns
        -------
        u : ndarray, shape (m,)
            Plant input, held until the next call.
        diagnostics : NonSquareDiagnostics
            Nominal input, estimate, adaptation error, weight norm, V.

        Raises
        ------
        InvalidInputError
            Wrong shape or non-finite ``x``, ``t`` or ``dt``.

        """
        xs = np.asarray(x, dtype=float)
        n = self.system.n_states
        if xs.shape != (n,):
            raise InvalidInputError(f'x must have shape ({n},), got {xs.shape}')
        if not (np.isfinite(xs).all() and math.isfinite(t) and math.isfinite(dt)):
            raise InvalidInputError(f'x, t and dt must be finite, got x={xs}, t={t}, dt={dt}')
        estimate = self.estimator.estimate(t)
        self.nominal.update_mode(xs)
        if self.params.mode == 'auxiliary':
            lin = cast(LinearNominal, self.nominal)  # checked in __init__
            v0 = lin.auxiliary_input(xs)
            u_nominal = lin.weights.M @ v0
            u = lin.weights.M @ (v0 - estimate)
            error = lin.weights.P_aux @ xs
        else:
            u_nominal = self.nominal.control(xs)
            u = u_nominal - estimate
            error = self.system.input_matrix(xs).T @ self.nominal.gradient(xs)
        self.estimator.update(t, dt, error)
        diag = NonSquareDiagnostics(u_nominal=u_nominal, estimate=estimate,
                                    adaptation_error=error,
                                    weight_norm=self.estimator.weight_norm,
                                    lyapunov=self.nominal.lyapunov(xs))
        return u, diag


@dataclass(frozen=True)
class SimulationResult:
    """
    A closed-loop run sampled at the controller rate.

    Attributes
    ----------
    t : ndarray, shape (N + 1,)
        Times [s].
    x : ndarray, shape (N + 1, n)
        States.
    u : ndarray, shape (N, m)
        Inputs held over [t_i, t_i+1).
    disturbance : ndarray, shape (N, m)
        d(t_i) (zeros without disturbance).
    estimate : ndarray, shape (N, m) or (N, n)
        W_hat^T z(t_i).
    weight_norm : ndarray, shape (N + 1,)
        ||W_hat||_F (0 at t_0).
    lyapunov : ndarray, shape (N,)
        Nominal V(x_i).

    """

    t: Array
    x: Array
    u: Array
    disturbance: Array
    estimate: Array
    weight_norm: Array
    lyapunov: Array


def simulate(system: ControlAffineSystem, controller: FatNonSquareController, x0: ArrayLike,
             duration_s: float, dt_s: float,
             disturbance: Callable[[float], ArrayLike] | None = None) -> SimulationResult:
    """
    Run the closed loop with fixed-step RK4 at the controller rate (zero-order-hold input).

    State components listed in ``system.angle_indices`` (if present) are wrapped to
    [-pi, pi) after each step.

    Parameters
    ----------
    system : ControlAffineSystem
        The true plant (may differ from the controller's model).
    controller : FatNonSquareController
        Controller; it is not reset here.
    x0 : array_like, shape (n,)
        Initial state.
    duration_s : float
        Simulated time [s] (> 0).
    dt_s : float
        Controller period and integration step [s] (> 0).
    disturbance : callable, optional
        d(t) -> shape (m,), the unknown input disturbance; zero if omitted.

    Returns
    -------
    SimulationResult
        The sampled run.

    Raises
    ------
    InvalidInputError
        Bad ``x0``, ``duration_s`` or ``dt_s``.
    SimulationError
        The state became non-finite.

    """
    n, m = system.n_states, system.n_inputs
    x = np.asarray(x0, dtype=float).copy()
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise InvalidInputError(f'x0 must be a finite array of shape ({n},), got {x0!r}')
    if not (math.isfinite(duration_s) and duration_s > 0 and math.isfinite(dt_s) and dt_s > 0):
        raise InvalidInputError(f'duration_s and dt_s must be positive, got {duration_s}, {dt_s}')
    steps = int(round(duration_s / dt_s))
    angles = tuple(getattr(system, 'angle_indices', ()))
    out_dim = controller.estimator.n_outputs

    def dist(t: float) -> Array:
        if disturbance is None:
            return np.zeros(m)
        return np.asarray(disturbance(t), dtype=float).reshape(m)

    def rhs(t: float, xx: Array, u: Array) -> Array:
        return system.drift(xx) + system.input_matrix(xx) @ (u + dist(t))

    ts = np.arange(steps + 1) * dt_s
    xs = np.empty((steps + 1, n))
    us = np.empty((steps, m))
    ds = np.empty((steps, m))
    est = np.empty((steps, out_dim))
    norms = np.empty(steps + 1)
    vs = np.empty(steps)
    xs[0] = x
    norms[0] = controller.estimator.weight_norm
    h = dt_s
    for i in range(steps):
        t = float(ts[i])
        u, diag = controller.update(t, h, x)
        k1 = rhs(t, x, u)
        k2 = rhs(t + h / 2, x + h / 2 * k1, u)
        k3 = rhs(t + h / 2, x + h / 2 * k2, u)
        k4 = rhs(t + h, x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        for j in angles:
            x[j] = wrap_angle(x[j])
        if not np.all(np.isfinite(x)):
            raise SimulationError(f'state became non-finite at t = {t + h:.3f} s')
        xs[i + 1] = x
        us[i] = u
        ds[i] = dist(t)
        est[i] = diag.estimate
        norms[i + 1] = diag.weight_norm
        vs[i] = diag.lyapunov
    return SimulationResult(t=ts, x=xs, u=us, disturbance=ds, estimate=est, weight_norm=norms,
                            lyapunov=vs)


def residual_error(result: SimulationResult, tail_s: float,
                   columns: slice | None = None) -> float:
    """
    Return the RMS of |x| over the last ``tail_s`` seconds of a run.

    Parameters
    ----------
    result : SimulationResult
        The run.
    tail_s : float
        Length of the final window [s].
    columns : slice, optional
        State components to include (default all).

    Returns
    -------
    float
        sqrt(mean_t |x(t)|^2) over the window.

    """
    sel = result.t >= result.t[-1] - tail_s
    x = result.x[sel] if columns is None else result.x[sel][:, columns]
    return float(math.sqrt(np.mean(np.sum(x * x, axis=1))))


def convergence_time(result: SimulationResult, threshold: float,
                     columns: slice | None = None) -> float:
    """
    Return the first time after which |x| stays below ``threshold`` (inf if never).

    Parameters
    ----------
    result : SimulationResult
        The run.
    threshold : float
        Bound on the Euclidean norm of the (selected) state.
    columns : slice, optional
        State components to include (default all).

    Returns
    -------
    float
        Time [s], or ``inf`` if the final sample is above the threshold.

    """
    x = result.x if columns is None else result.x[:, columns]
    above = np.nonzero(np.linalg.norm(x, axis=1) >= threshold)[0]
    if above.size == 0:
        return float(result.t[0])
    if above[-1] == len(result.t) - 1:
        return math.inf
    return float(result.t[above[-1] + 1])


_W10 = 2.0 * math.pi / 10.0  # fundamental of the 10 s basis window


def _d_double_integrator(t: float) -> Array:
    return np.array([0.4 + 0.3 * math.sin(_W10 * t) + 0.1 * math.sin(1.7 * t)])


def _d_cart_pole(t: float) -> Array:
    return np.array([0.5 + 0.4 * math.sin(_W10 * t) + 0.2 * math.sin(2.3 * t)])


def _d_unicycle(t: float) -> Array:
    return np.array([0.05 + 0.05 * math.sin(_W10 * t),
                     0.1 + 0.1 * math.cos(_W10 * t) + 0.05 * math.sin(1.3 * t)])


@dataclass(frozen=True)
class Scenario:
    """
    One of the three Ch. 4 point-stabilisation examples, with our gains and disturbance.

    Attributes
    ----------
    name : str
        ``double_integrator``, ``cart_pole`` or ``unicycle``.
    system : ControlAffineSystem
        The plant.
    disturbance : callable
        d(t) -> (m,), the unknown input disturbance (a constant, a harmonic of the 10 s basis
        window and one off-basis sinusoid, so FAT cannot represent it exactly).
    initial_states : tuple of tuple of float
        The initial conditions of the demo.
    duration_s, dt_s : float
        Simulated time and controller period [s].
    description : str
        Units of the disturbance and state, for plots.
    factory : callable
        ``factory(adaptive) -> FatNonSquareController``, a fresh controller per call.

    """

    name: str
    system: ControlAffineSystem
    disturbance: Callable[[float], Array]
    initial_states: tuple[tuple[float, ...], ...]
    duration_s: float
    dt_s: float
    description: str
    factory: Callable[[bool], FatNonSquareController] = field(repr=False)

    def controller(self, adaptive: bool = True) -> FatNonSquareController:
        """Build a fresh controller; ``adaptive=False`` disables FAT (nominal law only)."""
        return self.factory(adaptive)

    def run(self, x0: ArrayLike, adaptive: bool = True,
            disturbed: bool = True) -> SimulationResult:
        """Simulate from ``x0`` with or without adaptation and disturbance."""
        return simulate(self.system, self.controller(adaptive), x0, self.duration_s, self.dt_s,
                        self.disturbance if disturbed else None)


def _linear_factory(system: LinearisableSystem) -> Callable[[bool], FatNonSquareController]:
    def make(adaptive: bool) -> FatNonSquareController:
        fat = FatParams(basis='fourier', basis_order=3, window_s=10.0, gain=10.0, leakage=0.01,
                        weight_bound=100.0, enabled=adaptive)
        params = NonSquareParams(mode='matched', aux_rate=1.0, state_weight=1.0,
                                 input_weight=1.0, lyapunov_weight=10.0, fat=fat)
        return FatNonSquareController.linear(system, params)
    return make


def _unicycle_factory(adaptive: bool) -> FatNonSquareController:
    fat = FatParams(basis='fourier', basis_order=3, window_s=10.0, gain=10.0, leakage=0.0,
                    weight_bound=100.0, enabled=adaptive)
    return FatNonSquareController(Unicycle(), PolarNominal(PolarGains()),
                                  NonSquareParams(fat=fat))


def scenarios() -> dict[str, Scenario]:
    """
    Return the three Ch. 4 examples (our systems, gains and disturbances; THESIS_NOTES Sec. 8).

    All use a Fourier basis with 3 harmonics over a 10 s window, gain 10, 100 Hz control, 30 s.
    The linear-nominal cases use LQR with Q = I, R = 1, lambda = 1, q_l = 10 and leakage 0.01
    1/s; the unicycle uses Aicardi's law with gamma = 1, k = 3, h = 2 and no leakage.
    """
    di, cp = DoubleIntegrator(), CartPole()
    return {
        'double_integrator': Scenario(
            name='double_integrator', system=di, disturbance=_d_double_integrator,
            initial_states=((1.0, 0.0), (-2.0, 1.0), (1.5, -1.5)), duration_s=30.0,
            dt_s=0.01, description='x = (position [m], velocity [m/s]), d in m/s^2',
            factory=_linear_factory(di)),
        'cart_pole': Scenario(
            name='cart_pole', system=cp, disturbance=_d_cart_pole,
            initial_states=((0.5, 0.2, 0.0, 0.0), (-0.5, -0.3, 0.0, 0.0),
                            (0.0, 0.25, 0.3, -0.3)), duration_s=30.0, dt_s=0.01,
            description='x = (p [m], theta [rad], p_dot [m/s], theta_dot [rad/s]), d in N',
            factory=_linear_factory(cp)),
        'unicycle': Scenario(
            name='unicycle', system=Unicycle(), disturbance=_d_unicycle,
            initial_states=((-2.0, 1.0, 0.0), (1.0, 2.0, math.pi / 2), (2.0, -1.0, math.pi - 0.1)),
            duration_s=30.0, dt_s=0.01,
            description='x = (x [m], y [m], phi [rad]), d = (m/s, rad/s)',
            factory=_unicycle_factory),
    }
