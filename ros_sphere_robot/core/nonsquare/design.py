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
Weight matrices of the non-square FAT controller: our selection rule and its parameters.

Conventions
-----------
The design works on the linearisation ``(A, B)`` at the goal (``A`` (n, n), ``B = G(0)``
(n, m)). The auxiliary input ``v = -Lambda x`` (n-dimensional) defines the square target
system ``x_dot = v``; the weight matrix ``M`` (m, n) maps it to the plant input,
``u_0 = M v = -K x`` with ``K = M Lambda``. Weights are scalars times identity unless full
matrices are given.

Weight-matrix selection rule (ours)
-----------------------------------
:func:`design_weight_matrices`: K from continuous-time LQR on the linearisation (A, B) at the
goal (Q = q I, R = r I unless given), Lambda = lambda I (the square system's convergence rate),
M = K Lambda^-1, so A - G M Lambda = A - B K is Hurwitz by construction (checked). P solves the
Lyapunov equation (A - B K)^T P + P (A - B K) = -q_l I rather than taking the Riccati solution:
it makes the adaptation signal G^T P x independent of the LQR weights (any stabilising K works,
e.g. pole placement via ``gain=``) and scales with q_l only. For the thesis-literal auxiliary
mode, P_a = q_l / (2 lambda) I solves (-Lambda)^T P_a + P_a (-Lambda) = -q_l I.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.fat import FatParams
from ros_sphere_robot.core.parameters import check_fields, param
import scipy.linalg

__all__ = ['NonSquareParams', 'WeightMatrices', 'design_weight_matrices']

Array = NDArray[np.float64]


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
