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
Work budgets of the planners: a solver stops within a bounded amount of work and says so.

A node calls the pose-goal solver and the polyline planner from an executor callback; while
they run, nothing else of that node runs (inputs, timers, diagnostics). A :class:`WorkBudget`
bounds that work in two ways, both checked inside the solvers:

* a count of work units (``max_units``, e.g. residual evaluations of the pose-goal solver):
  deterministic, the same goal gets the same answer on any machine;
* a ``deadline`` callable that returns True once the caller's time is up. Time is an
  argument: the core never reads a clock; a node passes e.g.
  ``lambda: time.monotonic() > t_end`` (the compute time that blocks its executor).

Either one exhausted raises :class:`BudgetExceededError`, whose message names the work done
and the budget; a solver that already has a usable answer may return it instead (documented
where it does).
"""

from __future__ import annotations

from typing import Callable

from ros_sphere_robot.core.errors import BudgetExceededError, InvalidInputError

__all__ = ['BudgetExceededError', 'WorkBudget']


class WorkBudget:
    """
    A bounded amount of solver work (module docstring).

    Parameters
    ----------
    max_units : int
        Work units allowed (the solver says what a unit is); 0: no count limit [-].
    deadline : callable () -> bool, optional
        Returns True once the time for this work is up (checked at every :meth:`spend` and
        :meth:`check`).
    what : str
        What is budgeted, for messages (e.g. ``'pose goal'``).

    Attributes
    ----------
    used : int
        Units spent so far.
    checks : int
        Times the deadline was consulted.

    """

    def __init__(self, max_units: int = 0, deadline: Callable[[], bool] | None = None,
                 what: str = 'planning') -> None:
        if isinstance(max_units, bool) or not isinstance(max_units, int) or max_units < 0:
            raise InvalidInputError(f'max_units must be an int >= 0, got {max_units!r}')
        if deadline is not None and not callable(deadline):
            raise InvalidInputError(f'deadline must be callable or None, got {deadline!r}')
        self.max_units = max_units
        self.deadline = deadline
        self.what = what
        self.used = 0
        self.checks = 0

    @property
    def exhausted(self) -> bool:
        """Return whether the unit count is used up (the deadline is not consulted)."""
        return 0 < self.max_units <= self.used

    @property
    def overrun(self) -> bool:
        """Return whether more than ``max_units`` were asked for (what :meth:`spend` refuses)."""
        return 0 < self.max_units < self.used

    def spend(self, units: int = 1) -> None:
        """
        Spend ``units`` of work, then :meth:`check`.

        Raises
        ------
        BudgetExceededError
            More than ``max_units`` spent, or the deadline has passed.

        """
        self.used += units
        if self.max_units and self.used > self.max_units:
            raise BudgetExceededError(f'{self.what}: work budget of {self.max_units} units '
                                      f'used up')
        self.check()

    def check(self) -> None:
        """
        Raise when the deadline has passed (no work is counted).

        Raises
        ------
        BudgetExceededError
            ``deadline()`` returned True.

        """
        if self.deadline is None:
            return
        self.checks += 1
        if self.deadline():
            done = f' after {self.used} units of work' if self.used else ''
            raise BudgetExceededError(f'{self.what}: time budget used up{done}')
