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

"""Geometric-phase planner: accuracy, linear limit, reach, first branch, optimised swing."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from ros_sphere_robot.core import _planner_kernels as _kernels
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, UnreachableError
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.planner.geometric_phase import GeometricPhasePlanner
from ros_sphere_robot.core.planner.quadrature import _GRAM, _HB, _HW_PHI
from ros_sphere_robot.core.planner.swing import N_BASIS
from ros_sphere_robot.core.reduced import CartPole, HoopPendulum

from .common import HOOP, IDS, integrate_fibre as _integrate, SYSTEMS


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
@pytest.mark.parametrize('duration', [0.5, 1.0, 2.0])
def test_phi_end_and_rest_over_a_grid_inside_the_reach(system, duration):
    planner = GeometricPhasePlanner(system)
    reach = planner.reach(duration).phi_max
    for frac in (-0.95, -0.4, 0.02, 0.3, 0.7, 0.999):
        phi_des = frac * reach
        plan = planner.plan(phi_des, duration)
        assert abs(plan.phi_end - phi_des) <= 1e-9 * max(1.0, abs(phi_des)), 'phi(T) by quad'
        assert abs(plan.phi_dot_end) <= 1e-9 * max(1.0, abs(phi_des)), 'phi_dot(T) = 0'
        phi, phi_dot = _integrate(plan, [duration])
        assert abs(phi[-1] - phi_des) <= 1e-9 * max(1.0, abs(phi_des)), (
            f'{system.name}: independent ODE gives phi(T) - phi_des = {phi[-1] - phi_des:.2e}')
        assert abs(phi_dot[-1]) <= 1e-9 * max(1.0, abs(phi_des)), 'ends at rest'


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_small_moves_equal_the_linear_closed_form(system):
    """(2.33)-(2.34): theta = (phi_des/a) B_ddot, phi = phi_des B + (b/a) phi_des B_ddot."""
    planner = GeometricPhasePlanner(system)
    T = 1.0
    phi_des = 1e-4 * planner.reach(T).phi_max
    plan = planner.plan(phi_des, T)
    theta_lin = planner.linear_plan_amplitude(phi_des, T)
    assert plan.theta_m == pytest.approx(theta_lin, rel=1e-6), 'theta_m -> 7.5132 phi/(a T^2)'
    t = np.linspace(0.0, T, 101)
    x = t / T
    B = x**4 * (20 * x**3 - 70 * x**2 + 84 * x - 35) * -1.0
    B_ddot = 420 * x**2 * (1 - x)**2 * (1 - 2 * x) / T**2
    smp = plan.sample(t)
    np.testing.assert_allclose(smp.theta, phi_des / system.a * B_ddot, rtol=0,
                               atol=1e-6 * abs(plan.theta_m), err_msg='(2.34)')
    np.testing.assert_allclose(smp.phi, phi_des * B + system.b / system.a * B_ddot * phi_des,
                               rtol=0, atol=1e-6 * abs(phi_des), err_msg='(2.33)')
    j_lin = 50400 * phi_des**2 / (system.a**2 * T**7)
    assert plan.cost == pytest.approx(j_lin, rel=1e-6), 'J_lin = 50400 phi^2 / (a^2 T^7)'


def test_hoop_reach_matches_the_notes():
    planner = GeometricPhasePlanner(HOOP)
    for T, expected in ((0.5, 0.97), (1.0, 3.29), (2.0, 13.07), (4.0, 52.2)):
        reach = planner.reach(T)
        assert reach.phi_max == pytest.approx(expected, rel=5e-3), f'phi_max({T} s)'
        assert not reach.capped, 'the hoop reach is a true maximum (pendulum past ~100 deg)'
        assert 1.7 < reach.theta_m < 3.1
    assert planner.reach(8.0).phi_max / 64.0 == pytest.approx(3.26, rel=1e-2), '~3.26 T^2'


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_root_is_on_the_first_rising_branch(system):
    planner = GeometricPhasePlanner(system)
    T = 1.0
    reach = planner.reach(T)
    for frac in (0.5, 0.9, 0.999):
        phi_des = frac * reach.phi_max
        m = planner.solve_amplitude(phi_des, T)
        assert abs(m) <= reach.theta_m + 1e-12, 'the smallest amplitude reaching phi_des'
        phases = planner.phase(np.linspace(0.0, m, 400), T)
        assert np.all(np.diff(phases) > 0) if phi_des > 0 else np.all(np.diff(phases) < 0), (
            '|phi(T)| rises monotonically from 0 up to the chosen amplitude')
    # Beyond the first maximum the hoop curve falls: the second (falling-branch) root exists
    # but must not be returned.
    if not reach.capped:
        m_far = reach.theta_m + 0.3
        phi_far = float(planner.phase(math.copysign(m_far, planner.phase(reach.theta_m, T)
                                                    * system.a), T))
        assert abs(phi_far) < reach.phi_max
        m = planner.solve_amplitude(phi_far, T)
        assert abs(m) < reach.theta_m, 'first branch, not the falling one'


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_phi_dot_end_vanishes_for_any_amplitude(system):
    """Parity: F odd in (theta, u), even in theta_dot, s odd about T/2 => phi_dot(T) = 0."""
    planner = GeometricPhasePlanner(system)
    rng = np.random.default_rng(4)
    for m in rng.uniform(-planner.amplitude_cap, planner.amplitude_cap, 5):
        plan = planner._build(0.0, 0.8, float(m))
        assert abs(plan.phi_dot_end) < 1e-10 * max(1.0, abs(plan.phi_end))


def test_beyond_reach_error_states_reach_and_shortest_duration():
    planner = GeometricPhasePlanner(HOOP)
    with pytest.raises(UnreachableError) as info:
        planner.plan(5.0, 1.0)
    msg = str(info.value)
    t_min = planner.shortest_duration(5.0)
    assert '3.29' in msg, f'the message states the reach: {msg}'
    assert f'{t_min:.6g}' in msg, f'the message states the shortest duration: {msg}'
    assert planner.reach(t_min).phi_max == pytest.approx(5.0, rel=1e-8)
    plan = planner.plan(5.0, t_min)
    assert plan.phi_end == pytest.approx(5.0, abs=1e-9)
    with pytest.raises(UnreachableError):
        planner.plan(5.0, 0.99 * t_min)
    assert isinstance(info.value, ValueError), 'UnreachableError is a ValueError'


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
def test_cost_is_half_the_integral_of_u_squared(system):
    planner = GeometricPhasePlanner(system)
    plan = planner.plan(0.5 * planner.reach(1.0).phi_max, 1.0)
    x, w = np.polynomial.legendre.leggauss(40)
    t = 0.5 * (x + 1.0)
    u = plan.sample(t).theta_ddot
    assert plan.cost == pytest.approx(0.5 * np.sum(0.5 * w * u**2), rel=1e-12), '(2.30)'


def test_input_validation():
    planner = GeometricPhasePlanner(HOOP)
    for bad in ((math.nan, 1.0), (1.0, 0.0), (1.0, -1.0), (1.0, math.inf)):
        with pytest.raises(InvalidInputError):
            planner.plan(*bad)
    with pytest.raises(InvalidInputError):
        GeometricPhasePlanner(CartPole(), amplitude_cap=2.0)
    zero = planner.plan(0.0, 1.0)
    assert zero.theta_m == 0.0 and zero.cost == 0.0
    np.testing.assert_array_equal(zero.sample(np.linspace(0, 1, 5)).phi, 0.0)


class _NoParity(HoopPendulum):
    """A hoop with an extra fibre term even in theta: phi_dot(T) = 0.1 int theta^2 != 0."""

    def fibre_jet(self, theta, theta_dot, u):
        F, F_th, F_thd, F_u = super().fibre_jet(theta, theta_dot, u)
        th = np.asarray(theta, dtype=float)
        return F + 0.1 * th**2, F_th + 0.2 * th, F_thd, F_u


def test_a_system_without_the_parity_is_refused():
    with pytest.raises(ParameterError, match='odd in'):
        GeometricPhasePlanner(_NoParity()).plan(0.5, 1.0)


@pytest.mark.parametrize('system', SYSTEMS, ids=IDS)
@pytest.mark.parametrize('duration', [0.5, 1.0, 2.0])
def test_optimised_swing_is_exact_at_rest_and_cheaper(system, duration):
    beta = GeometricPhasePlanner(system)
    opt = GeometricPhasePlanner(system, shape='optimised')
    reach = beta.reach(duration).phi_max
    for frac in (-0.9, -0.3, 0.05, 0.5, 0.7, 0.95):
        phi_des = frac * reach
        plan = opt.plan(phi_des, duration)
        ref = beta.plan(phi_des, duration)
        assert plan.shape == 'optimised', f'{system.name} {frac}: fell back to B(4, 4)'
        assert abs(plan.phi_end - phi_des) <= 1e-9 * max(1.0, abs(phi_des))
        assert abs(plan.phi_dot_end) <= 1e-9 * max(1.0, abs(phi_des))
        phi, phi_dot = _integrate(plan, [duration])
        assert abs(phi[-1] - phi_des) <= 1e-9 * max(1.0, abs(phi_des)), 'independent ODE'
        assert abs(phi_dot[-1]) <= 1e-9 * max(1.0, abs(phi_des)), 'ends at rest'
        assert plan.cost <= ref.cost, 'never more effort than the B(4, 4) swing'
        x, w = np.polynomial.legendre.leggauss(40)
        u = plan.sample(0.5 * duration * (x + 1.0)).theta_ddot
        assert plan.cost == pytest.approx(0.25 * duration * np.sum(w * u**2), rel=1e-12)
        theta = plan.sample(np.linspace(0.0, duration, 4001)).theta
        assert plan.peak_swing == pytest.approx(np.abs(theta).max(), rel=1e-6)
        first = theta[:2001]  # the first half: the second mirrors it with the opposite sign
        assert abs(first[np.argmax(np.abs(first))] - plan.theta_m) < 1e-6, 'signed peak'
        assert plan.peak_swing <= opt.amplitude_cap


def test_optimised_swing_is_stationary_on_the_constraint():
    """Moving along the constraint (phi(T) fixed) cannot lower J to first order: a KKT point."""
    opt = GeometricPhasePlanner(HOOP, shape='optimised')
    T = 0.5
    phi_des = 0.7 * opt.reach(T).phi_max
    plan = opt.plan(phi_des, T)
    c = np.array(plan.coefficients)
    grad = np.empty(N_BASIS)
    hess = np.empty((N_BASIS, N_BASIS))
    kind, par = HOOP._kernel_spec()
    g = _kernels.phase_jet(kind, par, c, T, _HB, _HW_PHI, grad, hess)
    assert g == pytest.approx(phi_des, abs=1e-12)
    # phase_jet's gradient against central differences of phi(T) itself
    for j in range(N_BASIS):
        e = np.zeros(N_BASIS)
        e[j] = 1e-6
        fd = (_kernels.phase_jet(kind, par, c + e, T, _HB, _HW_PHI, np.empty(N_BASIS), hess)
              - _kernels.phase_jet(kind, par, c - e, T, _HB, _HW_PHI, np.empty(N_BASIS),
                                   hess)) / 2e-6
        assert fd == pytest.approx(grad[j], rel=1e-6)
    dJ = _GRAM @ c / T**3
    tangent = dJ - (dJ @ grad) / (grad @ grad) * grad
    assert np.linalg.norm(tangent) <= 1e-8 * np.linalg.norm(dJ)


def test_optimised_swing_falls_back_when_the_solver_fails(monkeypatch):
    opt = GeometricPhasePlanner(HOOP, shape='optimised')
    phi = 0.7 * opt.reach(1.0).phi_max
    assert opt.plan(phi, 1.0).shape == 'optimised'

    def failing(kind, par, c0, *args):
        return 1, c0

    monkeypatch.setattr(_kernels, 'optimise_swing', failing)
    plan = opt.plan(phi, 1.0)
    assert plan.shape == 'beta44' and plan.coefficients[1:] == (0.0,) * (N_BASIS - 1)
    assert abs(plan.phi_end - phi) < 1e-9


def test_shape_validation():
    with pytest.raises(ParameterError, match='shape'):
        GeometricPhasePlanner(HOOP, shape='spline')
    with pytest.raises(ParameterError, match='shape'):
        GeometricPhasePlanner(HOOP).plan(1.0, 1.0, shape='spline')
    with pytest.raises(ParameterError, match='compiled'):
        GeometricPhasePlanner(_NoParity(), shape='optimised')
    beta = GeometricPhasePlanner(HOOP).plan(1.0, 1.0, shape='optimised')
    assert beta.shape == 'optimised', 'a per-call shape overrides the planner default'
    assert GeometricPhasePlanner(HOOP, shape='optimised').plan(0.0, 1.0).cost == 0.0


@settings(max_examples=80, deadline=None, derandomize=True, database=None)
@given(system=st.sampled_from(range(len(SYSTEMS))), duration=st.floats(0.3, 3.0),
       frac=st.floats(0.01, 0.97), sign=st.sampled_from([-1.0, 1.0]))
def test_any_move_inside_the_reach_is_exact_for_both_shapes(system, duration, frac, sign):
    """Property: either swing ends exactly at phi_des and at rest; optimised <= B(4, 4)."""
    beta = _PLANNERS[system]
    phi_des = sign * frac * beta.reach(duration).phi_max
    plain = beta.plan(phi_des, duration)
    best = _OPTIMISED[system].plan(phi_des, duration)
    for plan in (plain, best):
        assert abs(plan.phi_end - phi_des) <= 1e-9 * max(1.0, abs(phi_des))
        assert abs(plan.phi_dot_end) <= 1e-9 * max(1.0, abs(phi_des))
        assert plan.peak_swing <= beta.amplitude_cap + 1e-12
    assert best.cost <= plain.cost * (1.0 + 1e-12)
    if best.shape == 'beta44':  # a refused optimisation falls back to exactly the B(4, 4) plan
        assert best.coefficients == plain.coefficients and best.cost == plain.cost


_PLANNERS = [GeometricPhasePlanner(s) for s in SYSTEMS]
_OPTIMISED = [GeometricPhasePlanner(s, shape='optimised') for s in SYSTEMS]


class _NumpyHoop(HoopPendulum):
    """The same hoop, its fibre_jet redefined: the planner takes its NumPy path, no kernel."""

    def fibre_jet(self, theta, theta_dot, u):
        return super().fibre_jet(theta, theta_dot, u)


def test_numpy_path_equals_the_compiled_one():
    numpy_planner = GeometricPhasePlanner(_NumpyHoop.from_sphere(SphereParams()))
    assert numpy_planner._kernel is None
    compiled = GeometricPhasePlanner(HOOP)
    for T in (0.5, 2.0):
        reach = compiled.reach(T).phi_max
        assert numpy_planner.reach(T).phi_max == pytest.approx(reach, rel=1e-12)
        for frac in (-0.6, 0.2, 0.9):
            phi = frac * compiled.reach(T).phi_max
            a, b = numpy_planner.plan(phi, T), compiled.plan(phi, T)
            assert a.theta_m == pytest.approx(b.theta_m, rel=1e-12)
            t = np.linspace(0.0, T, 301)
            sa, sb = a.sample(t), b.sample(t)
            np.testing.assert_allclose(sa.phi, sb.phi, atol=1e-12 * max(1.0, abs(phi)))
            np.testing.assert_allclose(sa.phi_dot, sb.phi_dot, atol=1e-9 * max(1.0, abs(phi)))
            np.testing.assert_allclose(sa.theta, sb.theta, atol=1e-12)
