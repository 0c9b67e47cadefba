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

"""core/errors.py: one hierarchy, every error of the package in it, each a matching built-in."""

import ast
from pathlib import Path

from ros_sphere_robot.core import errors
from ros_sphere_robot.core.budget import BudgetExceededError

PACKAGE = Path(__file__).resolve().parents[2] / 'ros_sphere_robot'

#: The built-in each error also is, so callers may catch that (python-control's convention).
BUILTIN = {
    'ParameterError': ValueError, 'InvalidInputError': ValueError, 'PathError': ValueError,
    'UnreachableError': ValueError, 'GimbalSingularityError': ValueError,
    'ConvergenceError': RuntimeError, 'BudgetExceededError': RuntimeError,
    'SimulationError': FloatingPointError, 'BagError': OSError,
}


def _error_classes():
    return {name: obj for name, obj in vars(errors).items()
            if isinstance(obj, type) and issubclass(obj, Exception)
            and obj.__module__ == errors.__name__}


def test_every_error_is_a_sphere_robot_error_and_its_built_in():
    found = _error_classes()
    assert set(found) == set(BUILTIN) | {'SphereRobotError'}, sorted(found)
    for name, builtin in BUILTIN.items():
        cls = found[name]
        assert issubclass(cls, errors.SphereRobotError), name
        assert issubclass(cls, builtin), f'{name} must also be a {builtin.__name__}'
        assert cls.__doc__ and cls.__doc__.strip(), f'{name} is undocumented'
    assert issubclass(errors.PathError, errors.InvalidInputError)
    assert issubclass(errors.GimbalSingularityError, errors.UnreachableError)
    assert BudgetExceededError is errors.BudgetExceededError


def test_no_exception_class_is_defined_outside_errors_py():
    """Every module raises the hierarchy's classes; none defines its own."""
    outside = []
    for path in sorted(PACKAGE.rglob('*.py')):
        if path.name == 'errors.py':
            continue
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.ClassDef) and any(
                    (isinstance(b, ast.Name) and b.id.endswith(('Error', 'Exception')))
                    or (isinstance(b, ast.Attribute) and b.attr.endswith(('Error', 'Exception')))
                    for b in node.bases):
                outside.append(f'{path.relative_to(PACKAGE)}: {node.name}')
    assert not outside, 'exception classes outside core/errors.py:\n' + '\n'.join(outside)
