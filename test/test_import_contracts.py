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
The layer contracts (``.importlinter``): core < bag | params < adapters < nodes < tools.

import-linter (grimp's import graph of the package's source) checks that nothing imports
upward and that the ROS-free layers import no ROS package. The contract is shown to bite:
a copy of the package with one deliberate upward (or ROS) import breaks it.
"""

import ast
import configparser
import os
from pathlib import Path
import shutil
import subprocess
import sys

from importlinter.cli import lint_imports
import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / '.importlinter'
_LINT = ('import sys; from importlinter.cli import lint_imports; '
         'sys.exit(lint_imports(config_filename=sys.argv[1], no_cache=True))')


def test_every_layer_contract_is_kept(capsys):
    rc = lint_imports(config_filename=str(CONFIG), no_cache=True)
    out = capsys.readouterr().out
    assert rc == 0, 'an import breaks a layer contract (lint-imports):\n' + out
    assert ' 0 broken' in out and ' kept' in out, out


@pytest.mark.parametrize('module, line, broken', [
    ('core/model.py', 'from ros_sphere_robot.tools import gp_tables', 'Layers'),
    ('adapters/paths.py', 'from ros_sphere_robot.nodes import polling', 'Layers'),
    ('nodes/polling.py', 'from ros_sphere_robot.tools import gp_tables', 'Layers'),
    ('params/path_input.py', 'from ros_sphere_robot.adapters import qos', 'Layers'),
    ('core/kinematics.py', 'import rclpy', 'ROS-free'),
    ('bag/qos.py', 'from nav_msgs.msg import Path', 'ROS-free'),
    ('params/plant_sim.py', 'import rclpy.qos', 'ROS-free'),
    ('tools/gp_tables.py', 'from ros_sphere_robot.nodes import polling', 'Tools start nodes'),
])
def test_a_deliberate_upward_import_breaks_the_contract(tmp_path, module, line, broken):
    copy = tmp_path / 'ros_sphere_robot'
    shutil.copytree(ROOT / 'ros_sphere_robot', copy,
                    ignore=shutil.ignore_patterns('__pycache__', '*.pyc', '*.nbi', '*.nbc'))
    target = copy / module
    target.write_text(target.read_text() + f'\n{line}  # deliberate\n')
    env = dict(os.environ, COLUMNS='200', PYTHONPATH=os.pathsep.join([str(tmp_path)] + [
        p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
    run = subprocess.run([sys.executable, '-c', _LINT, str(CONFIG)], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode != 0, f'{module} + {line!r} was not caught:\n{run.stdout}'
    broken_lines = [s for s in run.stdout.splitlines() if s.rstrip().endswith('BROKEN')]
    assert any(broken in s for s in broken_lines), run.stdout
    importer = 'ros_sphere_robot.' + module[:-len('.py')].replace('/', '.')
    named = [s for s in run.stdout.splitlines()
             if s.lstrip('- ').startswith(f'{importer} -> ')]
    assert named, f'the offending import is not named:\n{run.stdout}'


def _ros_packages_imported():
    """Top-level ROS packages any module of ros_sphere_robot imports (rclpy, *_msgs, ...)."""
    found = set()
    for path in (ROOT / 'ros_sphere_robot').rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module] if isinstance(node, ast.ImportFrom) and node.module
                     and node.level == 0 else [])
            for name in names:
                top = name.split('.')[0]
                if top in ('rclpy', 'ament_index_python') or top.startswith('rosidl') \
                        or top.endswith(('_msgs', '_srvs', '_interfaces')):
                    found.add(top)
    return found


def test_the_ros_free_contract_forbids_every_ros_package_the_stack_uses():
    config = configparser.ConfigParser()
    config.read(CONFIG)
    forbidden = set(config['importlinter:contract:ros-free']['forbidden_modules'].split())
    used = _ros_packages_imported()
    assert 'rclpy' in used and 'nav_msgs' in used, "the scan finds the stack's ROS imports"
    missing = sorted(used - forbidden)
    assert not missing, f'add to the ros-free contract in .importlinter: {missing}'
