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
Closed-loop harness without ROS: reference -> controller -> plant, at the nodes' rates.

The same core objects the nodes use, wired in-process (STYLE.md): a reference
(:class:`~ros_sphere_robot.core.reference.Trajectory`, or anything with ``sample(t)`` and
``duration``), the :class:`~ros_sphere_robot.core.controller.FatTrackingController` with its own
model, and the :class:`~ros_sphere_robot.core.simulation.SpherePlant` with the true parameters
and the perturbations. Timing mirrors the stack:

* the controller runs at ``controller_rate_hz`` (200 Hz): at t_k = k / rate it reads the
  plant's measurement (noise included) and the reference sample at t_k, and its torque is
  held (zero-order hold) until t_{k+1};
* the plant integrates at ``plant_rate_hz`` (1 kHz): each control period is
  ``plant_rate_hz / controller_rate_hz`` plant steps with the held torque (RK4 per step),
  exactly as the plant node steps on its own timer with the last command; an optional
  :class:`~ros_sphere_robot.core.actuator.ActuatorParams` (as the plant node's
  ``actuator.*``) limits the held command at every plant step;
* no transport latency is modelled (the node publishes its state each plant step; the
  controller uses the newest one).

Runs are deterministic (noise seeded by ``seed``) and faster than real time
(``bench/bench_controller.py`` measures the factor).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
from typing import Optional, Protocol

import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core.actuator import ActuatorParams
from ros_sphere_robot.core.controller import (ControllerDiagnostics, ControllerParams,
                                              FatTrackingController, ReferenceLike)
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.kinematics import pendulum_axis
from ros_sphere_robot.core.model import Q, QUAT, SphereParams, STATE_SIZE
from ros_sphere_robot.core.perturbations import Perturbations
from ros_sphere_robot.core.simulation import SpherePlant

__all__ = ['ReferenceSourceLike', 'TrackingMetrics', 'ClosedLoopResult', 'ClosedLoop',
           'run_closed_loop']

FloatArray = NDArray[np.float64]


class ReferenceSourceLike(Protocol):
    """A reference with ``duration`` [s] and ``sample(t)`` (``core.reference.Trajectory``)."""

    @property
    def duration(self) -> float:
        """Return the duration [s]; the reference holds rest afterwards."""
        ...

    def sample(self, t: float) -> ReferenceLike:
        """Return the reference sample at time t [s]."""
        ...


@dataclass(frozen=True)
class TrackingMetrics:
    """
    Summary of one closed-loop run (all from the true state, not the measurement).

    Attributes
    ----------
    final_position_error : float
        |p - p_ref| at the end of the run [m] (the reference is at rest at its goal).
    rms_tracking_error : float
        RMS over the run of |p(t) - p_ref(t)| at the control instants [m].
    max_tracking_error : float
        Maximum of |p(t) - p_ref(t)| [m].
    peak_torque : float
        Largest |tau_i| applied [N m].
    saturated_fraction : float
        Fraction of control periods with a clipped torque [-].
    max_lean : float
        Largest pendulum angle from the floor vertical [rad] (internal state bounded).
    max_q_dot : float
        Largest |q_dot_i| [rad/s].
    max_weight_norm : float
        Largest Frobenius norm of the FAT weights [-].
    final_speed : float
        Shell centre speed at the end [m/s].

    """

    final_position_error: float
    rms_tracking_error: float
    max_tracking_error: float
    peak_torque: float
    saturated_fraction: float
    max_lean: float
    max_q_dot: float
    max_weight_norm: float
    final_speed: float


@dataclass(frozen=True)
class ClosedLoopResult:
    """
    Time histories of a closed-loop run, sampled at the control instants t_k.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Control instants [s].
    state : ndarray, shape (N, 13)
        True plant state at t_k (layout in ``core/model.py``).
    measured : ndarray, shape (N, 13)
        Measurement the controller used at t_k.
    torque : ndarray, shape (N, 2)
        Torque commanded over [t_k, t_k+1) [N m] (applied as it is unless an actuator
        limits it: ``limited``).
    reference : ndarray, shape (N, 13)
        Reference state at t_k.
    position_error : ndarray, shape (N, 2)
        True position minus reference [m].
    lean_error : ndarray, shape (N, 2)
        Controller's lean error (floor axes x, y) [rad].
    disturbance_estimate : ndarray, shape (N, 4)
        FAT estimate (shell acceleration x, y; lean acceleration x, y) [rad/s^2].
    weight_norm : ndarray, shape (N,)
        Frobenius norm of the FAT weights.
    saturated : ndarray of bool, shape (N,)
        Torque clipped at t_k.
    lean : ndarray, shape (N,)
        Pendulum angle from the floor vertical [rad].
    limited : ndarray of int, shape (N,)
        Plant steps of [t_k, t_k+1) in which the actuator changed the command (zeros
        without an actuator).

    """

    t: FloatArray
    state: FloatArray
    measured: FloatArray
    torque: FloatArray
    reference: FloatArray
    position_error: FloatArray
    lean_error: FloatArray
    disturbance_estimate: FloatArray
    weight_norm: FloatArray
    saturated: NDArray[np.bool_]
    lean: FloatArray
    limited: NDArray[np.int64]

    @property
    def tracking_error(self) -> FloatArray:
        """Return |p - p_ref| (N,) [m]."""
        return np.hypot(self.position_error[:, 0], self.position_error[:, 1])

    def metrics(self, radius: float) -> TrackingMetrics:
        """
        Summarise the run.

        Parameters
        ----------
        radius : float
            Shell radius R [m] (centre speed = R |omega_xy|).

        Returns
        -------
        TrackingMetrics

        """
        err = self.tracking_error
        w = self.state[-1, 6:8]
        return TrackingMetrics(
            final_position_error=float(err[-1]),
            rms_tracking_error=float(np.sqrt(np.mean(err ** 2))),
            max_tracking_error=float(np.max(err)),
            peak_torque=float(np.max(np.abs(self.torque))),
            saturated_fraction=float(np.mean(self.saturated)),
            max_lean=float(np.max(self.lean)),
            max_q_dot=float(np.max(np.abs(self.state[:, 11:13]))),
            max_weight_norm=float(np.max(self.weight_norm)),
            final_speed=float(radius * math.hypot(w[0], w[1])))


def _pendulum_lean(x: FloatArray) -> float:
    """Angle [rad] between the pendulum body axis and the floor's downward vertical."""
    e_p = pendulum_axis(x[QUAT], x[Q])
    return math.acos(max(-1.0, min(1.0, -float(e_p[2]))))


def _reference_state(sample: ReferenceLike) -> FloatArray:
    return np.concatenate([np.asarray(sample.position, dtype=float),
                           np.asarray(sample.quaternion, dtype=float),
                           np.asarray(sample.omega, dtype=float),
                           np.asarray(sample.q, dtype=float),
                           np.asarray(sample.q_dot, dtype=float)])


class ClosedLoop:
    """
    Incremental closed loop: one :meth:`step` is one control period.

    Parameters
    ----------
    trajectory : ReferenceSourceLike
        The reference (``Trajectory`` from ``plan_polyline``...).
    plant_params : SphereParams
        True parameters of the plant.
    controller_params : ControllerParams, optional
        Controller gains and its own model (default: ``ControllerParams()``).
    perturbations : Perturbations, optional
        Plant perturbations and measurement noise (default: none).
    controller_rate_hz : float
        Control rate [Hz] (200 like the controller node).
    plant_rate_hz : float
        Plant integration rate [Hz] (1000 like the plant node); an integer multiple of the
        control rate.
    seed : int
        Seed of the measurement noise.
    initial_state : array_like, shape (13,), optional
        Plant state at t = 0 (default: the reference state at t = 0).
    actuator : ActuatorParams, optional
        Gimbal motor limits of the plant (default None: ideal motors).

    Raises
    ------
    ParameterError
        Rates not positive or not an integer ratio.

    """

    def __init__(self, trajectory: ReferenceSourceLike, plant_params: SphereParams,
                 controller_params: Optional[ControllerParams] = None,
                 perturbations: Optional[Perturbations] = None,
                 controller_rate_hz: float = 200.0, plant_rate_hz: float = 1000.0,
                 seed: int = 0, initial_state: Optional[FloatArray] = None,
                 actuator: Optional[ActuatorParams] = None) -> None:
        if not (controller_rate_hz > 0.0 and plant_rate_hz > 0.0):
            raise ParameterError('rates must be positive')
        ratio = plant_rate_hz / controller_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ParameterError(f'plant_rate_hz / controller_rate_hz = {ratio:g} must be a '
                                 f'positive integer')
        self.trajectory = trajectory
        self.controller = FatTrackingController(controller_params)
        self.plant = SpherePlant(plant_params, perturbations, dt=1.0 / plant_rate_hz, seed=seed,
                                 actuator=actuator)
        self.control_dt = 1.0 / controller_rate_hz
        self.plant_dt = 1.0 / plant_rate_hz
        self.substeps = int(round(ratio))
        self._initial = initial_state
        self._k = 0
        self.reset()

    @property
    def time(self) -> float:
        """Return the time [s] of the next control instant."""
        return self._k * self.control_dt

    def reset(self) -> None:
        """Restart at t = 0: plant at the initial state, controller adaptive state cleared."""
        x0 = (_reference_state(self.trajectory.sample(0.0)) if self._initial is None
              else np.asarray(self._initial, dtype=float))
        if x0.shape != (STATE_SIZE,):
            raise InvalidInputError(f'initial_state must have shape ({STATE_SIZE},)')
        self.plant.reset(x0, t=0.0)
        self.controller.reset()
        self._k = 0

    def step(self) -> tuple[float, FloatArray, FloatArray, FloatArray, ReferenceLike,
                            ControllerDiagnostics]:
        """
        Run one control period.

        Returns
        -------
        t : float
            Control instant [s].
        state : ndarray, shape (13,)
            True state at t.
        measured : ndarray, shape (13,)
            Measurement used at t.
        torque : ndarray, shape (2,)
            Torque held over [t, t + control_dt) [N m].
        reference : ReferenceLike
            Reference sample the controller used (at ``controller.reference_time(t, dt)``).
        diagnostics : ControllerDiagnostics

        Raises
        ------
        SimulationError
            The plant blew up.

        """
        t = self._k * self.control_dt
        state = self.plant.state
        measured = self.plant.measure()
        ref = self.trajectory.sample(self.controller.reference_time(t, self.control_dt))
        tau, diag = self.controller.update(t, self.control_dt, measured, ref)
        self.plant.step(t, self.control_dt, tau)   # substeps RK4 steps of plant_dt, one call
        self._k += 1
        return t, state, measured, tau, ref, diag

    def run(self, t_end: float) -> ClosedLoopResult:
        """
        Step until the control instant reaches ``t_end`` (inclusive) and collect histories.

        Parameters
        ----------
        t_end : float
            End time [s] (from the current time).

        Returns
        -------
        ClosedLoopResult

        """
        n = int(math.floor((t_end - self.time) / self.control_dt + 1e-9)) + 1
        if n < 1:
            raise InvalidInputError(f't_end = {t_end!r} s is before the current time')
        ts = np.empty(n)
        xs = np.empty((n, STATE_SIZE))
        ys = np.empty((n, STATE_SIZE))
        taus = np.empty((n, 2))
        refs = np.empty((n, STATE_SIZE))
        lean_err = np.empty((n, 2))
        dist = np.empty((n, 4))
        wn = np.empty(n)
        sat = np.empty(n, dtype=bool)
        lean = np.empty(n)
        limited = np.empty(n, dtype=np.int64)
        for i in range(n):
            t, x, y, tau, ref, diag = self.step()
            ts[i] = t
            xs[i] = x
            ys[i] = y
            taus[i] = tau
            # the controller's sample is at the hold's midpoint; errors are reported at t
            at_t = ref if self.controller.reference_time(t, self.control_dt) == t \
                else self.trajectory.sample(t)
            refs[i] = _reference_state(at_t)
            lean_err[i] = diag.lean_error
            dist[i] = diag.disturbance_estimate
            wn[i] = diag.weight_norm
            sat[i] = diag.saturated
            lean[i] = _pendulum_lean(x)
            limited[i] = self.plant.limited_substeps
        return ClosedLoopResult(t=ts, state=xs, measured=ys, torque=taus, reference=refs,
                                position_error=xs[:, 0:2] - refs[:, 0:2], lean_error=lean_err,
                                disturbance_estimate=dist, weight_norm=wn, saturated=sat,
                                lean=lean, limited=limited)


def run_closed_loop(trajectory: ReferenceSourceLike, plant_params: SphereParams,
                    model_params: Optional[SphereParams] = None,
                    perturbations: Optional[Perturbations] = None,
                    controller_params: Optional[ControllerParams] = None,
                    t_end: Optional[float] = None, controller_rate_hz: float = 200.0,
                    plant_rate_hz: float = 1000.0, seed: int = 0,
                    settle_s: float = 3.0,
                    initial_state: Optional[FloatArray] = None,
                    actuator: Optional[ActuatorParams] = None) -> ClosedLoopResult:
    """
    Run reference -> controller -> plant from t = 0 to ``t_end`` and return the histories.

    Parameters
    ----------
    trajectory : ReferenceSourceLike
        The reference.
    plant_params : SphereParams
        True plant parameters.
    model_params : SphereParams, optional
        The controller's model; overrides ``controller_params.model`` when given.
    perturbations : Perturbations, optional
        Plant perturbations and measurement noise.
    controller_params : ControllerParams, optional
        Controller parameters (default ``ControllerParams()``).
    t_end : float, optional
        End time [s]; default ``trajectory.duration + settle_s``.
    controller_rate_hz, plant_rate_hz : float
        Rates [Hz] (200 and 1000 like the nodes).
    seed : int
        Noise seed.
    settle_s : float
        Rest after the reference ends when ``t_end`` is not given [s].
    initial_state : array_like, shape (13,), optional
        Plant state at t = 0 (default: the reference at t = 0).
    actuator : ActuatorParams, optional
        Gimbal motor limits of the plant (default None: ideal motors).

    Returns
    -------
    ClosedLoopResult

    Raises
    ------
    SimulationError
        The plant blew up.

    """
    cp = ControllerParams() if controller_params is None else controller_params
    if model_params is not None:
        cp = replace(cp, model=model_params)
    if t_end is None:
        t_end = float(trajectory.duration) + settle_s
    loop = ClosedLoop(trajectory, plant_params, cp, perturbations, controller_rate_hz,
                      plant_rate_hz, seed, initial_state, actuator)
    return loop.run(t_end)
