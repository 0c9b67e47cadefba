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

"""WorkBudget: bounded solver work, counted or by a deadline the caller passes (core/budget.py)."""

import pytest

from ros_sphere_robot.core.budget import BudgetExceededError, WorkBudget
from ros_sphere_robot.core.errors import ConvergenceError, InvalidInputError, SphereRobotError


def test_units_are_counted_and_the_overrun_is_refused():
    budget = WorkBudget(3, what='test solver')
    for _ in range(3):
        budget.spend()
    assert budget.used == 3 and budget.exhausted and not budget.overrun
    with pytest.raises(BudgetExceededError, match='test solver: work budget of 3 units'):
        budget.spend()
    assert budget.overrun


def test_the_deadline_is_the_callers_clock_and_is_checked_at_every_step():
    calls = []

    def deadline():
        calls.append(1)
        return len(calls) > 2            # a clock the test controls: up at the 3rd look

    budget = WorkBudget(deadline=deadline, what='plan')
    budget.check()
    budget.spend(5)
    with pytest.raises(BudgetExceededError, match='plan: time budget used up after 5 units'):
        budget.check()
    assert budget.checks == 3 and not budget.exhausted, 'no unit limit: only the deadline'


def test_no_limit_by_default_and_bad_arguments():
    budget = WorkBudget()
    budget.spend(10 ** 9)
    budget.check()
    assert not budget.exhausted
    for bad in (-1, 1.5, True):
        with pytest.raises(InvalidInputError, match='max_units'):
            WorkBudget(bad)
    with pytest.raises(InvalidInputError, match='deadline'):
        WorkBudget(deadline=1.0)


def test_a_used_up_budget_is_a_convergence_error_of_the_core():
    assert issubclass(BudgetExceededError, ConvergenceError)
    assert issubclass(BudgetExceededError, SphereRobotError)
    assert issubclass(BudgetExceededError, RuntimeError), 'callers may catch the built-in'
