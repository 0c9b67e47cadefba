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

"""nonsquare_demo: the scenario catalogue converges, FAT beats the nominal laws; the CLI."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.nonsquare import residual_error
from ros_sphere_robot.tools.nonsquare_demo import scenarios

SCENARIOS = scenarios()


def _initial_states(name, seed, count=3):
    """Seeded initial conditions inside each example's documented domain."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        if name == 'double_integrator':
            out.append(rng.uniform(-2.0, 2.0, size=2))
        elif name == 'cart_pole':
            # domain of the LQR-balanced cart-pole used here: |p| <= 0.5 m, |theta| <= 0.3 rad,
            # |velocities| <= 0.3
            out.append(rng.uniform([-0.5, -0.3, -0.3, -0.3], [0.5, 0.3, 0.3, 0.3]))
        else:
            e, bearing = rng.uniform(0.5, 2.5), rng.uniform(-math.pi, math.pi)
            out.append(np.array([e * math.cos(bearing), e * math.sin(bearing),
                                 rng.uniform(-math.pi, math.pi)]))
    return out


# Final-state thresholds (Euclidean norm of the state at t = 30 s; the unicycle's heading is
# wrapped). Clean: no disturbance; disturbed: with the scenario's unknown d(t), adaptive.
CLEAN = {'double_integrator': 0.01, 'cart_pole': 0.01, 'unicycle': 0.03}
DISTURBED = {'double_integrator': 0.05, 'cart_pole': 0.05, 'unicycle': 0.03}
# Minimum ratio residual(non-adaptive) / residual(adaptive) over the last 10 s, disturbed.
RATIO = {'double_integrator': 10.0, 'cart_pole': 10.0, 'unicycle': 4.0}


@pytest.mark.parametrize('name', list(SCENARIOS), ids=list(SCENARIOS))
def test_each_case_converges_and_adaptation_beats_the_nominal_law(name):
    sc = SCENARIOS[name]
    bound = sc.controller(True).estimator.params.weight_bound
    for seed, x0 in enumerate(_initial_states(name, seed=10 + len(name))):
        clean = sc.run(x0, adaptive=True, disturbed=False)
        assert np.linalg.norm(clean.x[-1]) < CLEAN[name], (
            f'{name} from {np.round(x0, 3)}: adaptive, no disturbance, final |x| = '
            f'{np.linalg.norm(clean.x[-1]):.4f} should be below {CLEAN[name]}')
        adaptive = sc.run(x0, adaptive=True, disturbed=True)
        nominal = sc.run(x0, adaptive=False, disturbed=True)
        assert np.linalg.norm(adaptive.x[-1]) < DISTURBED[name], (
            f'{name} from {np.round(x0, 3)}: adaptive with d(t), final |x| = '
            f'{np.linalg.norm(adaptive.x[-1]):.4f} should be below {DISTURBED[name]}')
        r_ad, r_nom = residual_error(adaptive, 10.0), residual_error(nominal, 10.0)
        assert r_nom > RATIO[name] * r_ad, (
            f'{name} from {np.round(x0, 3)}: FAT should cut the residual error at least '
            f'{RATIO[name]}x: {r_ad:.4f} adaptive vs {r_nom:.4f} non-adaptive')
        for run in (clean, adaptive):
            assert run.weight_norm.max() < 0.5 * bound, (
                f'{name}: weights stay well inside the projection bound '
                f'({run.weight_norm.max():.2f} vs {bound})')


def test_demo_accepts_help(capsys):
    from ros_sphere_robot.tools.nonsquare_demo import main
    with pytest.raises(SystemExit) as exc:
        main(['--help'])
    assert exc.value.code == 0
    assert '--out' in capsys.readouterr().out


def test_catalogue_defines_three_consistent_cases():
    assert list(SCENARIOS) == ['double_integrator', 'cart_pole', 'unicycle']
    for name, sc in SCENARIOS.items():
        assert sc.name == name and sc.duration_s == 30.0 and sc.dt_s == 0.01
        n, m = sc.system.n_states, sc.system.n_inputs
        assert m < n, 'non-square: fewer inputs than states'
        assert all(len(x0) == n for x0 in sc.initial_states) and len(sc.initial_states) == 3
        assert np.shape(sc.disturbance(1.0)) == (m,)
        a, b = sc.controller(True), sc.controller(False)
        assert a is not b and a.params.fat.enabled and not b.params.fat.enabled
        assert a.params.fat.basis == 'fourier' and a.params.fat.window_s == 10.0
