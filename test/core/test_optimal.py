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

"""Minimum-effort baseline: optimality versus the planner, agreement of the two methods."""

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.optimal import solve_minimum_effort
from ros_sphere_robot.core.planner import GeometricPhasePlanner
from ros_sphere_robot.core.reduced import CartPole, HoopPendulum, PlanarBallbot
from scipy.integrate import solve_ivp

HOOP = HoopPendulum.from_sphere(SphereParams())
CART = CartPole()
BOT = PlanarBallbot()


def _ratio(system, T, frac, shape='beta44'):
    planner = GeometricPhasePlanner(system, shape=shape)
    phi = frac * planner.reach(T).phi_max
    gp = planner.plan(phi, T)
    assert gp.shape == shape
    # Seeded by the planner's swing (a feasible point): the fastest start; the linear seed
    # reaches the same optimum (docs/tables.md) but needs more iterations near the reach.
    opt = solve_minimum_effort(system, phi, T, seed='planner')
    return gp.cost / opt.cost, gp, opt


@pytest.mark.parametrize('system', [HOOP, CART, BOT], ids=['hoop', 'cart-pole', 'ballbot'])
@pytest.mark.parametrize('T', [0.5, 1.0, 2.0])
def test_planner_cost_is_never_below_the_optimum(system, T):
    """J_gp >= J_opt: the planner's swing is one feasible candidate of the same problem."""
    for frac in (0.1, 0.5, 0.9):
        ratio, gp, opt = _ratio(system, T, frac)
        assert ratio >= 1.0 - 1e-9, (
            f'{system.name} T={T} {frac:.0%} of reach: J_gp/J_opt = {ratio:.9f} < 1 would '
            f'mean the optimiser missed the optimum')
        assert opt.phi_error < 1e-9


@pytest.mark.parametrize('system', [HOOP, CART, BOT], ids=['hoop', 'cart-pole', 'ballbot'])
@pytest.mark.parametrize('T', [0.5, 1.0, 2.0])
def test_optimised_swing_is_within_one_percent_up_to_70_percent_of_the_reach(system, T):
    """The brief's bound J_gp / J_opt <= 1.01 up to 70 % of the reach: the optimised swing."""
    for frac in (0.05, 0.3, 0.5, 0.7):
        ratio, gp, opt = _ratio(system, T, frac, 'optimised')
        assert 1.0 - 1e-9 <= ratio <= 1.01, (
            f'{system.name} T={T} {frac:.0%}: J_gp/J_opt = {ratio:.6f}')
        # never above the B(4, 4) swing of the same move
        assert gp.cost <= GeometricPhasePlanner(system).plan(gp.phi_des, T).cost
    ratio, _, _ = _ratio(system, T, 0.9, 'optimised')
    assert ratio >= 1.0 - 1e-9, 'J_gp >= J_opt near the reach too'


# The B(4, 4) swing alone: bounds at 70 % of the reach (measured J_gp/J_opt in brackets,
# docs/tables.md). "<= 1.01 up to 70 %" holds for the hoop with T >= 1 s and for the
# cart-pole; the short hoop swing (T = 0.5 s: pendulum past 65 deg) and the unstable ballbot
# are less optimal, as THESIS_NOTES Sec. 3 also reports (1.004-1.024 at 70 %; ballbot
# <= 1.06). The optimised swing (above) meets 1.01 everywhere.
@pytest.mark.parametrize('system, T, bound', [
    (HOOP, 1.0, 1.01),    # [1.0055]
    (HOOP, 2.0, 1.01),    # [1.0046]
    (HOOP, 0.5, 1.025),   # [1.0242]
    (CART, 0.5, 1.01),    # [1.0063]
    (CART, 2.0, 1.01),    # [1.0037]
    (BOT, 2.0, 1.012),    # [1.0109]
    (BOT, 1.0, 1.035),    # [1.0341]
], ids=['hoop-1s', 'hoop-2s', 'hoop-0.5s', 'cart-0.5s', 'cart-2s', 'bot-2s', 'bot-1s'])
def test_near_optimality_up_to_70_percent_of_the_reach(system, T, bound):
    for frac in (0.3, 0.7):
        ratio, _, _ = _ratio(system, T, frac)
        assert ratio <= bound, f'{system.name} T={T} {frac:.0%}: J_gp/J_opt = {ratio:.5f}'
    ratio, _, _ = _ratio(system, T, 0.05)
    assert ratio <= 1.0 + 2e-3, 'small moves: the planner is (nearly) the linear optimum'


def test_ratio_is_one_for_small_moves_of_the_hoop():
    for T in (0.5, 1.0, 2.0):
        ratio, _, _ = _ratio(HOOP, T, 0.3)
        assert ratio < 1.0005, f'~1.000 up to 30 % of the reach (T={T}): {ratio:.6f}'
    planner = GeometricPhasePlanner(HOOP)
    phi = 1e-3
    opt = solve_minimum_effort(HOOP, phi, 1.0)
    j_lin = 50400 * phi**2 / (HOOP.a**2 * 1.0**7)
    assert opt.cost == pytest.approx(j_lin, rel=1e-6), 'J_opt -> J_lin of (2.31)-(2.34)'
    assert planner.plan(phi, 1.0).cost == pytest.approx(opt.cost, rel=1e-6)


@pytest.mark.parametrize('system, T, frac', [(HOOP, 2.0, 0.5), (CART, 1.0, 0.3)],
                         ids=['hoop', 'cart-pole'])
def test_direct_and_pontryagin_agree(system, T, frac):
    """Two independent methods (pseudospectral NLP, Pontryagin BVP) find the same optimum."""
    phi = frac * GeometricPhasePlanner(system).reach(T).phi_max
    direct = solve_minimum_effort(system, phi, T, method='direct')
    bvp = solve_minimum_effort(system, phi, T, method='pontryagin', tol=1e-6)
    assert bvp.cost == pytest.approx(direct.cost, rel=1e-6)
    t = np.linspace(0.0, T, 41)
    np.testing.assert_allclose(bvp.base(t)[0], direct.base(t)[0], rtol=0,
                               atol=1e-5 * np.max(np.abs(direct.base(t)[0])),
                               err_msg='the same optimal base motion')


@pytest.mark.parametrize('system', [HOOP, CART, BOT], ids=['hoop', 'cart-pole', 'ballbot'])
def test_optimal_motion_meets_the_boundary_conditions(system):
    T = 1.0
    phi = 0.6 * GeometricPhasePlanner(system).reach(T).phi_max
    opt = solve_minimum_effort(system, phi, T, seed='linear')
    assert opt.seed == 'linear', 'the baseline converges from the linear solution here'
    th, thd, _ = opt.base(np.array([0.0, T]))
    np.testing.assert_allclose(np.concatenate([th, thd]), 0.0, atol=1e-12,
                               err_msg='theta, theta_dot vanish at both ends')

    def rhs(t, y):
        a, b, c = opt.base(t)
        return [y[1], float(system.fibre_acceleration(a, b, c))]

    sol = solve_ivp(rhs, (0.0, T), [0.0, 0.0], method='DOP853', rtol=1e-12, atol=1e-12)
    assert sol.y[0, -1] == pytest.approx(phi, abs=1e-8), 'phi(T) = phi_des (independent ODE)'
    assert abs(sol.y[1, -1]) < 1e-8, 'phi_dot(T) = 0'
    x, w = np.polynomial.legendre.leggauss(60)
    u = opt.base(0.5 * T * (x + 1.0))[2]
    assert opt.cost == pytest.approx(0.25 * T * np.sum(w * u**2), rel=1e-10), 'J = 1/2 int u^2'


def test_degree_convergence():
    phi = 0.7 * GeometricPhasePlanner(HOOP).reach(1.0).phi_max
    j = [solve_minimum_effort(HOOP, phi, 1.0, degree=d).cost for d in (12, 20, 28)]
    assert j[0] >= j[1] - 1e-12 >= j[2] - 2e-12, 'a richer family can only lower the optimum'
    assert abs(j[1] / j[2] - 1.0) < 1e-8, 'spectral convergence'


def test_input_validation():
    with pytest.raises(ParameterError):
        solve_minimum_effort(HOOP, 1.0, 1.0, method='shooting')
    with pytest.raises(ParameterError):
        solve_minimum_effort(HOOP, 1.0, 1.0, degree=1)
    with pytest.raises(InvalidInputError):
        solve_minimum_effort(HOOP, float('nan'), 1.0)
    with pytest.raises(InvalidInputError):
        solve_minimum_effort(HOOP, 1.0, 0.0)
