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
Geometric-phase rest-to-rest planner for base-free reduced systems, with durations from limits.

Thesis Sec. 2.3.3 (THESIS_NOTES Sec. 3), docs/planner.md. One idea per module, each opening
with its conventions; this package re-exports the public API::

    from ros_sphere_robot.core.planner import GeometricPhasePlanner, PlanLimits

==================== ===========================================================================
module               content
==================== ===========================================================================
``swing``            swing shapes: the B(4, 4) swing ``s``, the odd basis ``b_j`` of the
                     optimised swing (:func:`swing_shape`, :func:`swing_basis`, constants)
``quadrature``       fixed Gauss-Legendre nodes of ``phi(T)``, the Gram matrix of the effort,
                     the dense grid and Hermite matrix of a plan's interpolant (private)
``plan``             what the planner returns: :class:`RestToRestPlan` (vectorised
                     ``sample(t)``), :class:`PlanSample`, :class:`Reach`
``roots``            scalar root finders on known brackets (Brent, Hermite start, rtsafe)
``durations``        :class:`PlanLimits` and the choice of durations and swing counts from them
``geometric_phase``  :class:`GeometricPhasePlanner`: phase, reach, amplitude, plans
==================== ===========================================================================

Compiled kernels: :mod:`ros_sphere_robot.core._planner_kernels` (numba, ``cache=True``), shared
with :mod:`ros_sphere_robot.core.reduced`.
"""

from ros_sphere_robot.core.planner.durations import PlanLimits
from ros_sphere_robot.core.planner.geometric_phase import GeometricPhasePlanner
from ros_sphere_robot.core.planner.plan import PlanSample, Reach, RestToRestPlan
# Importable from here as before the split, not part of the API: N_BASIS (the number of basis
# swings) and _SHAPE_SCALE (core.optimal).
from ros_sphere_robot.core.planner.swing import _SHAPE_SCALE, N_BASIS  # noqa: F401
from ros_sphere_robot.core.planner.swing import (LINEAR_GAIN, swing_basis, SWING_PEAK,
                                                 swing_shape, SWING_SHAPES)

__all__ = ['GeometricPhasePlanner', 'RestToRestPlan', 'PlanSample', 'PlanLimits', 'Reach',
           'swing_shape', 'swing_basis', 'LINEAR_GAIN', 'SWING_PEAK', 'SWING_SHAPES']
