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
The figures of ``bag_report``: PNG plots of one run's :class:`~.analysis.RunSeries`.

:func:`plot_report` writes, into the report directory (matplotlib, Agg backend, imported when
it is called, not with this module):

=========================== ====================================================
file                         content (thesis figure it mirrors)
=========================== ====================================================
``shell_motion.png``         shell centre x, y and velocity vs the reference (2.10)
``pendulum.png``             pendulum angles q1, q2 and rates vs the reference (2.11)
``accel_torque.png``         pendulum accelerations and torques, applied and
                             feedforward (2.12, 2.13)
``contact_plane.png``        contact-point trace on the plane, planned path, goal
                             (2.26)
``contact_sphere.png``       contact-point trace on the sphere, in the shell frame
                             (2.27)
``tracking_error.png``       distance between the shell centre and the reference
=========================== ====================================================
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ros_sphere_robot.tools.bag_report.analysis import (contact_on_shell, RunSeries,
                                                        tracking_error)

__all__ = ['plot_report']

_NS = 1e-9


def plot_report(s: RunSeries, output: str | Path) -> list[Path]:
    """
    Write the report figures (PNG) into ``output``; return their paths.

    Parameters
    ----------
    s : RunSeries
        From :func:`load_series`.
    output : str or Path
        Directory (created).

    Returns
    -------
    list of Path

    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    t0 = s.t0_ns

    def sec(t: np.ndarray) -> np.ndarray:
        return (np.asarray(t, dtype=np.int64) - t0) * _NS

    files = []

    def save(fig: Any, name: str) -> None:
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)

    def two_panels(name: str, ylabels: tuple[str, str], curves: list[tuple]) -> None:
        """Save two stacked panels over t; a curve is (panel, t [s], y, style, label)."""
        fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for panel, t, y, style, label in curves:
            ax[panel].plot(t, y, style, label=label)
        ax[0].set_ylabel(ylabels[0])
        ax[1].set_ylabel(ylabels[1])
        ax[1].set_xlabel('t [s]')
        for a in ax:
            a.grid(True)
            a.legend(loc='best', fontsize='small')
        save(fig, name)

    # Shell displacement and velocity (Fig. 2.10).
    curves = []
    for k, lab in enumerate('xy'):
        curves += [(0, sec(s.odom_t), s.odom_p[:, k], '-', lab),
                   (1, sec(s.odom_t), s.odom_v[:, k], '-', f'v{lab}')]
        if s.shell_t.size:
            curves += [(0, sec(s.shell_t), s.shell_p[:, k], '--', f'{lab} ref'),
                       (1, sec(s.shell_t), s.shell_v[:, k], '--', f'v{lab} ref')]
    two_panels('shell_motion.png', ('centre position [m]', 'centre velocity [m/s]'), curves)

    # Pendulum angles and rates (Fig. 2.11).
    curves = []
    for k in range(2):
        curves += [(0, sec(s.js_t), s.js_q[:, k], '-', f'q{k + 1}'),
                   (1, sec(s.js_t), s.js_qd[:, k], '-', f'q{k + 1} rate')]
        if s.ref_t.size:
            curves += [(0, sec(s.ref_t), s.ref_q[:, k], '--', f'q{k + 1} ref'),
                       (1, sec(s.ref_t), s.ref_qd[:, k], '--', f'q{k + 1} rate ref')]
    two_panels('pendulum.png', ('gimbal angle [rad]', 'gimbal rate [rad/s]'), curves)

    # Accelerations and torques (Figs. 2.12, 2.13).
    curves = []
    if s.js_t.size > 2:
        tj = sec(s.js_t)
        qdd = np.gradient(s.js_qd, tj, axis=0)
        for k in range(2):
            curves += [(0, tj, qdd[:, k], '-', f'q{k + 1} accel (measured)'),
                       (1, tj, s.js_tau[:, k], '-', f'tau{k + 1} applied')]
    for k in range(2):
        if s.ref_t.size:
            curves += [(0, sec(s.ref_t), s.ref_qdd[:, k], '--', f'q{k + 1} accel ref'),
                       (1, sec(s.ref_t), s.ref_tau[:, k], '--', f'tau{k + 1} feedforward')]
        if s.cmd_t.size and not s.js_t.size:
            curves.append((1, sec(s.cmd_t), s.cmd_tau[:, k], '-', f'tau{k + 1} command'))
    two_panels('accel_torque.png', ('gimbal acceleration [rad/s^2]', 'torque [N m]'), curves)

    # Contact-point trace on the plane (Fig. 2.26).
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(s.odom_p[:, 0], s.odom_p[:, 1], label='contact point (measured)')
    if s.shell_p.size:
        ax.plot(s.shell_p[:, 0], s.shell_p[:, 1], '--', label='reference')
    if s.contact_path.size:
        ax.plot(s.contact_path[:, 0], s.contact_path[:, 1], 'o:', ms=4, label='contact path')
    if s.goal_path.size:
        ax.plot(s.goal_path[:, 0], s.goal_path[:, 1], 'x', ms=9, label='goal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True)
    ax.legend(loc='best', fontsize='small')
    save(fig, 'contact_plane.png')

    # Contact-point trace on the sphere, shell frame (Fig. 2.27): c = R^T (-e_z).
    fig = plt.figure(figsize=(6, 6))
    ax3 = fig.add_subplot(projection='3d')
    if s.odom_q.size:
        c = contact_on_shell(s.odom_q)
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
        ax3.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v),
                           color='0.85', linewidth=0.5)
        ax3.plot(c[:, 0], c[:, 1], c[:, 2], label='contact point on the shell')
        ax3.scatter(*c[0], marker='o', label='start')
        ax3.scatter(*c[-1], marker='x', label='end')
        ax3.legend(loc='best', fontsize='small')
    ax3.set_xlabel('x_s')
    ax3.set_ylabel('y_s')
    ax3.set_zlabel('z_s')
    save(fig, 'contact_sphere.png')

    # Tracking error.
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(sec(s.odom_t), tracking_error(s))
    ax.set_xlabel('t [s]')
    ax.set_ylabel('centre tracking error [m]')
    ax.grid(True)
    save(fig, 'tracking_error.png')
    return files
