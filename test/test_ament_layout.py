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

"""The built package has the layout `ros2 run` / `ros2 launch` rely on (via ament_index)."""

import ast
import os
from pathlib import Path
import subprocess
import xml.etree.ElementTree as ET

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from ament_index_python.resources import has_resource
import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = 'ros_sphere_robot'


def _declared_executables():
    """Return the executable names of setup.py, read without running it."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and node.targets[0].id in ('NODES', 'TOOLS'):
            names += [k.value for k in node.value.keys]
    return names


EXECUTABLES = _declared_executables()


def test_declares_the_stack_executables():
    for exe in ('path_input', 'trajectory_generator', 'fat_controller', 'plant_sim',
                'mcap_recorder', 'mcap_player'):
        assert exe in EXECUTABLES, f'{exe} missing from setup.py'


def test_package_is_indexed():
    assert has_resource('packages', PKG), 'ament resource marker not installed'


@pytest.mark.parametrize('exe', EXECUTABLES)
def test_executable_found_like_ros2_run_and_starts(exe):
    path = Path(get_package_prefix(PKG)) / 'lib' / PKG / exe
    assert path.is_file() and os.access(path, os.X_OK), f'{path} is not an executable'
    proc = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f'{exe} --help failed:\n{proc.stdout}\n{proc.stderr}'
    assert 'usage' in proc.stdout.lower(), f'{exe} --help printed no usage:\n{proc.stdout}'


def test_share_holds_package_xml_config_and_launch():
    share = Path(get_package_share_directory(PKG))
    assert (share / 'package.xml').is_file()
    for sub in ('config', 'launch'):
        src = sorted(p.name for p in (ROOT / sub).iterdir() if p.is_file())
        assert src, f'{sub}/ is empty in the source tree'
        for name in src:
            assert (share / sub / name).is_file(), f'share/{PKG}/{sub}/{name} not installed'


def test_package_xml_is_format_3_ament_python_with_dependencies():
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.get('format') == '3'
    assert root.findtext('name') == PKG
    assert root.find('export/build_type').text == 'ament_python'
    deps = {e.text for e in root if e.tag in ('depend', 'exec_depend')}
    test_deps = {e.text for e in root if e.tag == 'test_depend'}
    imported = _imported_ros_packages()
    missing = sorted(m for m in imported if m not in deps)
    assert not missing, f'package.xml lacks exec_depend for {missing}'
    for t in ('ament_flake8', 'ament_pep257', 'ament_copyright', 'python3-pytest'):
        assert t in test_deps, f'package.xml lacks test_depend {t}'
    email = root.find('maintainer').get('email')
    assert '@' in email and '.' in email.split('@')[1], 'colcon needs a valid maintainer e-mail'


def _imported_ros_packages():
    """ROS packages the code imports (messages, rclpy, ament_index_python)."""
    found = set()
    for path in (ROOT / PKG).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            mods = []
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                mods = [node.module]
            for m in mods:
                top = m.split('.')[0]
                if top in ('rclpy', 'ament_index_python', 'rcl_interfaces', 'builtin_interfaces',
                           'rosgraph_msgs') or top.endswith(('_msgs', '_srvs')):
                    found.add(top)
    return found
