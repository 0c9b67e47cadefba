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
``bag_report``: plots and metrics of one run from its bag (live or offline).

A package of three modules, re-exported here (``from ros_sphere_robot.tools import
bag_report``; the console script is ``ros_sphere_robot.tools.bag_report:main``,
``python -m ros_sphere_robot.tools.bag_report`` runs it too):

* :mod:`~ros_sphere_robot.tools.bag_report.analysis`: the series of a run read from its bag
  (:class:`RunSeries`, :func:`load_series`) and its metrics (:func:`compute_metrics`),
  ROS-free and without matplotlib;
* :mod:`~ros_sphere_robot.tools.bag_report.plots`: the figures (:func:`plot_report`);
* :mod:`~ros_sphere_robot.tools.bag_report.cli`: the ``bag_report`` command (:func:`main`).
"""

from ros_sphere_robot.tools.bag_report.analysis import (compute_metrics, contact_on_shell,
                                                        load_series, RunSeries, tracking_error)
from ros_sphere_robot.tools.bag_report.cli import main
from ros_sphere_robot.tools.bag_report.plots import plot_report

__all__ = ['RunSeries', 'compute_metrics', 'contact_on_shell', 'load_series', 'main',
           'plot_report', 'tracking_error']
