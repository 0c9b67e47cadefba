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
FAT control of non-square systems (thesis Ch. 4): fewer inputs than states.

Plant (control-affine, point stabilisation at the origin)::

    x_dot = f(x) + G(x) (u + d(t)),    x in R^n,  u in R^m,  m < n,

with d(t) an unknown time-varying input disturbance (matched). What the thesis states
(Sec. 1.2.3, THESIS_NOTES Sec. 7): an auxiliary input v of the state's dimension turns the
plant into a square system plus its deviation from the original, the deviation is treated as an
uncertainty and approximated by basis functions with adaptive weights (FAT), the update law is
Lyapunov-based, and Sec. 4.2.3 selects weight matrices. Its exact law, weight-matrix rule and
nonlinear example are unknown; the design in this package is ours and is stated as such
(docs/nonsquare.md). One idea per module, each opening with its conventions; this package
re-exports the public API:

================ ===============================================================================
module           content
================ ===============================================================================
``systems``      the plants: :class:`DoubleIntegrator`, :class:`InvertedCartPole` (balanced
                 upright), :class:`Unicycle`, and their protocols
``design``       :class:`NonSquareParams`, the weight-matrix rule :func:`design_weight_matrices`
                 (LQR, Lyapunov equation)
``nominal``      nominal laws with Lyapunov functions: :class:`LinearNominal`, Aicardi's polar
                 law :class:`PolarNominal` with docking
``controller``   :class:`FatNonSquareController` (matched and thesis-literal auxiliary modes)
``simulation``   fixed-step RK4 closed loop :func:`simulate`, :func:`residual_error`,
                 :func:`convergence_time`
================ ===============================================================================

The three demonstration scenarios (gains, disturbances, initial states) are the catalogue of
the ``nonsquare_demo`` tool (:mod:`ros_sphere_robot.tools.nonsquare_demo`).
"""

from ros_sphere_robot.core.nonsquare.controller import (FatNonSquareController,
                                                        NonSquareDiagnostics)
from ros_sphere_robot.core.nonsquare.design import (design_weight_matrices, NonSquareParams,
                                                    WeightMatrices)
from ros_sphere_robot.core.nonsquare.nominal import (LinearNominal, NominalLaw, polar_coordinates,
                                                     PolarGains, PolarNominal)
from ros_sphere_robot.core.nonsquare.simulation import (convergence_time, residual_error,
                                                        simulate, SimulationResult)
from ros_sphere_robot.core.nonsquare.systems import (ControlAffineSystem, DoubleIntegrator,
                                                     InvertedCartPole, LinearisableSystem,
                                                     Unicycle)

__all__ = ['ControlAffineSystem', 'LinearisableSystem', 'DoubleIntegrator', 'InvertedCartPole',
           'Unicycle', 'NonSquareParams', 'WeightMatrices', 'design_weight_matrices',
           'NominalLaw', 'LinearNominal', 'PolarGains', 'PolarNominal', 'polar_coordinates',
           'NonSquareDiagnostics', 'FatNonSquareController', 'SimulationResult', 'simulate',
           'convergence_time', 'residual_error']
