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
Exception hierarchy of the core.

Algorithms raise these; nodes catch them, log one clear message, publish a safe output and keep
running. Each class also subclasses the matching built-in so callers that do not know this
module can still catch ``ValueError`` or ``RuntimeError``.
"""


class SphereRobotError(Exception):
    """Base class of every error raised by :mod:`ros_sphere_robot.core`."""


class ParameterError(SphereRobotError, ValueError):
    """A parameter is out of its documented range, of the wrong type, or inconsistent."""


class InvalidInputError(SphereRobotError, ValueError):
    """An input array has the wrong shape, or holds NaN/Inf or absurd values."""


class PathError(InvalidInputError):
    """A goal path is malformed: empty, too long, wrong frame, degenerate segments..."""


class UnreachableError(SphereRobotError, ValueError):
    """A goal cannot be reached under the given limits (the message states what can be)."""


class GimbalSingularityError(UnreachableError):
    """
    A straight leg of a reference would bring the pendulum gimbal near its singularity.

    Raised by the swing check of the reference generator
    (:func:`~ros_sphere_robot.core.reference.swing.build_swing`) when ``|cos q2|`` would fall
    below ``ReferenceOptions.min_gimbal_cos`` (q2 near +-90 deg, the pendulum axis along the
    shell's first gimbal axis), or the gimbal rate above ``max_gimbal_rate_rad_s`` (it grows
    as 1 / |cos q2| there); the message names the segment, its heading and length.
    :func:`~ros_sphere_robot.core.reference.plan_polyline` catches it to replace the segment
    by a zigzag (``auto_tack``); without tacking it reaches the caller, as an
    :class:`UnreachableError` (which is how callers catch it).
    """


class ConvergenceError(SphereRobotError, RuntimeError):
    """A numerical solver (root-find, least squares, BVP) did not converge."""


class BudgetExceededError(ConvergenceError):
    """A solver ran out of its work budget (units or deadline) before it found an answer."""


class SimulationError(SphereRobotError, FloatingPointError):
    """The simulated state became non-finite or left the model's domain (e.g. blow-up)."""


class BagError(SphereRobotError, OSError):
    """A bag cannot be created, found, or read (missing file, bad metadata, not MCAP)."""
