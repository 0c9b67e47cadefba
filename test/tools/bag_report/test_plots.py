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

"""bag_report.plots: the six figures of a run, each a PNG plot of its series."""

import pytest

from ros_sphere_robot.tools.bag_report.analysis import load_series, RunSeries
from ros_sphere_robot.tools.bag_report.plots import plot_report

from .synthetic_run import write_run

FIGURES = ['shell_motion.png', 'pendulum.png', 'accel_torque.png', 'contact_plane.png',
           'contact_sphere.png', 'tracking_error.png']


def test_plot_report_writes_the_figures_of_the_series(tmp_path):
    series = load_series(write_run(tmp_path / 'run'))
    files = plot_report(series, tmp_path / 'report' / 'figures')
    assert [f.name for f in files] == FIGURES and all(f.parent == tmp_path / 'report' / 'figures'
                                                      for f in files)
    for path in files:
        data = path.read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10_000, f'{path} is a PNG plot'


@pytest.mark.filterwarnings('ignore:No artists with labels found')
def test_plot_report_of_an_empty_run_still_writes_every_figure(tmp_path):
    files = plot_report(RunSeries(), tmp_path)
    assert [f.name for f in files] == FIGURES and all(f.is_file() for f in files)
