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

"""Tests of the plant and the trajectory simulation (core/simulation.py)."""

import math

import numpy as np
import pytest
from ros_sphere_robot.core import dynamics as dyn
from ros_sphere_robot.core.actuator import ActuatorParams
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, SimulationError
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.perturbations import Perturbations
from ros_sphere_robot.core.simulation import simulate, SpherePlant

P = SphereParams()


def moving_state(seed=0):
    """Return a moving state with the pendulum within ~0.3 rad of hanging."""
    rng = np.random.default_rng(seed)
    rest = SphereState.at_rest(0.1, -0.2, quaternion=rng.normal(size=4)).to_array()
    while abs(rest[10]) > 0.8:  # keep the hanging direction away from the gimbal singularity
        rest = SphereState.at_rest(0.1, -0.2, quaternion=rng.normal(size=4)).to_array()
    rest[6:9] = rng.normal(size=3)
    rest[9:11] += rng.uniform(-0.3, 0.3, 2)
    rest[11:13] = rng.normal(size=2)
    return rest


def torque_law(t, x):
    return np.array([0.05 * math.sin(2.0 * t) - 0.02 * x[11], 0.03 * math.cos(3.0 * t)])


def test_rk4_is_fourth_order():
    x0 = moving_state(1)
    _, ref = simulate(P, x0, None, 1.0, 0.05, method='DOP853', rtol=1e-13, atol=1e-13)
    errors = []
    for h in (0.01, 0.005, 0.0025):
        _, xs = simulate(P, x0, None, 1.0, h)
        errors.append(np.abs(xs[-1] - ref[-1]).max())
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    for r in ratios:
        assert 13.0 < r < 19.0, f'halving the RK4 step must cut the error ~16x, got {ratios}'


def test_adaptive_methods_agree_with_fine_rk4():
    x0 = moving_state(9)
    _, dop = simulate(P, x0, None, 1.0, 0.01, method='DOP853')
    _, rk4 = simulate(P, x0, None, 1.0, 0.01, substeps=100)
    assert np.abs(dop - rk4).max() < 1e-9, 'DOP853 (tight) and RK4 at 1e-4 s must agree'
    _, radau = simulate(P, x0, None, 0.2, 0.01, method='Radau', rtol=1e-10, atol=1e-12)
    assert np.abs(radau - dop[:21]).max() < 1e-7


def test_zero_order_hold_and_plant_substeps():
    x0 = moving_state(3)
    t, xs = simulate(P, x0, torque_law, 0.5, 5e-3, substeps=5)
    plant = SpherePlant(P, dt=1e-3)
    plant.reset(x0)
    for k in range(len(t) - 1):
        x = plant.step(t[k], t[k + 1] - t[k], torque_law(t[k], plant.state))
        assert np.allclose(x, xs[k + 1], rtol=0, atol=1e-13), (
            'plant steps with 5 RK4 substeps must equal simulate(substeps=5) under ZOH')
    assert plant.time == pytest.approx(0.5)
    # adaptive ZOH: the same torque samples, integrated exactly between samples
    _, xa = simulate(P, x0, torque_law, 0.05, 5e-3, method='DOP853')
    _, xr = simulate(P, x0, torque_law, 0.05, 5e-3, substeps=50)
    assert np.abs(xa - xr).max() < 1e-9


def test_compiled_trajectory_loop_equals_the_per_sample_loop():
    # constant torque runs in one compiled loop; a callable is sampled per interval in Python
    x0 = moving_state(8)
    tau = np.array([0.01, -0.005])
    _, fast = simulate(P, x0, tau, 0.3, 2e-3, substeps=2)
    _, slow = simulate(P, x0, lambda t, x: tau, 0.3, 2e-3, substeps=2)
    assert np.array_equal(fast, slow)


def test_quaternion_stays_unit_and_sample_times():
    t, xs = simulate(P, moving_state(4), [0.01, -0.02], 2.0005, 1e-3)
    assert t[-1] == 2.0005 and len(t) == 2002 and t[0] == 0.0
    norms = np.linalg.norm(xs[:, 2:6], axis=1)
    assert np.abs(norms - 1.0).max() < 1e-14
    t2, _ = simulate(P, moving_state(4), None, 1.1, 0.1, t0=1.0)
    assert np.allclose(t2, [1.0, 1.1])


def test_plant_energy_drift_with_rk4_at_1khz_is_small():
    x0 = moving_state(5)
    plant = SpherePlant(P)
    plant.reset(x0)
    e0 = dyn.energy(P, x0)
    e_rest = dyn.energy(P, SphereState.at_rest().to_array())
    for k in range(2000):
        plant.step(k * 1e-3, 1e-3, np.zeros(2))
    drift = abs(dyn.energy(P, plant.state) - e0) / (e0 - e_rest)
    assert drift < 1e-6, f'RK4 at 1 kHz: energy drift over 2 s {drift:.2e}'


def test_adaptive_plant_matches_simulate():
    x0 = moving_state(6)
    plant = SpherePlant(P, method='DOP853', rtol=1e-12, atol=1e-12)
    plant.reset(x0)
    for k in range(10):
        plant.step(0.01 * k, 0.01, [0.02, 0.0])
    _, xs = simulate(P, x0, [0.02, 0.0], 0.1, 0.01, method='DOP853')
    assert np.abs(plant.state - xs[-1]).max() < 1e-10


def test_adaptive_plant_applies_the_actuator_per_substep_like_rk4():
    # A driving torque beyond the torque-speed line: both integrators limit it every 1 ms with
    # the rates at the substep's start, so they differ only by the RK4 error.
    act = ActuatorParams(stall_torque=0.5, no_load_speed=10.0, rate_limit=20.0)
    x0 = moving_state(6)
    x0[11:13] = (4.0, -3.0)
    rk4 = SpherePlant(P, actuator=act)
    dop = SpherePlant(P, method='DOP853', rtol=1e-12, atol=1e-12, actuator=act)
    for plant in (rk4, dop):
        plant.reset(x0)
        for k in range(20):
            plant.step(0.005 * k, 0.005, [2.0, -2.0])
        assert plant.limited_substeps == 5
    np.testing.assert_allclose(dop.applied_torque, rk4.applied_torque, rtol=0, atol=1e-9)
    assert np.abs(dop.state - rk4.state).max() < 1e-8
    ideal = SpherePlant(P, method='DOP853', rtol=1e-12, atol=1e-12)
    ideal.reset(x0)
    for k in range(20):
        ideal.step(0.005 * k, 0.005, [2.0, -2.0])
    assert np.abs(ideal.state - dop.state).max() > 1e-2, 'the limit changes the motion'


def test_blow_up_raises_and_plant_keeps_last_good_state():
    plant = SpherePlant(P, q_dot_max=50.0)
    plant.reset(SphereState.at_rest())
    good = None
    with pytest.raises(SimulationError, match=r'q_dot\| exceeded'):
        for k in range(1000):
            good = plant.state
            t_good = plant.time
            plant.step(k * 1e-3, 1e-3, [5.0, 0.0])
    assert good is not None and np.array_equal(plant.state, good)
    assert plant.time == t_good
    with pytest.raises(SimulationError, match='simulation failed'):
        simulate(P, SphereState.at_rest(), [5.0, 0.0], 1.0, 1e-3, q_dot_max=50.0)
    # an absurd (finite) torque overflows the state to Inf within the first step
    plant.reset(SphereState.at_rest())
    with pytest.raises(SimulationError, match='non-finite'):
        plant.step(0.0, 1e-3, [1e300, 0.0])
    assert np.array_equal(plant.state, SphereState.at_rest().to_array())
    # at the gimbal singularity (|cos q2| < 1e-4) the model is not defined
    x = SphereState(q=np.array([0.0, 0.5 * math.pi - 5e-5])).to_array()
    with pytest.raises(InvalidInputError, match='gimbal singularity'):
        simulate(P, x, None, 0.1, 1e-3)
    with pytest.raises(InvalidInputError, match='gimbal singularity'):
        plant.reset(x)


def test_bad_arguments():
    plant = SpherePlant(P)
    with pytest.raises(InvalidInputError, match='tau'):
        plant.step(0.0, 1e-3, [np.nan, 0.0])
    with pytest.raises(InvalidInputError, match='tau'):
        plant.step(0.0, 1e-3, [0.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match='dt'):
        plant.step(0.0, 0.0, [0.0, 0.0])
    with pytest.raises(ParameterError, match='method'):
        SpherePlant(P, method='euler')
    with pytest.raises(ParameterError, match='dt'):
        SpherePlant(P, dt=-1.0)
    with pytest.raises(ParameterError, match='perturbations'):
        SpherePlant(P, perturbations={'slope': 0.1})
    with pytest.raises(InvalidInputError):
        plant.reset(np.zeros(13))
    with pytest.raises(ParameterError, match='zoh'):
        simulate(P, SphereState(), torque_law, 1.0, 1e-3, zoh=False)
    with pytest.raises(InvalidInputError, match='torque'):
        simulate(P, SphereState(), lambda t, x: [np.inf, 0.0], 1.0, 1e-3)


def test_reset_and_measure_without_noise():
    plant = SpherePlant(P, perturbations=Perturbations())
    x0 = moving_state(7)
    out = plant.reset(SphereState.from_array(x0), t=2.0)
    assert np.allclose(out, x0) and plant.time == 2.0
    assert np.array_equal(plant.measure(), plant.state)
    plant.reset()
    assert np.array_equal(plant.state, SphereState.at_rest().to_array())
