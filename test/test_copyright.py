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
ament_copyright, where it is installed (a full ROS 2 install); it is not on PyPI.

Here the module is absent, so that test is deselected at collection (not skipped at run time):
``pytest.importorskip`` would report a skip, and the suite must not count unchecked checks.
A plain check of the header, which runs everywhere, follows it.
"""

import importlib.util
from pathlib import Path
import subprocess

import pytest

if importlib.util.find_spec('ament_copyright') is not None:
    from ament_copyright.main import main

    @pytest.mark.copyright
    @pytest.mark.linter
    def test_copyright():
        rc = main(argv=['.', 'test'])
        assert rc == 0, 'Found errors'


def test_every_python_file_carries_the_license_header():
    """Checked here too (ament_copyright is not installable): the Apache-2.0 header on top."""
    root = Path(__file__).resolve().parents[1]
    files = subprocess.run(['git', 'ls-files', '*.py'], cwd=root, capture_output=True,
                           text=True, check=True).stdout.split()
    missing = []
    for name in files:
        lines = (root / name).read_text().splitlines()
        if lines and lines[0].startswith('#!'):
            lines = lines[1:]
        if not (lines and lines[0].startswith('# Copyright ')
                and '# Licensed under the Apache License, Version 2.0 (the "License");'
                in lines[:4]):
            missing.append(name)
    assert not missing, f'no license header: {missing}'
