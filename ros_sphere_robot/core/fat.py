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
Function Approximation Technique (FAT): orthonormal bases of time and adaptive weights.

A.-C. Huang's regressor-free adaptive control represents an unknown time-varying function
d(t) in R^p over a window of length T as a weighted sum of orthonormal basis functions,

    d(t) = W^T z(t) + eps(t),      W in R^(size x p),  z(t) in R^size,

and adapts an estimate W_hat online from a tracking error, so no regressor of the plant is
needed (thesis Sec. 2.4 and Ch. 4; THESIS_NOTES Secs. 6-7). This module holds the building
blocks shared by the robot's tracking controller (``core/controller.py``) and the non-square
controllers (``core/nonsquare/``).

Conventions
-----------
* Time ``t`` [s] is always an argument; nothing here reads a clock.
* Orthonormality is with the plain L2 inner product over the window,
  ``integral_0^T z_i(t) z_j(t) dt = delta_ij``; the functions therefore scale as 1/sqrt(T)
  (a unit constant is represented by the weight sqrt(T) on z_0 = 1/sqrt(T)).
* Beyond the window the bases repeat: ``z(t) = z(t mod T)`` (periodic extension, also for
  negative t). For the Fourier basis this is its natural periodicity. For the Legendre basis it
  makes z jump at every multiple of T; the estimator keeps adapting through the jump, so the
  estimate is continuous in W_hat but ``W_hat^T z`` jumps once per window. Choose the window at
  least as long as the manoeuvre when this matters.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['Basis', 'FourierBasis', 'LegendreBasis', 'FatParams', 'FatEstimator', 'make_basis']


class Basis(Protocol):
    """An orthonormal basis of functions of time over a window."""

    @property
    def size(self) -> int:
        """Return the number of basis functions."""
        ...

    @property
    def window_s(self) -> float:
        """Return the window length T [s] over which the functions are orthonormal."""
        ...

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """Evaluate z(t), shape ``np.shape(t) + (size,)``."""
        ...


def _check_window(name: str, window_s: float) -> float:
    w = float(window_s)
    if not math.isfinite(w) or w <= 0.0:
        raise ParameterError(f'{name} must be a positive finite time in s, got {window_s!r}')
    return w


def _phase(t: ArrayLike, window_s: float) -> NDArray[np.float64]:
    arr = np.asarray(t, dtype=float)
    if not np.isfinite(arr).all():
        raise InvalidInputError(f't must be finite, got {t!r}')
    return np.mod(arr, window_s)


def _scalar_phase(t: float, window_s: float) -> float:
    if not math.isfinite(t):
        raise InvalidInputError(f't must be finite, got {t!r}')
    return t % window_s


class FourierBasis:
    """
    Truncated Fourier basis, orthonormal over one period ``[0, T)``.

    z(t) = [1, sqrt(2) cos(w t), sqrt(2) sin(w t), ..., sqrt(2) cos(n w t), sqrt(2) sin(n w t)]
    / sqrt(T) with w = 2 pi / T; ``size = 2 n + 1``. Periodic with period T.

    Parameters
    ----------
    n_harmonics : int
        Number n >= 0 of harmonics (0: a constant only).
    period_s : float
        Period T [s], the window of orthonormality.

    Raises
    ------
    ParameterError
        If ``n_harmonics`` is negative or not an integer, or ``period_s`` is not positive.

    """

    def __init__(self, n_harmonics: int, period_s: float) -> None:
        if isinstance(n_harmonics, bool) or not isinstance(n_harmonics, (int, np.integer)) \
                or n_harmonics < 0:
            raise ParameterError(f'n_harmonics must be a non-negative integer, '
                                 f'got {n_harmonics!r}')
        self._n = int(n_harmonics)
        self._window = _check_window('period_s', period_s)
        self._k = np.arange(1, self._n + 1, dtype=float)

    @property
    def size(self) -> int:
        """Return the number of basis functions, 2 n + 1."""
        return 2 * self._n + 1

    @property
    def window_s(self) -> float:
        """Return the period T [s]."""
        return self._window

    @property
    def n_harmonics(self) -> int:
        """Return the number of harmonics n."""
        return self._n

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """
        Evaluate the basis.

        Parameters
        ----------
        t : float or array_like
            Time(s) [s]; any real value (periodic extension).

        Returns
        -------
        ndarray, shape ``np.shape(t) + (size,)``
            Ordered [const, cos 1, sin 1, cos 2, sin 2, ...].

        """
        if isinstance(t, (float, int)) and not isinstance(t, bool):
            arg1 = (2.0 * math.pi / self._window) * _scalar_phase(float(t), self._window)
            out1 = np.empty(self.size)
            out1[0] = 1.0 / math.sqrt(self._window)
            out1[1::2] = np.cos(arg1 * self._k)
            out1[2::2] = np.sin(arg1 * self._k)
            out1[1:] *= math.sqrt(2.0 / self._window)
            return out1
        tau = _phase(t, self._window)
        arg = (2.0 * math.pi / self._window) * tau[..., None] * self._k
        out = np.empty(tau.shape + (self.size,))
        scale = 1.0 / math.sqrt(self._window)
        out[..., 0] = scale
        out[..., 1::2] = math.sqrt(2.0) * scale * np.cos(arg)
        out[..., 2::2] = math.sqrt(2.0) * scale * np.sin(arg)
        return out


class LegendreBasis:
    """
    Shifted Legendre polynomials, orthonormal over ``[0, T)``.

    z_k(t) = sqrt((2 k + 1) / T) P_k(2 t / T - 1) for k = 0..order; ``size = order + 1``.
    Evaluated with the three-term (Bonnet) recurrence, which is stable on [-1, 1].
    Beyond the window the functions repeat with period T (see the module docstring).

    Parameters
    ----------
    order : int
        Highest polynomial degree (>= 0).
    window_s : float
        Window length T [s].

    Raises
    ------
    ParameterError
        If ``order`` is negative or not an integer, or ``window_s`` is not positive.

    """

    def __init__(self, order: int, window_s: float) -> None:
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
            raise ParameterError(f'order must be a non-negative integer, got {order!r}')
        self._order = int(order)
        self._window = _check_window('window_s', window_s)
        self._norm = np.sqrt((2.0 * np.arange(self._order + 1) + 1.0) / self._window)

    @property
    def size(self) -> int:
        """Return the number of basis functions, order + 1."""
        return self._order + 1

    @property
    def window_s(self) -> float:
        """Return the window length T [s]."""
        return self._window

    @property
    def order(self) -> int:
        """Return the highest polynomial degree."""
        return self._order

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """
        Evaluate the basis.

        Parameters
        ----------
        t : float or array_like
            Time(s) [s]; any real value (periodic extension).

        Returns
        -------
        ndarray, shape ``np.shape(t) + (size,)``
            Ordered by degree.

        """
        if isinstance(t, (float, int)) and not isinstance(t, bool):
            s1 = 2.0 * _scalar_phase(float(t), self._window) / self._window - 1.0
            vals = [1.0, s1]
            for k in range(1, self._order):
                vals.append(((2 * k + 1) * s1 * vals[k] - k * vals[k - 1]) / (k + 1))
            return np.array(vals[:self.size]) * self._norm
        s = 2.0 * _phase(t, self._window) / self._window - 1.0
        out = np.empty(s.shape + (self.size,))
        out[..., 0] = 1.0
        if self._order >= 1:
            out[..., 1] = s
        for k in range(1, self._order):
            out[..., k + 1] = ((2 * k + 1) * s * out[..., k] - k * out[..., k - 1]) / (k + 1)
        return out * self._norm


@dataclass(frozen=True)
class FatParams:
    """
    Parameters of a FAT estimator (they become ROS parameters of the controller node).

    The adaptation gain is Gamma = ``gain`` I; its unit depends on the error signal the caller
    feeds in, so it is declared dimensionless here.
    Defaults are ours (the thesis's values are unknown, THESIS_NOTES Sec. 8).
    """

    basis: str = param('fourier', unit='', choices=('fourier', 'legendre'), read_only=True,
                       description='Orthonormal basis of time: fourier or legendre '
                                   '(shifted Legendre polynomials).')
    basis_order: int = param(3, unit='-', low=0, high=50, read_only=True,
                             description='Number of harmonics (fourier, size 2n+1) or highest '
                                         'polynomial degree (legendre, size n+1).')
    window_s: float = param(20.0, unit='s', low=1e-3, high=1e6, read_only=True,
                            description='Window (period) over which the basis is orthonormal; '
                                        'the basis repeats beyond it.')
    gain: float = param(10.0, unit='', low=0.0, high=1e8,
                        description='Adaptation gain Gamma (times identity).')
    leakage: float = param(0.0, unit='1/s', low=0.0, high=1e3,
                           description='Sigma-modification leakage sigma: '
                                       'W_dot = Gamma z e^T - sigma Gamma W.')
    weight_bound: float = param(100.0, unit='', low=1e-9, high=1e12,
                                description='Projection bound on the Frobenius norm of the '
                                            'weight matrix W_hat.')
    enabled: bool = param(True, unit='-', description='Adapt and apply the estimate; when '
                                                      'false the estimate is zero.')

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def basis_size(self) -> int:
        """Return the number of basis functions implied by ``basis`` and ``basis_order``."""
        return 2 * self.basis_order + 1 if self.basis == 'fourier' else self.basis_order + 1


def make_basis(params: FatParams) -> FourierBasis | LegendreBasis:
    """Build the basis described by ``params`` (``basis``, ``basis_order``, ``window_s``)."""
    if params.basis == 'fourier':
        return FourierBasis(params.basis_order, params.window_s)
    return LegendreBasis(params.basis_order, params.window_s)


class FatEstimator:
    """
    Adaptive estimate d_hat(t) = W_hat^T z(t) of an unknown time-varying vector d(t).

    Update law (sigma-modification with projection), Gamma = gain I::

        W_hat_dot = Gamma z(t) e^T - sigma Gamma W_hat,    ||W_hat||_F <= bound.

    Lyapunov argument. Let the error obey e_dot = -K e + (W^T z - W_hat^T z) + eps with K > 0
    (the caller arranges this by compensating with -W_hat^T z; for a multivariable plant
    e_dot = A_cl e + B (d - d_hat) the caller passes B^T P e as ``error``, P from
    A_cl^T P + P A_cl = -Q). With W_tilde = W - W_hat and
    V = 1/2 e^T e + 1/2 tr(W_tilde^T Gamma^-1 W_tilde) the law cancels the cross term:
    V_dot = -e^T K e + e^T eps + sigma tr(W_tilde^T W_hat). For eps = 0 and sigma = 0,
    V_dot <= 0, so e and W_hat are bounded and e -> 0 (Barbalat). With sigma > 0 or eps != 0,
    e and W_tilde are uniformly ultimately bounded (sigma tr(W_tilde^T W_hat) <=
    -sigma/2 ||W_tilde||^2 + sigma/2 ||W||^2). Projection onto the ball ||W_hat||_F <= bound
    (containing the true W) never increases ||W_hat - W||, so it preserves these properties
    and bounds the weights even when the error never vanishes.

    Discretisation. ``update(t, dt, e)`` holds z(t) and e over [t, t + dt] (zero-order hold)
    and integrates the linear law exactly:
    W(t + dt) = exp(-a dt) W + (1 - exp(-a dt)) / a * Gamma z e^T with a = sigma Gamma
    (-> W + dt Gamma z e^T as a -> 0; ``expm1`` keeps this accurate), then projects radially
    onto the ball (the Euclidean projection). The leakage part is unconditionally stable for
    any dt.

    Typical use at each control step: ``d_hat = est.estimate(t)`` (applied as -d_hat), then
    ``est.update(t, dt, e)`` to advance W_hat to t + dt.

    Parameters
    ----------
    params : FatParams
        Basis, gain, leakage, bound, enable flag.
    n_outputs : int
        Dimension p of the estimated vector.

    Raises
    ------
    ParameterError
        If ``n_outputs`` is not a positive integer.

    """

    def __init__(self, params: FatParams, n_outputs: int) -> None:
        if isinstance(n_outputs, bool) or not isinstance(n_outputs, (int, np.integer)) \
                or n_outputs < 1:
            raise ParameterError(f'n_outputs must be a positive integer, got {n_outputs!r}')
        self._params = params
        self._n_outputs = int(n_outputs)
        self._basis = make_basis(params)
        self._w = np.zeros((self._basis.size, self._n_outputs))
        self._z_t = math.nan
        self._z = np.zeros(self._basis.size)

    @property
    def params(self) -> FatParams:
        """Return the parameters."""
        return self._params

    @property
    def basis(self) -> FourierBasis | LegendreBasis:
        """Return the basis z(t)."""
        return self._basis

    @property
    def n_outputs(self) -> int:
        """Return the dimension p of the estimate."""
        return self._n_outputs

    @property
    def weights(self) -> NDArray[np.float64]:
        """Return a copy of W_hat, shape (size, n_outputs)."""
        return self._w.copy()

    @property
    def weight_norm(self) -> float:
        """Return the Frobenius norm of W_hat."""
        return float(np.linalg.norm(self._w))

    def reset(self) -> None:
        """Set W_hat to zero."""
        self._w[:] = 0.0

    def set_weights(self, weights: ArrayLike) -> None:
        """
        Set W_hat (e.g. warm start from a previous run); projected onto the bound.

        Parameters
        ----------
        weights : array_like, shape (size, n_outputs)
            New weights.

        Raises
        ------
        InvalidInputError
            Wrong shape or non-finite values.

        """
        w = np.asarray(weights, dtype=float)
        if w.shape != self._w.shape:
            raise InvalidInputError(f'weights must have shape {self._w.shape}, got {w.shape}')
        if not np.all(np.isfinite(w)):
            raise InvalidInputError('weights must be finite')
        self._w[:] = w
        self._project()

    def estimate(self, t: float) -> NDArray[np.float64]:
        """
        Return d_hat(t) = W_hat^T z(t).

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        ndarray, shape (n_outputs,)
            The estimate (zeros when ``enabled`` is false).

        """
        if not self._params.enabled:
            return np.zeros(self._n_outputs)
        return self._w.T @ self._regressor(float(t))

    def _regressor(self, t: float) -> NDArray[np.float64]:
        # estimate(t) and update(t, ...) are called with the same t at each control step
        if t != self._z_t:
            self._z = self._basis(t)
            self._z_t = t
        return self._z

    def update(self, t: float, dt: float, error: ArrayLike) -> None:
        """
        Advance W_hat from t to t + dt with z(t) and ``error`` held (exact ZOH integration).

        Parameters
        ----------
        t : float
            Time [s] at which ``error`` was measured.
        dt : float
            Step [s], >= 0.
        error : array_like, shape (n_outputs,)
            The error signal e of the update law (see the class docstring for which one).

        Raises
        ------
        InvalidInputError
            Non-finite ``t``/``dt``, negative ``dt``, wrong shape or non-finite ``error``.

        """
        if not (math.isfinite(dt) and dt >= 0.0):
            raise InvalidInputError(f'dt must be finite and >= 0 s, got {dt!r}')
        e = np.asarray(error, dtype=float)
        if e.shape != (self._n_outputs,):
            raise InvalidInputError(f'error must have shape ({self._n_outputs},), '
                                    f'got {e.shape}')
        if not np.isfinite(e).all():
            raise InvalidInputError(f'error must be finite, got {e}')
        z = self._regressor(float(t))
        if not self._params.enabled or dt == 0.0:
            return
        gamma = self._params.gain
        a = self._params.leakage * gamma
        if a > 0.0:
            decay = math.exp(-a * dt)
            drive = -math.expm1(-a * dt) / a
        else:
            decay, drive = 1.0, dt
        self._w *= decay
        self._w += (drive * gamma) * np.outer(z, e)
        self._project()

    def _kernel_arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """
        Return (W_hat, spec) for the compiled controller kernels (``core/_fat_kernels.py``).

        W_hat is the live weight array (size, n_outputs), not a copy: every method here
        changes it in place and never rebinds it, so a caller may keep it and advance it
        with ``_fat_kernels.zoh_weight_update`` (the same law as :meth:`update`). ``spec``
        (EST_SIZE,) holds the basis kind (0 fourier, 1 legendre), order, window [s], gain,
        leakage [1/s] and weight bound (``enabled`` is the caller's business).
        """
        p = self._params
        kind = 0.0 if isinstance(self._basis, FourierBasis) else 1.0
        spec = np.array([kind, float(p.basis_order), self._basis.window_s, p.gain, p.leakage,
                         p.weight_bound])
        return self._w, spec

    def _project(self) -> None:
        norm = float(np.linalg.norm(self._w))
        bound = self._params.weight_bound
        if norm > bound:
            self._w *= bound / norm
