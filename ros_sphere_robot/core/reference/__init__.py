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
Full 3-D references of the robot along a contact path (THESIS_NOTES Secs. 4 and 5).

A contact path is rolled as a polyline **with rest at every vertex** (exact: at rest the
hanging pendulum is compatible with any new rolling direction), or, approximately, through
rounded corners without stopping. Every reference is a
:class:`~ros_sphere_robot.core.reference.samples.ReferenceSource`: ``sample(t)`` gives the
shell's pose and velocities, the gimbal angles and rates, the feedforward torques and the
residual of the shell equations at time ``t``.

Modules (one idea each; the public names are re-exported here)
-----------------------------------------------------------------
``samples``     what a reference gives: :class:`ReferenceSample`, :class:`ReferenceArrays`,
                the :class:`ReferenceSource` protocol, :func:`sample_times`
``options``     :class:`ReferenceOptions` (the trajectory generator's ``reference.*``)
``gimbal``      gimbal angles and derivatives from the pendulum's shell-frame direction
                (branches, unwrapping, the singularity's margin; ``core/braking.py`` uses it)
``swing``       one rest-to-rest hoop-pendulum swing rolled along a straight line, and its
                gimbal check
``trajectory``  :class:`Trajectory`: the analytic reference, a timeline of swings
``polyline``    :func:`plan_polyline`: straight legs, tacking, the escape leg; :func:`warm_up`
``sampled``     :class:`SampledTrajectory`: rebuilt from fixed-rate samples (messages)
``smooth``      :func:`plan_smooth`: the APPROXIMATE mode through rounded corners
``curve``       smooth contact curves through goal paths and their time laws
``continuous``  :func:`plan_continuous`: the continuous mode, consistent with the full model
                through curves (no stops; the lean by stable inversion)

The pose goal (position and orientation) is planned by
:func:`ros_sphere_robot.core.orientation.plan_to_pose`: it solves for polylines and plans them
here, so this package does not import it back (that would be an import cycle).

Conventions
-----------
Floor frame REP 103, SI units, quaternions (x, y, z, w) shell -> floor, ``omega`` in floor
axes, state layout of ``core/model.py``; time from 0 at the start of the trajectory, rest held
before 0 and after ``duration`` (details in ``samples``).
"""

from ros_sphere_robot.core.reference.continuous import (ContinuousInfo, ContinuousOptions,
                                                        ContinuousTrajectory, plan_continuous)
from ros_sphere_robot.core.reference.options import ReferenceOptions
from ros_sphere_robot.core.reference.polyline import plan_polyline, warm_up
from ros_sphere_robot.core.reference.sampled import SampledTrajectory
from ros_sphere_robot.core.reference.samples import (ReferenceArrays, ReferenceSample,
                                                     ReferenceSource, sample_times)
from ros_sphere_robot.core.reference.smooth import plan_smooth, SmoothOptions
from ros_sphere_robot.core.reference.splice import splice_continuous
from ros_sphere_robot.core.reference.trajectory import Trajectory

__all__ = ['ReferenceOptions', 'ReferenceSample', 'ReferenceArrays', 'ReferenceSource',
           'Trajectory', 'SampledTrajectory', 'plan_polyline', 'SmoothOptions', 'plan_smooth',
           'sample_times', 'warm_up', 'ContinuousOptions', 'ContinuousInfo',
           'ContinuousTrajectory', 'plan_continuous', 'splice_continuous']
