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


"""The continuous mode's report (tools/continuous_report.py): its figures and its command line."""

from pathlib import Path

import pytest

from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import ReferenceOptions
from ros_sphere_robot.tools import continuous_report as cr
from ros_sphere_robot.tools.curve_paths import quarter_circle_line
import yaml

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'trajectory_generator.yaml'


def test_the_report_uses_the_shipped_limits():
    body = yaml.safe_load(CONFIG.read_text())['/**/trajectory_generator']['ros__parameters']
    assert cr.SHIPPED_LIMITS == PlanLimits(**body['limits'])
    assert cr.SHIPPED_GIMBAL == ReferenceOptions(**body['reference'])


def test_the_quarter_circle_figures_meet_the_targets():
    r = cr.report_path('quarter_circle_line', quarter_circle_line(), ['mass_plus20'])
    assert r.time_saved >= 0.3, f'{r.to_goal_s} s against the polyline mode {r.polyline_s} s'
    assert r.min_speed_mps > 0.1
    assert r.max_residual_nm < 1e-6
    assert r.open_loop_max_m < 1e-4, 'the feedforward alone follows the plan'
    assert r.held_open_loop_max_m < 5e-3, 'held at 200 Hz it lags, but does not drift away'
    for scenario in ('nominal', 'mass_plus20'):
        worst, final = r.closed_loop[scenario]
        assert worst <= 0.02 and final <= 0.005, (scenario, worst, final)
    assert r.closed_loop['nominal'][0] < 1e-3


def test_the_command_line_prints_a_table_and_refuses_unknown_names(capsys, tmp_path):
    out = tmp_path / 'table.md'
    assert cr.main(['--paths', 'quarter_circle_line', '--scenarios', 'none',
                    '--out', str(out)]) == 0
    printed = capsys.readouterr().out
    assert '| time saved |' in printed and 'closed loop nominal' in printed
    assert out.read_text().strip() == printed.strip()
    plots = tmp_path / 'plots'
    assert cr.main(['--paths', 'nav2_corner', '--scenarios', 'none',
                    '--plots', str(plots)]) == 0
    png = plots / 'continuous_nav2_corner.png'
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n', 'a PNG is drawn per path'
    for argv in (['--paths', 'spiral'], ['--scenarios', 'hail']):
        with pytest.raises(SystemExit) as exc:
            cr.main(argv)
        assert exc.value.code == 2
