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
continuous_report: the continuous mode's measured accuracy on the three curved paths (no ROS).

For each path of :mod:`ros_sphere_robot.tools.curve_paths` (the shipped limits of
``config/trajectory_generator.yaml``), it prints one Markdown table:

* the plan: length, time to the goal, slowest speed on the way, largest lean, torque and
  gimbal |q2|, the residual of the full model's shell rows, planning time;
* open loop on the 3-D plant (the feedforward torques alone): the largest and final position
  error, with the torque evaluated continuously (RK4 at 1 kHz, torque at the stage times: the
  plan's own consistency) and held at 200 Hz (as the controller would send it);
* closed loop (the in-process harness, which the lockstep stack reproduces:
  ``test/integration/test_stack.py``): largest tracking error and final error to the goal,
  nominal and under each perturbation of ``tools.fat_scenarios`` (masses and inertias
  +-20 %, rolling resistance, a 2 deg slope, a disturbance torque, measurement noise);
* the polyline mode on the same path (path_input's simplification, the same limits): its
  time to the goal, and how much less the continuous mode takes.

Run: ``ros2 run ros_sphere_robot continuous_report`` (``--paths``, ``--scenarios``,
``--out FILE`` to also write the table, ``--plots DIR`` to draw each path:
``docs/figures/continuous_<path>.png``). Figures are for the machine it runs on (planning
time); the accuracies are deterministic.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import os
import time
from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray
from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.harness import run_closed_loop
from ros_sphere_robot.core.kinematics import quats_to_matrices
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.paths import PathLimits, prepare_path
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import (ContinuousOptions, ContinuousTrajectory,
                                             plan_continuous, plan_polyline,
                                             ReferenceOptions)
from ros_sphere_robot.tools.curve_paths import PATHS
from ros_sphere_robot.tools.fat_scenarios import SCENARIOS

__all__ = ['PathReport', 'open_loop_errors', 'report_path', 'plot_path', 'main',
           'SHIPPED_LIMITS', 'SHIPPED_GIMBAL']

FloatArray = NDArray[np.float64]
#: config/trajectory_generator.yaml's limits.* and reference.* (test_continuous_report checks)
SHIPPED_LIMITS = PlanLimits(max_swing_rad=0.2, max_swing_rate_rad_s=2.0, min_duration_s=0.2,
                            max_duration_s=4.0)
SHIPPED_GIMBAL = ReferenceOptions(max_gimbal_rate_rad_s=24.0)
SETTLE_S = 3.0


@dataclass(frozen=True)
class PathReport:
    """
    Figures of one path (lengths in m, times in s, errors in m, torques in N m).

    ``closed_loop`` maps a scenario name to (largest tracking error, final error to the goal).
    """

    name: str
    length_m: float
    to_goal_s: float
    min_speed_mps: float
    max_lean_rad: float
    max_torque_nm: float
    max_q2_rad: float
    max_residual_nm: float
    planning_ms: float
    open_loop_max_m: float
    open_loop_final_m: float
    held_open_loop_max_m: float
    held_open_loop_final_m: float
    closed_loop: dict[str, tuple[float, float]]
    polyline_s: float

    @property
    def time_saved(self) -> float:
        """Return the fraction of the polyline mode's time the continuous mode saves [-]."""
        return 1.0 - self.to_goal_s / self.polyline_s


def open_loop_errors(traj: ContinuousTrajectory, params: SphereParams,
                     hold_hz: float = 0.0, dt: float = 1e-3) -> tuple[float, float]:
    """
    Return the largest and the final position error of the feedforward alone [m].

    RK4 at ``dt`` on the full model from the plan's first state; the torque at the stage
    times (``hold_hz`` 0) or held over periods of ``1 / hold_hz`` (sampled at their start).
    """
    model = CompiledDynamics(params)
    n = int(round(traj.duration / dt))
    ts = np.arange(n + 1) * dt
    if hold_hz > 0.0:
        held = np.floor(ts * hold_hz + 1e-9) / hold_hz
        tau = traj.sample_many(held).tau_ff
        stages = (tau[:-1], tau[:-1], tau[:-1])
    else:
        stages = (traj.sample_many(ts[:-1]).tau_ff, traj.sample_many(ts[:-1] + 0.5 * dt).tau_ff,
                  traj.sample_many(ts[1:]).tau_ff)
    x = traj.sample(0.0).state_array()
    ref = traj.sample_many(ts).position
    worst = 0.0
    for k in range(n):
        k1 = model.derivative(x, stages[0][k])
        k2 = model.derivative(x + 0.5 * dt * k1, stages[1][k])
        k3 = model.derivative(x + 0.5 * dt * k2, stages[1][k])
        k4 = model.derivative(x + dt * k3, stages[2][k])
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        x[2:6] /= np.linalg.norm(x[2:6])
        worst = max(worst, float(np.hypot(*(x[:2] - ref[k + 1]))))
    return worst, float(np.hypot(*(x[:2] - ref[-1])))


def _polyline_duration(points: FloatArray, params: SphereParams) -> float:
    """Duration of the polyline mode's plan of the same path (path_input's simplification)."""
    poly = np.vstack([[0.0, 0.0], points])
    prepared = prepare_path(poly[0], poly, PathLimits())
    return plan_polyline(SphereState.at_rest(), prepared.vertices[1:], params, SHIPPED_LIMITS,
                         SHIPPED_GIMBAL).duration


def report_path(name: str, points: FloatArray, scenarios: Sequence[str] = (),
                params: SphereParams = SphereParams()) -> PathReport:
    """
    Measure one path: plan, open loop, closed loop (nominal and ``scenarios``), polyline.

    Parameters
    ----------
    name : str
        Its name (for the table).
    points : ndarray, shape (M, 2)
        Path points after the start (0, 0), heading +x at the start [m].
    scenarios : sequence of str
        Names of ``tools.fat_scenarios.SCENARIOS`` to run besides the nominal loop.
    params : SphereParams
        The robot (the plan's model and the nominal plant).

    Returns
    -------
    PathReport

    """
    known = {s.name: s for s in SCENARIOS}
    start = SphereState.at_rest()
    for _ in range(2):         # the second is timed (the first loads kernels and caches)
        t0 = time.perf_counter()
        traj = plan_continuous(start, points, params, SHIPPED_LIMITS, ContinuousOptions(),
                               SHIPPED_GIMBAL)
        planning_ms = 1e3 * (time.perf_counter() - t0)
    A = traj.arrays
    speed = np.hypot(*A.omega[:, :2].T) * params.shell_radius
    moving = np.flatnonzero(speed > 1e-3)
    ol_max, ol_final = open_loop_errors(traj, params)
    hold_max, hold_final = open_loop_errors(traj, params, hold_hz=200.0)
    goal = np.asarray(points, dtype=float)[-1]
    closed = {}
    for sc_name in ('nominal',) + tuple(s for s in scenarios if s != 'nominal'):
        sc = known[sc_name]
        res = run_closed_loop(traj, sc.plant, model_params=params,
                              perturbations=sc.perturbations, settle_s=SETTLE_S)
        m = res.metrics(params.shell_radius)
        closed[sc_name] = (m.max_tracking_error, float(np.hypot(*(res.state[-1, :2] - goal))))
    return PathReport(
        name=name, length_m=traj.info.length_m, to_goal_s=float(A.t[moving[-1]]),
        min_speed_mps=traj.info.min_speed_mps, max_lean_rad=traj.info.max_lean_rad,
        max_torque_nm=traj.info.max_torque_nm, max_q2_rad=float(np.abs(A.q[:, 1]).max()),
        max_residual_nm=traj.info.max_residual_nm, planning_ms=planning_ms,
        open_loop_max_m=ol_max, open_loop_final_m=ol_final, held_open_loop_max_m=hold_max,
        held_open_loop_final_m=hold_final, closed_loop=closed,
        polyline_s=_polyline_duration(points, params))


def plot_path(name: str, points: FloatArray, out_dir: str,
              params: SphereParams = SphereParams()) -> str:
    """
    Draw one path's plan and nominal closed loop; return the PNG's path.

    Three panels: the floor plane (input points, the planned centre, the closed loop); the
    speed and the lean (its part toward the centre of the turn and its magnitude) over time;
    the gimbal angle q2 and the torques over time. matplotlib (Agg) is imported here only.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    traj = plan_continuous(SphereState.at_rest(), points, params, SHIPPED_LIMITS,
                           ContinuousOptions(), SHIPPED_GIMBAL)
    res = run_closed_loop(traj, params, settle_s=SETTLE_S)
    A = traj.arrays
    speed = np.hypot(*A.omega[:, :2].T) * params.shell_radius
    q1, q2 = A.q[:, 0], A.q[:, 1]
    body = np.column_stack([-np.sin(q1) * np.cos(q2), np.sin(q2), -np.cos(q1) * np.cos(q2)])
    axis = np.einsum('nij,nj->ni', quats_to_matrices(A.quaternion), body)
    vel = np.column_stack([A.omega[:, 1], -A.omega[:, 0]])
    left = np.column_stack([-vel[:, 1], vel[:, 0]]) / np.maximum(
        np.hypot(*vel.T), 1e-9)[:, None]
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    pts = np.vstack([[0.0, 0.0], points])
    ax[0].plot(pts[:, 0], pts[:, 1], '.', ms=2, color='0.6', label='goal path points')
    ax[0].plot(A.position[:, 0], A.position[:, 1], label='planned centre')
    ax[0].plot(res.state[:, 0], res.state[:, 1], '--', label='closed loop (FAT, 3-D plant)')
    ax[0].set_aspect('equal')
    ax[0].set_xlabel('x [m]')
    ax[0].set_ylabel('y [m]')
    ax[0].legend(loc='lower right', fontsize=7)
    ax[0].set_title(f'{name}: {traj.info.length_m:.2f} m without a stop')
    ax[1].plot(A.t, speed, label='speed [m/s]')
    ax[1].plot(A.t, np.einsum('ij,ij->i', axis[:, :2], left), label='lean to the left [-]')
    ax[1].plot(A.t, np.hypot(*axis[:, :2].T), ':', label='lean, magnitude [-]')
    ax[1].set_xlabel('t [s]')
    ax[1].legend(fontsize=8)
    ax[1].set_title('the lean starts before the motion, leans into turns')
    ax[2].plot(A.t, np.degrees(q2), label='gimbal q2 [deg]')
    ax2 = ax[2].twinx()
    ax2.plot(A.t, A.tau_ff[:, 0], color='C2', lw=0.8, label='tau1 [N m]')
    ax2.plot(A.t, A.tau_ff[:, 1], color='C3', lw=0.8, label='tau2 [N m]')
    ax[2].set_xlabel('t [s]')
    ax[2].set_ylabel('q2 [deg]')
    ax2.set_ylabel('feedforward torque [N m]')
    ax[2].legend(loc='upper left', fontsize=8)
    ax2.legend(loc='upper right', fontsize=8)
    ax[2].set_title(f'residual {traj.info.max_residual_nm:.1e} N m')
    fig.tight_layout()
    path = os.path.join(out_dir, f'continuous_{name}.png')
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _table(reports: Sequence[PathReport]) -> str:
    names = [r.name for r in reports]
    rows = [('length [m]', [f'{r.length_m:.2f}' for r in reports]),
            ('time to the goal [s]', [f'{r.to_goal_s:.2f}' for r in reports]),
            ('polyline mode, same path [s]', [f'{r.polyline_s:.2f}' for r in reports]),
            ('time saved', [f'{100 * r.time_saved:.0f} %' for r in reports]),
            ('slowest on the way [m/s]', [f'{r.min_speed_mps:.3f}' for r in reports]),
            ('largest lean [rad]', [f'{r.max_lean_rad:.3f}' for r in reports]),
            ('largest torque [N m]', [f'{r.max_torque_nm:.3f}' for r in reports]),
            ('largest gimbal abs(q2) [deg]',
             [f'{np.degrees(r.max_q2_rad):.1f}' for r in reports]),
            ('shell residual [N m]', [f'{r.max_residual_nm:.1e}' for r in reports]),
            ('planning [ms]', [f'{r.planning_ms:.0f}' for r in reports]),
            ('open loop, continuous torque: max / final [mm]',
             [f'{1e3 * r.open_loop_max_m:.4f} / {1e3 * r.open_loop_final_m:.4f}'
              for r in reports]),
            ('open loop, torque held at 200 Hz: max / final [mm]',
             [f'{1e3 * r.held_open_loop_max_m:.2f} / {1e3 * r.held_open_loop_final_m:.2f}'
              for r in reports])]
    for sc in reports[0].closed_loop:
        rows.append((f'closed loop {sc}: max tracking / final [mm]',
                     [f'{1e3 * r.closed_loop[sc][0]:.2f} / {1e3 * r.closed_loop[sc][1]:.2f}'
                      for r in reports]))
    out = ['| | ' + ' | '.join(names) + ' |', '|---|' + '---|' * len(names)]
    out += [f'| {label} | ' + ' | '.join(cells) + ' |' for label, cells in rows]
    return '\n'.join(out)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Measure the paths asked for and print (and write) the table; return the exit status."""
    parser = argparse.ArgumentParser(
        prog='continuous_report',
        description="The continuous mode's plans, open-loop and closed-loop accuracy on the "
                    'three curved paths, against the polyline mode (no ROS).')
    parser.add_argument('--paths', default='all',
                        help='comma-separated subset of: ' + ', '.join(PATHS)
                             + ' (default: all)')
    parser.add_argument('--scenarios', default='all',
                        help="perturbations besides nominal: 'all', 'none' or a comma-"
                             'separated subset of: ' + ', '.join(s.name for s in SCENARIOS))
    parser.add_argument('--out', default='', help='also write the table to this file')
    parser.add_argument('--plots', default='',
                        help='also draw each path into DIR/continuous_<path>.png')
    args = parser.parse_args(argv)
    paths = list(PATHS) if args.paths == 'all' else \
        [p.strip() for p in args.paths.split(',') if p.strip()]
    unknown = [p for p in paths if p not in PATHS]
    if unknown or not paths:
        parser.error(f'unknown path(s): {", ".join(unknown) or "none given"}')
    names = [s.name for s in SCENARIOS]
    scenarios = names if args.scenarios == 'all' else [] if args.scenarios == 'none' else \
        [s.strip() for s in args.scenarios.split(',') if s.strip()]
    unknown = [s for s in scenarios if s not in names]
    if unknown:
        parser.error(f'unknown scenario(s): {", ".join(unknown)}')
    reports = [report_path(p, PATHS[p](), scenarios) for p in paths]
    table = _table(reports)
    print(table)
    if args.out:
        with open(args.out, 'w') as f:
            f.write(table + '\n')
    if args.plots:
        os.makedirs(args.plots, exist_ok=True)
        for p in paths:
            print('wrote', plot_path(p, PATHS[p](), args.plots))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
