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

"""Fixtures of the reference tests: one planner and one polyline plan per module."""

import pytest

from ros_sphere_robot.core.planner import GeometricPhasePlanner, PlanLimits
from ros_sphere_robot.core.reduced import HoopPendulum
from ros_sphere_robot.core.reference import plan_polyline

from .common import PARAMS, POLYLINE, START


@pytest.fixture(scope='module')
def planner():
    return GeometricPhasePlanner(HoopPendulum.from_sphere(PARAMS))


@pytest.fixture(scope='module')
def polyline_traj(planner):
    return plan_polyline(START, POLYLINE, PARAMS, PlanLimits(), planner=planner)
