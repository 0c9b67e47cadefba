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
Simulation of the full ball-pendulum model: a stepping plant and a trajectory function.

* :class:`SpherePlant` is the plant of the closed loop (and of the ROS plant node): the torque is
  held constant over each ``step(t, dt, tau)`` call (zero-order hold) and integrated with
  fixed-step RK4 substeps of at most the plant step ``dt`` (compiled kernel), or with a scipy
  adaptive method. Time is an argument; the plant stores the end time of the last step. With
  an :class:`~ros_sphere_robot.core.actuator.ActuatorParams` the motors limit the command
  before every substep, with the gimbal rates at its start (torque-speed line, rate governor).
* :func:`simulate` integrates a torque law ``torque(t, x)`` sampled with zero-order hold every
  ``dt`` (or evaluated continuously with ``zoh=False``), with RK4 or scipy's adaptive methods
  (``'RK45'``, ``'DOP853'``, ``'Radau'``, ``'LSODA'``...) at tight tolerances.

The quaternion is renormalised after every RK4 step and at every output sample. A non-finite
state, ``|omega|`` or ``|q_dot|`` beyond the blow-up limits, or q2 at the gimbal singularity
raises :class:`~ros_sphere_robot.core.errors.SimulationError`; the plant keeps the state it had
before the failing step.
"""

from __future__ import annotations

import math
from typing import Callable, Optional, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core._dynamics_kernels import (_check_state, _plant_step, _rhs_kernel,
                                                     _rk4_kernel, _rk4_samples, PLANT_APPLIED,
                                                     plant_buffer, PLANT_LIMITED, PLANT_X,
                                                     WORK_SIZE)
from ros_sphere_robot.core.actuator import ActuatorParams, applied_torque
from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, SimulationError
from ros_sphere_robot.core.kinematics import quats_multiply
from ros_sphere_robot.core.model import QUAT, SphereParams, SphereState, STATE_SIZE
from ros_sphere_robot.core.perturbations import Perturbations
from scipy.integrate import solve_ivp

__all__ = ['SpherePlant', 'simulate', 'TorqueLaw', 'OMEGA_MAX', 'Q_DOT_MAX', 'COS_Q2_MIN',
           'ADAPTIVE_METHODS']

OMEGA_MAX = 1.0e3      # rad/s: |omega| beyond this is a blow-up (100 m/s for R = 0.1 m)
Q_DOT_MAX = 1.0e3      # rad/s: |q_dot| beyond this is a blow-up
COS_Q2_MIN = 1.0e-4    # |cos q2| below this: the gimbal is (numerically) singular
ADAPTIVE_METHODS = ('RK45', 'RK23', 'DOP853', 'Radau', 'BDF', 'LSODA')

TorqueLaw = Callable[[float, NDArray[np.float64]], ArrayLike]

_STATUS = {1: 'the state became non-finite (NaN or Inf)',
           2: '|omega| exceeded {omega_max:g} rad/s (blow-up)',
           3: '|q_dot| exceeded {q_dot_max:g} rad/s (blow-up)',
           4: 'q2 reached the gimbal singularity (|cos q2| < {cos_min:g})'}


def _status_message(status: int, t: float, limits: NDArray[np.float64]) -> str:
    text = _STATUS.get(status, f'unknown status {status}').format(
        omega_max=limits[0], q_dot_max=limits[1], cos_min=limits[2])
    return f'simulation failed at t = {t:.6g} s: {text}'


def _as_state(state: Union[SphereState, ArrayLike]) -> NDArray[np.float64]:
    if isinstance(state, SphereState):
        return state.to_array()
    return SphereState.from_array(state).to_array()


def _normalise(x: NDArray[np.float64]) -> None:
    x[QUAT] /= np.linalg.norm(x[QUAT])


def _check_method(method: str) -> None:
    if method != 'rk4' and method not in ADAPTIVE_METHODS:
        raise ParameterError(f"method must be 'rk4' or one of {', '.join(ADAPTIVE_METHODS)}, "
                             f'got {method!r}')


class SpherePlant:
    """
    The simulated robot: true state, zero-order-hold torque steps and noisy measurements.

    Parameters
    ----------
    params : SphereParams
        Physical parameters of the plant (may differ from the controller's: model mismatch).
    perturbations : Perturbations, optional
        Rolling resistance, spin friction, slope, disturbance torque and measurement noise.
    dt : float
        Plant integration step [s]: each :meth:`step` uses ``ceil(dt_step / dt)`` equal RK4
        substeps.
    method : str
        ``'rk4'`` (compiled fixed step) or a scipy adaptive method (``'DOP853'``...; slow).
    seed : int
        Seed of the measurement-noise generator.
    omega_max, q_dot_max : float
        Blow-up limits on |omega| and |q_dot| [rad/s].
    rtol, atol : float
        Tolerances of the adaptive methods.
    actuator : ActuatorParams, optional
        Gimbal motor limits, applied before every substep with the rates at its start and
        held over it; None (or ``enabled`` false) is the ideal actuator.

    Raises
    ------
    ParameterError
        Invalid ``params``, ``perturbations``, ``dt``, ``method``, limits or ``actuator``.

    """

    def __init__(self, params: SphereParams, perturbations: Optional[Perturbations] = None,
                 dt: float = 1e-3, method: str = 'rk4', seed: int = 0,
                 omega_max: float = OMEGA_MAX, q_dot_max: float = Q_DOT_MAX,
                 rtol: float = 1e-10, atol: float = 1e-12,
                 actuator: Optional[ActuatorParams] = None) -> None:
        if not isinstance(params, SphereParams):
            raise ParameterError(f'params must be a SphereParams, got {type(params).__name__}')
        if not (math.isfinite(dt) and 0.0 < dt <= 1.0):
            raise ParameterError(f'dt = {dt!r} s must be in (0, 1]')
        _check_method(method)
        if perturbations is not None and not isinstance(perturbations, Perturbations):
            raise ParameterError('perturbations must be a Perturbations or None, got '
                                 f'{type(perturbations).__name__}')
        if not (omega_max > 0.0 and q_dot_max > 0.0):
            raise ParameterError('omega_max and q_dot_max must be positive')
        if actuator is not None and not isinstance(actuator, ActuatorParams):
            raise ParameterError('actuator must be an ActuatorParams or None, got '
                                 f'{type(actuator).__name__}')
        self.params = params
        self.actuator = actuator if actuator is not None and actuator.enabled else None
        self.perturbations = perturbations if perturbations is not None else Perturbations()
        self.dt = float(dt)
        self.method = method
        self.rtol = rtol
        self.atol = atol
        self._model = CompiledDynamics(params, perturbations=self.perturbations)
        self._limits = np.array([omega_max, q_dot_max, COS_Q2_MIN])
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        m = self._model
        self._buf = plant_buffer(m.p, m.g, m.pert, self._limits, SphereState.at_rest().to_array(),
                                 None if self.actuator is None else self.actuator.as_array())
        self._x = self._buf[PLANT_X]  # a view: the kernel advances the state in place
        self._time = 0.0

    @property
    def applied_torque(self) -> NDArray[np.float64]:
        """Return the torque [N m], shape (2,), applied over the last substep of the last step."""
        return self._buf[PLANT_APPLIED].copy()

    @property
    def limited_substeps(self) -> int:
        """Return in how many substeps of the last step the actuator changed the command."""
        return int(self._buf[PLANT_LIMITED])

    @property
    def state(self) -> NDArray[np.float64]:
        """Return a copy of the true state, shape (13,), layout in ``core/model.py``."""
        return self._x.copy()

    @property
    def time(self) -> float:
        """Return the end time [s] of the last step (or the reset time)."""
        return self._time

    def reset(self, state: Union[SphereState, ArrayLike, None] = None, t: float = 0.0,
              seed: Optional[int] = None) -> NDArray[np.float64]:
        """
        Set the true state (default: at rest at the origin) and the time; reseed the noise.

        Parameters
        ----------
        state : SphereState or array_like, shape (13,), optional
            New state; the quaternion is normalised.
        t : float
            Time [s] of the state.
        seed : int, optional
            New noise seed (default: the constructor's seed, so a reset replays the noise).

        Returns
        -------
        ndarray, shape (13,)

        Raises
        ------
        InvalidInputError
            Malformed state.

        """
        x = SphereState.at_rest().to_array() if state is None else _as_state(state)
        status = _check_state(x, self._limits[0], self._limits[1], self._limits[2])
        if status != 0:
            raise InvalidInputError('reset: ' + _status_message(status, t, self._limits))
        self._x[:] = x
        self._time = float(t)
        self._rng = np.random.default_rng(self._seed if seed is None else seed)
        return self._x.copy()

    def step(self, t: float, dt: float, tau: ArrayLike) -> NDArray[np.float64]:
        """
        Advance the plant from time ``t`` by ``dt`` with the torque held constant.

        Parameters
        ----------
        t : float
            Start time of the step [s] (used by time-varying disturbances).
        dt : float
            Step length [s], > 0.
        tau : array_like, shape (2,)
            Commanded gimbal motor torques (tau1, tau2) [N m]; with an actuator, each substep
            applies them as limited at its start (:attr:`applied_torque`,
            :attr:`limited_substeps` report the last step).

        Returns
        -------
        ndarray, shape (13,)
            The new true state (a copy).

        Raises
        ------
        InvalidInputError
            Non-finite or wrongly shaped ``tau``, or a non-positive ``dt``.
        SimulationError
            The state blew up or became non-finite; the plant keeps its previous state.

        """
        tau_arr = np.ascontiguousarray(tau, dtype=float)
        if tau_arr.shape != (2,) or not (math.isfinite(tau_arr[0])
                                         and math.isfinite(tau_arr[1])):
            raise InvalidInputError(f'tau must be 2 finite values [N m], got {tau!r}')
        if not (math.isfinite(dt) and dt > 0.0):
            raise InvalidInputError(f'dt = {dt!r} s must be positive')
        t = float(t)
        n = max(1, math.ceil(dt / self.dt - 1e-9))
        if self.method == 'rk4':
            status = _plant_step(self._buf, tau_arr, t, dt / n, n)
            if status != 0:
                raise SimulationError(_status_message(status, t, self._limits))
        elif self.actuator is None:
            self._x[:] = _adaptive_interval(self._model, self._x.copy(), tau_arr, t, dt,
                                            self.method, self.rtol, self.atol, self._limits)
            self._buf[PLANT_APPLIED] = tau_arr
        else:
            # The actuator holds its output over each substep, as in the compiled step.
            x = self._x.copy()
            limited = 0
            applied = tau_arr
            for k in range(n):
                applied = applied_torque(self.actuator, tau_arr, x[11:13])
                limited += int(np.any(applied != tau_arr))
                x = _adaptive_interval(self._model, x, applied, t + k * dt / n, dt / n,
                                       self.method, self.rtol, self.atol, self._limits)
            self._x[:] = x
            self._buf[PLANT_APPLIED] = applied
            self._buf[PLANT_LIMITED] = limited
        self._time = t + dt
        return self._x.copy()

    def measure(self) -> NDArray[np.float64]:
        """
        Return the measured state: the true state plus seeded Gaussian noise.

        Noise standard deviations come from ``perturbations.noise``: position [m], orientation
        (rotation vector composed on the left of the true quaternion) [rad], omega [rad/s],
        q [rad], q_dot [rad/s].

        Returns
        -------
        ndarray, shape (13,)

        """
        noise = self.perturbations.noise
        y = self._x.copy()
        if not noise.enabled:
            return y
        rng = self._rng
        y[0:2] += rng.normal(0.0, noise.position, 2)
        rv = rng.normal(0.0, noise.orientation, 3)
        y[2:6] = _rotvec_times_quat(rv, y[2:6])
        y[6:9] += rng.normal(0.0, noise.omega, 3)
        y[9:11] += rng.normal(0.0, noise.q, 2)
        y[11:13] += rng.normal(0.0, noise.q_dot, 2)
        return y


def _rotvec_times_quat(rv: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    angle = float(np.linalg.norm(rv))
    k = 0.5 if angle < 1e-12 else math.sin(0.5 * angle) / angle
    out = quats_multiply(np.array([k * rv[0], k * rv[1], k * rv[2], math.cos(0.5 * angle)]), q)
    return out / np.linalg.norm(out)


def _make_rhs(model: CompiledDynamics,
              torque: Callable[[float, NDArray[np.float64]], NDArray[np.float64]]
              ) -> Callable[[float, NDArray[np.float64]], NDArray[np.float64]]:
    H = np.empty((5, 5))
    h = np.empty(5)
    acc = np.empty(5)
    p, g, pert = model.p, model.g, model.pert

    def rhs(t: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        xdot = np.empty(STATE_SIZE)
        _rhs_kernel(p, g, pert, x, torque(t, x), t, H, h, acc, xdot)
        return xdot

    return rhs


def _adaptive_interval(model: CompiledDynamics, x: NDArray[np.float64],
                       tau: NDArray[np.float64], t: float, dt: float, method: str,
                       rtol: float, atol: float, limits: NDArray[np.float64]
                       ) -> NDArray[np.float64]:
    rhs = _make_rhs(model, lambda _t, _x: tau)
    sol = solve_ivp(rhs, (t, t + dt), x, method=method, rtol=rtol, atol=atol)
    if not sol.success:
        raise SimulationError(f'simulation failed at t = {t:.6g} s: {method}: {sol.message}')
    xn = np.ascontiguousarray(sol.y[:, -1])
    _normalise(xn)
    status = _check_state(xn, limits[0], limits[1], limits[2])
    if status != 0:
        raise SimulationError(_status_message(status, t + dt, limits))
    return xn


def _torque_law(torque: Union[TorqueLaw, ArrayLike, None]
                ) -> Callable[[float, NDArray[np.float64]], NDArray[np.float64]]:
    if torque is None:
        zero = np.zeros(2)
        return lambda _t, _x: zero
    if callable(torque):
        law = torque

        def checked(t: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
            tau = np.ascontiguousarray(law(t, x), dtype=float)
            if tau.shape != (2,) or not np.all(np.isfinite(tau)):
                raise InvalidInputError(f'torque(t={t:.6g}) must return 2 finite values, '
                                        f'got {tau!r}')
            return tau

        return checked
    const = np.ascontiguousarray(torque, dtype=float)
    if const.shape != (2,) or not np.all(np.isfinite(const)):
        raise InvalidInputError(f'torque must be a callable or 2 finite values, got {torque!r}')
    return lambda _t, _x: const


def simulate(params: SphereParams, x0: Union[SphereState, ArrayLike],
             torque: Union[TorqueLaw, ArrayLike, None], t_end: float, dt: float,
             method: str = 'rk4', perturbations: Optional[Perturbations] = None,
             substeps: int = 1, zoh: bool = True, rtol: float = 1e-12, atol: float = 1e-12,
             t0: float = 0.0, omega_max: float = OMEGA_MAX, q_dot_max: float = Q_DOT_MAX
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """
    Simulate the full model under a torque law.

    Parameters
    ----------
    params : SphereParams
        Physical parameters.
    x0 : SphereState or array_like, shape (13,)
        Initial state at ``t0``.
    torque : callable (t, x) -> (2,), array_like (2,) or None
        Gimbal torques [N m]; sampled at the start of each interval of length ``dt`` and held
        (zero-order hold), or evaluated at every right-hand-side call when ``zoh=False``
        (adaptive methods only). A constant or None (zero) needs no sampling.
    t_end : float
        Final time [s] (> t0); the last interval is shortened to end exactly at ``t_end``.
    dt : float
        Sample (and hold) interval [s]; the output has one row per sample.
    method : str
        ``'rk4'`` (compiled, ``substeps`` RK4 steps per interval) or a scipy ``solve_ivp``
        method (``'DOP853'``, ``'Radau'``, ``'RK45'``, ``'LSODA'``...).
    perturbations : Perturbations, optional
        Torque perturbations and slope (noise is not applied).
    substeps : int
        RK4 steps per interval (``'rk4'`` only).
    zoh : bool
        Hold the torque over each interval (True) or evaluate it continuously (False; the
        adaptive methods then integrate the whole horizon in one call).
    rtol, atol : float
        Tolerances of the adaptive methods.
    t0 : float
        Initial time [s].
    omega_max, q_dot_max : float
        Blow-up limits [rad/s].

    Returns
    -------
    t : ndarray, shape (N,)
        Sample times [s], from ``t0`` to ``t_end``.
    x : ndarray, shape (N, 13)
        States at the sample times (quaternions unit).

    Raises
    ------
    InvalidInputError
        Malformed arguments, or an initial state beyond the blow-up limits or at the gimbal
        singularity.
    ParameterError
        Unknown method or bad ``dt``/``substeps``.
    SimulationError
        Blow-up, non-finite state or gimbal singularity (the message gives the time).

    """
    _check_method(method)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ParameterError(f'dt = {dt!r} s must be positive')
    if not (math.isfinite(t_end) and t_end > t0):
        raise InvalidInputError(f't_end = {t_end!r} s must be after t0 = {t0!r} s')
    if not (isinstance(substeps, int) and substeps >= 1):
        raise ParameterError(f'substeps = {substeps!r} must be a positive integer')
    if not zoh and method == 'rk4':
        raise ParameterError("zoh=False needs an adaptive method; 'rk4' holds the torque")
    x = _as_state(x0)
    limits = np.array([omega_max, q_dot_max, COS_Q2_MIN])
    status = _check_state(x, limits[0], limits[1], limits[2])
    if status != 0:
        raise InvalidInputError('x0: ' + _status_message(status, t0, limits))
    n = max(1, math.ceil((t_end - t0) / dt - 1e-9))
    times = t0 + dt * np.arange(n + 1, dtype=float)
    times[-1] = t_end
    law = _torque_law(torque)
    model = CompiledDynamics(params, perturbations=perturbations)
    out = np.empty((n + 1, STATE_SIZE))
    out[0] = x
    constant = torque is None or not callable(torque)
    if method != 'rk4' and (not zoh or constant):
        rhs = _make_rhs(model, law)
        sol = solve_ivp(rhs, (t0, t_end), x, method=method, t_eval=times, rtol=rtol,
                        atol=atol)
        if not sol.success or sol.y.shape[1] != n + 1:
            raise SimulationError(f'simulation failed: {method}: {sol.message}')
        out[:] = sol.y.T
        for k in range(n + 1):
            _normalise(out[k])
            status = _check_state(out[k], limits[0], limits[1], limits[2])
            if status != 0:
                raise SimulationError(_status_message(status, float(times[k]), limits))
        return times, out
    work = np.empty(WORK_SIZE)
    if method == 'rk4' and constant:
        bad = _rk4_samples(model.p, model.g, model.pert, law(t0, x), times, substeps, limits,
                           work, out)
        if bad >= 0:
            status = _check_state(out[bad], limits[0], limits[1], limits[2])
            raise SimulationError(_status_message(status, float(times[bad - 1]), limits))
        return times, out
    buf = np.empty(STATE_SIZE)
    for k in range(n):
        tk = float(times[k])
        h = float(times[k + 1]) - tk
        tau = law(tk, x)
        if method == 'rk4':
            status = _rk4_kernel(model.p, model.g, model.pert, x, tau, tk, h / substeps,
                                 substeps, limits, work, buf)
            if status != 0:
                raise SimulationError(_status_message(status, tk, limits))
            x = buf.copy()
        else:
            x = _adaptive_interval(model, x, tau, tk, h, method, rtol, atol, limits)
        out[k + 1] = x
    return times, out
