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

"""Closed-loop simulation: RK4 with held input, angle wrapping, checks, run metrics."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, SimulationError
from ros_sphere_robot.core.fat import FatParams
from ros_sphere_robot.core.nonsquare.controller import FatNonSquareController
from ros_sphere_robot.core.nonsquare.design import NonSquareParams
from ros_sphere_robot.core.nonsquare.nominal import PolarGains, PolarNominal
from ros_sphere_robot.core.nonsquare.simulation import (convergence_time, residual_error,
                                                        simulate, SimulationResult)
from ros_sphere_robot.core.nonsquare.systems import DoubleIntegrator, Unicycle
import scipy.linalg


def _nominal(system):
    return FatNonSquareController.linear(system, NonSquareParams(fat=FatParams(enabled=False)))


def test_nominal_double_integrator_run_matches_the_exact_sampled_loop():
    """RK4 is exact to O(h^5) per step on the linear plant; held input: x+ = Ad x + Bd u."""
    di = DoubleIntegrator()
    ctrl = _nominal(di)
    dt = 0.01
    run = simulate(di, ctrl, [1.0, -0.5], 2.0, dt)
    assert run.t.shape == (201,) and run.x.shape == (201, 2) and run.u.shape == (200, 1)
    assert run.estimate.shape == (200, 1) and run.weight_norm.shape == (201,)
    np.testing.assert_array_equal(run.disturbance, 0.0)
    np.testing.assert_array_equal(run.estimate, 0.0)
    A, B = di.linearisation()
    K = ctrl.nominal.weights.K
    big = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, 3))]]) * dt)
    Ad, Bd = big[:2, :2], big[:2, 2:]
    x = np.array([1.0, -0.5])
    for i in range(200):
        np.testing.assert_allclose(run.u[i], -K @ x, rtol=1e-12, atol=1e-14)
        x = Ad @ x + Bd @ (-K @ x)
    np.testing.assert_allclose(run.x[-1], x, rtol=0, atol=1e-9)
    v = 0.5 * run.x[:-1] @ ctrl.nominal.weights.P * run.x[:-1]
    np.testing.assert_allclose(run.lyapunov, v.sum(axis=1), rtol=1e-12)


def test_disturbance_is_applied_and_recorded():
    di = DoubleIntegrator()
    run = simulate(di, _nominal(di), [0.0, 0.0], 0.5, 0.01, disturbance=lambda t: [0.2 + t])
    np.testing.assert_allclose(run.disturbance[:, 0], 0.2 + run.t[:-1], rtol=1e-15)
    assert run.x[-1, 1] > 0.0, 'a positive push from rest'


def test_heading_is_wrapped_and_bad_inputs_are_refused():
    un = Unicycle()
    fat = FatParams(enabled=False)
    ctrl = FatNonSquareController(un, PolarNominal(PolarGains()), NonSquareParams(fat=fat))
    run = simulate(un, ctrl, [1.0, 1.0, math.pi - 0.01], 3.0, 0.01)
    assert np.all(run.x[:, 2] >= -math.pi) and np.all(run.x[:, 2] < math.pi)
    di = DoubleIntegrator()
    for x0, duration, dt in (([1.0], 1.0, 0.01), ([np.nan, 0.0], 1.0, 0.01),
                             ([0.0, 0.0], 0.0, 0.01), ([0.0, 0.0], 1.0, -0.01),
                             ([0.0, 0.0], math.inf, 0.01)):
        with pytest.raises(InvalidInputError):
            simulate(di, _nominal(di), x0, duration, dt)
    with pytest.raises(SimulationError, match='non-finite'), np.errstate(invalid='ignore'):
        simulate(di, _nominal(di), [0.0, 0.0], 1.0, 0.01, disturbance=lambda t: [math.inf])


def _result(t, x):
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    n = t.size - 1
    return SimulationResult(t=t, x=x, u=np.zeros((n, 1)), disturbance=np.zeros((n, 1)),
                            estimate=np.zeros((n, 1)), weight_norm=np.zeros(n + 1),
                            lyapunov=np.zeros(n))


def test_run_metrics():
    t = np.arange(11.0)
    x = np.column_stack([np.array([5, 4, 3, 2, 1, 0.5, 0.05, 0.2, 0.01, 0.0, 0.0]),
                         np.zeros(11)])
    run = _result(t, x)
    assert convergence_time(run, 0.1) == 8.0, 'stays below 0.1 from t = 8 s (0.2 at 7 s)'
    assert convergence_time(run, 10.0) == 0.0, 'below from the start'
    assert convergence_time(_result(t, x[::-1]), 0.1) == math.inf, 'above at the end'
    assert residual_error(run, 2.0) == pytest.approx(math.sqrt(0.01**2 / 3), rel=1e-12)
    assert residual_error(run, 2.0, columns=slice(1, 2)) == 0.0
    assert convergence_time(run, 0.1, columns=slice(1, 2)) == 0.0
