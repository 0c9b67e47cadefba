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
bag_report.cli: the command writes its figures and metrics, and recovers a killed recording.

The synthetic run of :mod:`.synthetic_run`, whole and cut where a SIGKILL of its recorder would
leave it; the installed executable and ``python -m`` answer ``--help``.
"""

import json
from pathlib import Path
import subprocess
import sys

from ament_index_python.packages import get_package_prefix
import pytest

from ros_sphere_robot import bag as rec
from ros_sphere_robot.tools import bag_report
from ros_sphere_robot.tools.bag_report import analysis, cli, plots

from .synthetic_run import write_run


def test_report_writes_its_figures_and_metrics(tmp_path):
    bag = write_run(tmp_path / 'run')
    out = tmp_path / 'report'
    assert cli.main(['bag_report', str(bag), '-o', str(out), '--quiet']) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {'shell_motion.png', 'pendulum.png', 'accel_torque.png',
                     'contact_plane.png', 'contact_sphere.png', 'tracking_error.png',
                     'metrics.json'}
    for name in names - {'metrics.json'}:
        data = (out / name).read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10_000, f'{name} is a PNG plot'
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['rms_error_m'] == pytest.approx(0.01, rel=1e-6)


def test_help_exits_zero_and_a_missing_bag_fails_cleanly(tmp_path):
    exe = Path(get_package_prefix('ros_sphere_robot')) / 'lib' / 'ros_sphere_robot' / 'bag_report'
    out = subprocess.run([str(exe), '--help'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.startswith('usage:')
    assert cli.main(['bag_report', str(tmp_path / 'nothing'), '--quiet']) == 1


def test_report_of_a_killed_recording_with_recover(tmp_path):
    bag = write_run(tmp_path / 'run')
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (bag / 'run_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) * 2 // 3])  # what a SIGKILL leaves
    series = analysis.load_series(cut)
    assert not series.complete and 0 < series.odom_t.size < 998, 'read up to the cut'
    assert cli.main(['bag_report', str(cut), '--recover', '--no-plots', '--quiet']) == 0
    metrics = json.loads((cut / 'report' / 'metrics.json').read_text())
    assert metrics['complete'] is True, 'recovered into a finished bag'
    assert metrics['message_counts']['/robot7/odom'] == series.odom_t.size


def test_a_killed_recording_is_recovered_on_open_with_one_message(tmp_path, capsys):
    from rosbags.rosbag2 import Reader
    bag = write_run(tmp_path / 'run')
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (bag / 'run_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) // 2])  # what a SIGKILL leaves
    kept = rec.read_bag_info(cut).message_count
    assert 0 < kept < rec.read_bag_info(bag).message_count
    assert cli.main(['bag_report', str(cut), '--no-plots', '--quiet']) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith('bag_report')]
    assert len(lines) == 1 and 'recovered' in lines[0] and f'{kept} messages kept' in lines[0], (
        f'one line says the bag was recovered and how many messages were kept: {lines}')
    metrics = json.loads((cut / 'report' / 'metrics.json').read_text())
    assert metrics['complete'] is True and metrics['recovered'] is True
    with Reader(cut) as reader:
        assert reader.message_count == kept, 'rosbags opens the recovered bag, same count'
        assert {c.topic: c.msgcount for c in reader.connections} == metrics['message_counts']


def test_no_recover_reports_a_killed_recording_as_it_is(tmp_path, capsys):
    bag = write_run(tmp_path / 'run')
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (bag / 'run_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) // 2])
    assert cli.main(['bag_report', str(cut), '--no-recover', '--no-plots',
                     '--quiet']) == 0
    assert 'not rewriting it' in capsys.readouterr().out
    assert (cut / 'cut_0.mcap').read_bytes() == data[:len(data) // 2], 'the file is untouched'
    metrics = json.loads((cut / 'report' / 'metrics.json').read_text())
    assert metrics['complete'] is False and metrics['recovered'] is False


def test_python_m_runs_the_command(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'ros_sphere_robot.tools.bag_report', '--help'],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.startswith('usage: bag_report'), proc.stderr
    assert 'plots and metrics of one run from its bag (live or offline)' in proc.stdout
    proc = subprocess.run([sys.executable, '-m', 'ros_sphere_robot.tools.bag_report',
                           str(tmp_path / 'nothing'), '--quiet'],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and proc.stderr.startswith('bag_report: '), proc.stderr


def test_the_package_reexports_the_modules_public_names():
    for module in (analysis, plots, cli):
        for name in module.__all__:
            assert getattr(bag_report, name) is getattr(module, name), name
            assert name in bag_report.__all__, name
    assert bag_report.main is cli.main, 'the console script ros_sphere_robot.tools.bag_report:main'
