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
tools.fat_scenarios: the scenario definitions, the test path, run_scenario and the CLI.

The scenarios must be what their titles and the module docstring say (one perturbation each,
against the nominal model), the test path and its plan what the docstring promises (rest at the
start and at the vertex, swing durations set by the 0.5 N m torque limit), ``run_scenario``
must hand the scenario, the adaptive flag, the base controller parameters, the seed and the
settle time to the closed loop, and ``main`` must write the metrics files in the documented
units, report a blow-up as a row of nan and refuse unknown scenarios. The closed-loop quality of
each scenario and the noise seeding are ``core/test_harness.py``'s; here the runs use a short
0.3 m plan to stay fast, and ``main`` mostly a stand-in ``run_scenario`` with known metrics.
"""

import csv
import dataclasses
import inspect
import math
import re

import numpy as np
import pytest

from ros_sphere_robot.core.controller import ControllerParams
from ros_sphere_robot.core.errors import SimulationError
from ros_sphere_robot.core.harness import TrackingMetrics
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.perturbations import (DisturbanceTorque, MeasurementNoise,
                                                 Perturbations)
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline
from ros_sphere_robot.tools import fat_scenarios as fs
from ros_sphere_robot.tools.fat_scenarios import (PATH_VERTICES, PLAN_LIMITS, run_scenario,
                                                  Scenario, scenario_trajectory, SCENARIOS,
                                                  SETTLE_S)

NAMES = ('nominal', 'mass_plus20', 'mass_minus20', 'rolling', 'slope', 'disturbance', 'noise')
BY_NAME = {s.name: s for s in SCENARIOS}
COLUMNS = ['scenario', 'controller', 'final_error_mm', 'rms_error_mm', 'max_error_mm',
           'peak_torque_nm', 'saturated_pct', 'max_lean_deg', 'max_weight_norm']
DT = 0.005   # the controller's period (200 Hz)


@pytest.fixture(scope='module')
def trajectory():
    return scenario_trajectory()


@pytest.fixture(scope='module')
def short():
    """Plan 0.3 m under the scenarios' limits (about 1 s): fast closed-loop runs."""
    return plan_polyline(SphereState.at_rest(), [[0.3, 0.0]], SphereParams(), PLAN_LIMITS)


@pytest.fixture(scope='module')
def short_runs(short):
    """Every scenario on the short plan, without adaptation, seed 0, no settling."""
    return {s.name: run_scenario(s, False, short, settle_s=0.0) for s in SCENARIOS}


# ---------------------------------------------------------------- definitions

def test_public_names():
    for name in fs.__all__:
        assert hasattr(fs, name), name
    assert set(fs.__all__) == {'Scenario', 'SCENARIOS', 'PATH_VERTICES', 'PLAN_LIMITS',
                               'scenario_trajectory', 'run_scenario', 'main'}


def test_the_documented_scenarios_in_order():
    assert tuple(s.name for s in SCENARIOS) == NAMES
    assert len({s.title for s in SCENARIOS}) == len(SCENARIOS), 'titles tell them apart'
    for s in SCENARIOS:
        assert isinstance(s, Scenario)
        assert re.fullmatch(r'[a-z0-9_]+', s.name), 'names go into file names'
        assert s.title.strip() == s.title and s.title
        assert isinstance(s.plant, SphereParams) and isinstance(s.perturbations, Perturbations)


def test_scenario_is_a_frozen_value():
    fields = [f.name for f in dataclasses.fields(Scenario)]
    assert fields == ['name', 'title', 'plant', 'perturbations']
    a = Scenario('x', 'a title', SphereParams(), Perturbations())
    assert a == Scenario('x', 'a title', SphereParams(), Perturbations())
    assert a != dataclasses.replace(a, plant=SphereParams().scaled(1.1, 1.0))
    assert len(set(SCENARIOS)) == len(SCENARIOS), 'hashable, all different'
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.name = 'y'


def test_nominal_is_the_controllers_own_model_unperturbed():
    nominal = BY_NAME['nominal']
    assert nominal.plant == SphereParams() == ControllerParams().model
    assert nominal.perturbations == Perturbations()


@pytest.mark.parametrize('name, factor', [('mass_plus20', 1.2), ('mass_minus20', 0.8)])
def test_mass_scenarios_scale_masses_and_inertias_only(name, factor):
    sc, nominal = BY_NAME[name], SphereParams()
    for field in ('shell_mass', 'pendulum_mass', 'pendulum_inertia_transverse',
                  'pendulum_inertia_axial'):
        assert getattr(sc.plant, field) == pytest.approx(factor * getattr(nominal, field),
                                                         rel=1e-12, abs=0.0), field
    for field in ('shell_radius', 'pendulum_com', 'gravity'):
        assert getattr(sc.plant, field) == getattr(nominal, field), 'geometry and g unchanged'
    assert sc.perturbations == Perturbations(), 'model mismatch only'
    assert f'{(factor - 1.0) * 100:+.0f} %' in sc.title


@pytest.mark.parametrize('name, changed', [
    ('rolling', {'rolling_resistance'}),
    ('slope', {'slope', 'slope_direction'}),
    ('disturbance', {'disturbance'}),
    ('noise', {'noise'}),
])
def test_each_perturbation_scenario_changes_one_thing(name, changed):
    sc, default = BY_NAME[name], Perturbations()
    assert sc.plant == SphereParams(), 'the plant is the model: only the perturbation differs'
    differs = {f.name for f in dataclasses.fields(Perturbations)
               if getattr(sc.perturbations, f.name) != getattr(default, f.name)}
    assert differs == changed


def test_rolling_resistance_is_the_titles():
    p = BY_NAME['rolling'].perturbations
    assert p.rolling_resistance == 0.02 and '0.02 N m s/rad' in BY_NAME['rolling'].title
    assert p.spin_friction == 0.0


def test_slope_is_two_degrees_downhill_at_28_6_degrees_from_x():
    sc = BY_NAME['slope']
    p = sc.perturbations
    assert p.slope == pytest.approx(math.radians(2.0), rel=1e-15)
    assert f'{math.degrees(p.slope_direction):.1f} deg' == '28.6 deg'
    assert '2 deg slope' in sc.title and '28.6 deg from x' in sc.title
    g = p.gravity(9.81)
    horizontal = 9.81 * math.sin(math.radians(2.0))
    np.testing.assert_allclose(g[:2], horizontal * np.array([math.cos(0.5), math.sin(0.5)]),
                               rtol=1e-12)
    assert g[2] == pytest.approx(-9.81 * math.cos(math.radians(2.0)), rel=1e-12)


def test_disturbance_is_a_biased_half_hertz_torque():
    d = BY_NAME['disturbance'].perturbations.disturbance
    assert isinstance(d, DisturbanceTorque)
    assert d.frequency == 0.5 and d.phase == 0.0
    # 0.01 N m constant about x, 0.03 N m amplitude about x and y, nothing about the vertical
    np.testing.assert_allclose(d.torque(0.0), [0.01, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(d.torque(0.5), [0.04, 0.03, 0.0], atol=1e-15)    # quarter period
    np.testing.assert_allclose(d.torque(1.5), [-0.02, -0.03, 0.0], atol=1e-15)
    np.testing.assert_allclose(d.torque(2.0), d.torque(0.0), atol=1e-15)         # period 2 s
    ts = np.arange(0.0, 2.0, 1e-3)
    np.testing.assert_allclose(np.mean([d.torque(t) for t in ts], axis=0), [0.01, 0.0, 0.0],
                               atol=1e-12)
    title = BY_NAME['disturbance'].title
    assert '0.01' in title and '0.03' in title and '0.5' in title


def test_noise_is_the_titles_and_the_only_random_scenario():
    noise = BY_NAME['noise'].perturbations.noise
    assert noise == MeasurementNoise(position=1e-3, orientation=2e-3, omega=0.02, q=2e-3,
                                     q_dot=0.02)
    assert '1 mm' in BY_NAME['noise'].title and '2 mrad' in BY_NAME['noise'].title
    assert [s.name for s in SCENARIOS if s.perturbations.noise.enabled] == ['noise']


def test_path_limits_and_settle_time():
    points = np.vstack([[0.0, 0.0], PATH_VERTICES])
    legs = np.diff(points, axis=0)
    np.testing.assert_allclose(np.hypot(*legs.T), [1.0, 1.0], rtol=1e-12)   # two 1 m segments
    turn = math.degrees(math.atan2(legs[1, 1], legs[1, 0]) - math.atan2(legs[0, 1], legs[0, 0]))
    assert turn == pytest.approx(53.13, abs=0.01), 'a real corner: rest at the vertex matters'
    assert PLAN_LIMITS == PlanLimits(max_torque_nm=0.5), 'only the torque limit is set'
    assert SETTLE_S == 4.0
    assert inspect.signature(run_scenario).parameters['settle_s'].default == SETTLE_S


# ---------------------------------------------------------------- the planned test path

def test_trajectory_rolls_the_path_from_rest_with_rest_at_the_vertex(trajectory):
    np.testing.assert_allclose(trajectory.vertices, [[0.0, 0.0], [1.0, 0.0], [1.6, 0.8]],
                               atol=1e-12)
    assert trajectory.n_segments == 2
    start = trajectory.sample(0.0)
    np.testing.assert_allclose(start.position, [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(start.quaternion, [0.0, 0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(start.q, [0.0, 0.0], atol=1e-12, err_msg='pendulum hanging')
    t_vertex = trajectory.segment_boundaries[1]
    for side in ('left', 'right'):
        at = trajectory.sample(t_vertex, side)
        np.testing.assert_allclose(at.position, [1.0, 0.0], atol=1e-9)
        np.testing.assert_allclose(at.omega, 0.0, atol=1e-9, err_msg='at rest at the vertex')
        np.testing.assert_allclose(at.q_dot, 0.0, atol=1e-9)


def test_trajectory_durations_come_from_the_torque_limit(trajectory):
    first, second = np.diff(trajectory.segment_boundaries)
    # equal segments from rest to rest under the same limit take the same time (the dynamics
    # do not depend on the heading), "about 2 s per segment"
    assert first == pytest.approx(second, abs=1e-9)
    assert 1.5 < first < 2.5
    tau1 = trajectory.sample_rate(1000.0, split_jumps=True).tau_ff[:, 0]
    assert np.max(np.abs(tau1)) <= 0.5 * (1.0 + 1e-9), 'the feedforward respects 0.5 N m'
    assert np.max(np.abs(tau1)) > 0.45, 'and uses it: the shortest swing under the limit'


def test_trajectory_model(trajectory):
    assert trajectory.params == SphereParams(), 'the nominal model by default'
    heavy = scenario_trajectory(SphereParams().scaled(1.2, 1.2))
    light = scenario_trajectory(SphereParams().scaled(0.8, 0.8))
    assert heavy.params == SphereParams().scaled(1.2, 1.2)
    # under one torque limit a heavier robot must swing slower, a lighter one may swing faster
    assert light.duration < trajectory.duration < heavy.duration
    np.testing.assert_allclose(heavy.vertices, trajectory.vertices, atol=1e-12)


def test_trajectory_is_deterministic(trajectory):
    again = scenario_trajectory(SphereParams())
    np.testing.assert_array_equal(again.segment_boundaries, trajectory.segment_boundaries)
    np.testing.assert_array_equal(again.sample_rate(200.0).states(),
                                  trajectory.sample_rate(200.0).states())


# ---------------------------------------------------------------- run_scenario

def test_run_covers_the_plan_and_the_settle_time_at_the_control_rate(short, short_runs):
    res, _ = short_runs['nominal']
    assert len(res.t) == round(short.duration / DT) + 1
    assert res.t[0] == 0.0 and res.t[-1] == pytest.approx(short.duration, abs=1e-9)
    np.testing.assert_allclose(np.diff(res.t), DT, rtol=1e-9)
    longer, _ = run_scenario(BY_NAME['nominal'], False, short, settle_s=0.25)
    assert len(longer.t) == len(res.t) + round(0.25 / DT)
    assert longer.t[-1] == pytest.approx(short.duration + 0.25, abs=1e-9)
    np.testing.assert_array_equal(longer.state[:len(res.t)], res.state,
                                  err_msg='the same run, extended')


def test_adaptive_flag_switches_the_fat_compensation(short, short_runs):
    off, _ = short_runs['nominal']
    assert np.all(off.weight_norm == 0.0) and np.all(off.disturbance_estimate == 0.0)
    on, m_on = run_scenario(BY_NAME['nominal'], True, short, settle_s=0.0)
    assert np.max(on.weight_norm) > 0.0 and m_on.max_weight_norm == np.max(on.weight_norm)
    np.testing.assert_array_equal(on.t, off.t)


def test_base_controller_params_are_kept_but_adaptive_is_the_arguments(short):
    base = ControllerParams(adaptive=False, torque_limit=0.3)
    res, m = run_scenario(BY_NAME['nominal'], True, short, controller_params=base, settle_s=0.0)
    assert np.max(res.weight_norm) > 0.0, 'adaptive=True overrides the base'
    assert m.peak_torque <= 0.3 + 1e-12 and m.saturated_fraction > 0.0, (
        'the base torque limit is applied (the plan asks for about 0.5 N m)')
    assert base.adaptive is False, 'the caller keeps its parameters'
    res, _ = run_scenario(BY_NAME['nominal'], False, short,
                          controller_params=ControllerParams(adaptive=True), settle_s=0.0)
    assert np.all(res.weight_norm == 0.0), 'adaptive=False overrides the base'


def test_metrics_are_the_results_for_the_plants_radius():
    big = SphereParams(shell_radius=0.15, pendulum_com=0.06)
    sc = Scenario('big', 'a larger robot', big, Perturbations())
    traj = plan_polyline(SphereState.at_rest(), [[0.3, 0.0]], big, PLAN_LIMITS)
    res, m = run_scenario(sc, True, traj, ControllerParams(model=big), settle_s=0.1)
    assert m == res.metrics(0.15)
    assert m.final_speed == pytest.approx(0.15 * np.hypot(*res.state[-1, 6:8]), rel=1e-12)
    assert m.final_position_error < 0.02, 'the plan, plant and model agree: it gets there'


def test_every_scenario_reaches_the_simulated_plant(short_runs):
    nominal, _ = short_runs['nominal']
    for name in NAMES[1:]:
        res, _ = short_runs[name]
        assert res.state.shape == nominal.state.shape
        assert not np.array_equal(res.state, nominal.state), f'{name} changed nothing'


def test_only_the_noise_scenario_measures_with_noise(short_runs):
    for name in NAMES:
        res, _ = short_runs[name]
        if name != 'noise':
            np.testing.assert_array_equal(res.measured, res.state, err_msg=name)
    res, _ = short_runs['noise']
    # about 400 seeded Gaussian samples of each std: their spread is within 25 % of it
    for cols, std in ((slice(0, 2), 1e-3), (slice(6, 9), 0.02), (slice(9, 11), 2e-3),
                      (slice(11, 13), 0.02)):
        err = (res.measured - res.state)[:, cols]
        assert np.std(err) == pytest.approx(std, rel=0.25)
        assert abs(np.mean(err)) < 0.25 * std


def test_the_seed_does_not_matter_without_noise(short, short_runs):
    res, _ = run_scenario(BY_NAME['nominal'], False, short, seed=12345, settle_s=0.0)
    np.testing.assert_array_equal(res.state, short_runs['nominal'][0].state)
    np.testing.assert_array_equal(res.torque, short_runs['nominal'][0].torque)


# ---------------------------------------------------------------- main

#: Metrics whose table row is known from the documented units and decimals.
METRICS = TrackingMetrics(final_position_error=1.2344e-3, rms_tracking_error=4.567e-3,
                          max_tracking_error=0.0123, peak_torque=0.4999,
                          saturated_fraction=0.125, max_lean=math.radians(30.04),
                          max_q_dot=3.0, max_weight_norm=1.26, final_speed=1e-4)
ROW = ['1.234', '4.57', '12.30', '0.500', '12.5', '30.0', '1.3']


@pytest.fixture
def stand_in(monkeypatch):
    """Replace the planning and the runs; record every run_scenario call."""
    calls, plan, fail = [], object(), set()

    def fake_run(scenario, adaptive, trajectory, controller_params=None, seed=0,
                 settle_s=SETTLE_S):
        calls.append((scenario, adaptive, trajectory, controller_params, seed, settle_s))
        if (scenario.name, adaptive) in fail:
            raise SimulationError('the plant blew up')
        return object(), METRICS

    monkeypatch.setattr(fs, 'scenario_trajectory', lambda params=None: plan)
    monkeypatch.setattr(fs, 'run_scenario', fake_run)
    return calls, plan, fail


def _read(out):
    with open(out / 'fat_metrics.csv', encoding='utf-8') as fh:
        rows = list(csv.reader(fh))
    md = (out / 'fat_metrics.md').read_text(encoding='utf-8').splitlines()
    return rows, md


def test_main_runs_the_chosen_scenarios_and_writes_the_tables(stand_in, tmp_path, capsys):
    calls, plan, _ = stand_in
    out = tmp_path / 'new' / 'dir'
    rc = fs.main(['--out', str(out), '--scenarios', ' slope, nominal ,', '--plots', 'none',
                  '--seed', '7', '--settle', '1.5'])
    assert rc == 0
    assert [(c[0].name, c[1]) for c in calls] == [('slope', False), ('slope', True),
                                                  ('nominal', False), ('nominal', True)]
    assert all(c[0] is BY_NAME[c[0].name] for c in calls)
    assert all(c[2] is plan and c[4] == 7 and c[5] == 1.5 for c in calls)
    rows, md = _read(out)
    assert rows == [COLUMNS, ['slope', 'non-adaptive'] + ROW, ['slope', 'adaptive'] + ROW,
                    ['nominal', 'non-adaptive'] + ROW, ['nominal', 'adaptive'] + ROW]
    assert md[0] == '| ' + ' | '.join(COLUMNS) + ' |'
    assert md[1] == '|' + '---|' * len(COLUMNS)
    assert md[2:] == ['| ' + ' | '.join(r) + ' |' for r in rows[1:]]
    assert not list(out.glob('*.png'))
    printed = capsys.readouterr().out
    assert printed.count('final') == 4 and 'FAILED' not in printed


def test_main_defaults_run_every_scenario(stand_in, tmp_path, monkeypatch):
    calls, _, _ = stand_in
    monkeypatch.chdir(tmp_path)
    assert fs.main(['--plots', 'none']) == 0
    assert [c[0].name for c in calls[::2]] == list(NAMES)
    assert [c[1] for c in calls] == [False, True] * len(NAMES)
    assert all(c[3] is None and c[4] == 0 and c[5] == SETTLE_S for c in calls)
    rows, _ = _read(tmp_path / 'fat_scenarios_out')
    assert [r[0] for r in rows[1:]] == [n for n in NAMES for _ in (0, 1)]


def test_main_reports_a_blow_up_as_a_row_of_nan(stand_in, tmp_path, capsys):
    _, _, fail = stand_in
    fail.add(('disturbance', True))
    # a plot needs both runs: the one asked for is not attempted (the stand-in results would
    # make the plotting fail)
    assert fs.main(['--out', str(tmp_path), '--scenarios', 'disturbance,rolling',
                    '--plots', 'disturbance']) == 0
    rows, _ = _read(tmp_path)
    assert rows[1:] == [['disturbance', 'non-adaptive'] + ROW,
                        ['disturbance', 'adaptive'] + ['nan'] * 7,
                        ['rolling', 'non-adaptive'] + ROW, ['rolling', 'adaptive'] + ROW]
    assert not list(tmp_path.glob('*.png'))
    printed = capsys.readouterr().out
    assert 'FAILED: the plant blew up' in printed
    assert 'and 0 plot(s)' in printed, 'the skipped plot is not counted'


def test_main_refuses_plots_of_scenarios_it_does_not_run(stand_in, tmp_path, capsys):
    calls, _, _ = stand_in
    out = tmp_path / 'out'
    with pytest.raises(SystemExit) as exc:
        fs.main(['--out', str(out), '--scenarios', 'nominal', '--plots', 'nominal,rolling,'])
    assert exc.value.code == 2
    assert '--plots names scenario(s) not run: rolling' in capsys.readouterr().err
    assert calls == [] and not out.exists(), 'nothing run, nothing written'


def test_main_refuses_unknown_scenarios(stand_in, tmp_path, capsys):
    calls, _, _ = stand_in
    out = tmp_path / 'out'
    with pytest.raises(SystemExit) as exc:
        fs.main(['--out', str(out), '--scenarios', 'nominal,icy,windy'])
    assert exc.value.code == 2
    assert 'unknown scenario(s): icy, windy' in capsys.readouterr().err
    assert calls == [] and not out.exists(), 'nothing run, nothing written'


def test_main_end_to_end_with_a_plot(tmp_path, monkeypatch, short):
    monkeypatch.setattr(fs, 'scenario_trajectory', lambda params=None: short)   # fast runs
    assert fs.main(['--out', str(tmp_path), '--scenarios', 'nominal', '--plots', 'nominal',
                    '--settle', '0']) == 0
    assert (tmp_path / 'fat_nominal.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    rows, _ = _read(tmp_path)
    assert [r[:2] for r in rows[1:]] == [['nominal', 'non-adaptive'], ['nominal', 'adaptive']]
    _, m = run_scenario(BY_NAME['nominal'], True, short, settle_s=0.0)
    got = [float(v) for v in rows[2][2:]]
    want = [1e3 * m.final_position_error, 1e3 * m.rms_tracking_error,
            1e3 * m.max_tracking_error, m.peak_torque, 100.0 * m.saturated_fraction,
            math.degrees(m.max_lean), m.max_weight_norm]
    half_unit = [5e-4, 5e-3, 5e-3, 5e-4, 0.05, 0.05, 0.05]    # the columns' rounding
    for g, w, tol in zip(got, want, half_unit):
        assert abs(g - w) <= tol * (1.0 + 1e-9), (g, w)
