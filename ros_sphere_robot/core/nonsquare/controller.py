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
FAT adaptive point stabiliser for non-square control-affine plants (thesis Ch. 4; ours).

Conventions
-----------
Plant ``x_dot = f(x) + G(x) (u + d(t))`` (:mod:`ros_sphere_robot.core.nonsquare.systems`),
goal at the origin, ``d(t)`` unknown and time-varying. One :meth:`FatNonSquareController.update`
per control period ``dt``: it returns the input held over ``[t, t + dt)`` and integrates the
adaptive weights over that interval (:class:`ros_sphere_robot.core.fat.FatEstimator`; basis
``z(t)``, gain ``Gamma``).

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
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.fat import FatEstimator
from ros_sphere_robot.core.nonsquare.design import design_weight_matrices, NonSquareParams
from ros_sphere_robot.core.nonsquare.nominal import LinearNominal, NominalLaw
from ros_sphere_robot.core.nonsquare.systems import ControlAffineSystem, LinearisableSystem

__all__ = ['NonSquareDiagnostics', 'FatNonSquareController']

Array = NDArray[np.float64]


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
            Any plant with ``linearisation() -> (A, B)`` (e.g. DoubleIntegrator, InvertedCartPole).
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
