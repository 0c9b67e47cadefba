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
Perturbation scenarios of the FAT tracking controller, each with and without adaptation.

``fat_scenarios --out DIR`` plans a 2 m polyline (two 1 m straight segments with rest at the
vertex), runs the closed loop without ROS (``core/harness.py``: controller at 200 Hz with
zero-order hold, plant at 1 kHz) in every scenario with the adaptive and the non-adaptive
controller, and writes:

* ``DIR/fat_metrics.csv`` and ``DIR/fat_metrics.md``: final position error at rest, RMS and
  maximum tracking error, peak torque, saturation, largest pendulum lean and weight norm;
* ``DIR/fat_<scenario>.png``: path, tracking error, torques and the pendulum's angle from the
  vertical (its internal dynamics stay bounded), adaptive vs non-adaptive
  (in the spirit of the thesis's Figs 2.26-2.27).

The scenarios and their values are ours (the thesis's are unknown, THESIS_NOTES Sec. 8):
nominal; plant masses and inertias +20 % and -20 % off the controller's model; viscous rolling
resistance; a 2 deg slope; a time-varying external torque on the shell; measurement noise.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
import math
import os
import sys
import time
from typing import Optional, Sequence

import numpy as np

from ros_sphere_robot.core.controller import ControllerParams
from ros_sphere_robot.core.harness import ClosedLoopResult, run_closed_loop, TrackingMetrics
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.perturbations import (DisturbanceTorque, MeasurementNoise,
                                                 Perturbations)
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline, Trajectory

__all__ = ['Scenario', 'SCENARIOS', 'PATH_VERTICES', 'PLAN_LIMITS', 'scenario_trajectory',
           'run_scenario', 'main']

#: The 2 m test path: (0, 0) -> (1, 0) -> (1.6, 0.8), rest at the vertex [m].
PATH_VERTICES = ((1.0, 0.0), (1.6, 0.8))
#: Swing durations from a 0.5 N m feedforward torque limit (about 2 s per segment).
PLAN_LIMITS = PlanLimits(max_torque_nm=0.5)
#: Rest after the reference ends before the final error is measured [s].
SETTLE_S = 4.0


@dataclass(frozen=True)
class Scenario:
    """
    One perturbation scenario.

    Attributes
    ----------
    name : str
        Short identifier (file names).
    title : str
        Human-readable description.
    plant : SphereParams
        True plant parameters (the controller keeps the nominal model).
    perturbations : Perturbations
        Plant perturbations and measurement noise.

    """

    name: str
    title: str
    plant: SphereParams
    perturbations: Perturbations


def _scenarios() -> tuple[Scenario, ...]:
    nominal = SphereParams()
    return (
        Scenario('nominal', 'nominal (plant = model)', nominal, Perturbations()),
        Scenario('mass_plus20', 'plant masses and inertias +20 %', nominal.scaled(1.2, 1.2),
                 Perturbations()),
        Scenario('mass_minus20', 'plant masses and inertias -20 %', nominal.scaled(0.8, 0.8),
                 Perturbations()),
        Scenario('rolling', 'rolling resistance 0.02 N m s/rad', nominal,
                 Perturbations(rolling_resistance=0.02)),
        Scenario('slope', '2 deg slope (downhill 28.6 deg from x)', nominal,
                 Perturbations(slope=math.radians(2.0), slope_direction=0.5)),
        Scenario('disturbance', 'torque 0.01 + 0.03 sin(2 pi 0.5 t) N m on the shell', nominal,
                 Perturbations(disturbance=DisturbanceTorque(
                     bias=(0.01, 0.0, 0.0), amplitude=(0.03, 0.03, 0.0), frequency=0.5))),
        Scenario('noise', 'measurement noise (1 mm, 2 mrad, 0.02 rad/s)', nominal,
                 Perturbations(noise=MeasurementNoise(position=1e-3, orientation=2e-3,
                                                      omega=0.02, q=2e-3, q_dot=0.02))),
    )


SCENARIOS: tuple[Scenario, ...] = _scenarios()


def scenario_trajectory(params: Optional[SphereParams] = None) -> Trajectory:
    """Plan the 2 m test polyline from rest at the origin (nominal model by default)."""
    p = SphereParams() if params is None else params
    return plan_polyline(SphereState.at_rest(), np.array(PATH_VERTICES), p, PLAN_LIMITS)


def run_scenario(scenario: Scenario, adaptive: bool, trajectory: Trajectory,
                 controller_params: Optional[ControllerParams] = None, seed: int = 0,
                 settle_s: float = SETTLE_S) -> tuple[ClosedLoopResult, TrackingMetrics]:
    """
    Run one scenario with the adaptive or the non-adaptive controller.

    Parameters
    ----------
    scenario : Scenario
        Plant and perturbations.
    adaptive : bool
        FAT compensation on or off (everything else identical).
    trajectory : Trajectory
        Reference (``scenario_trajectory()``).
    controller_params : ControllerParams, optional
        Base controller parameters (default ``ControllerParams()``, nominal model).
    seed : int
        Noise seed.
    settle_s : float
        Rest after the reference ends [s].

    Returns
    -------
    result : ClosedLoopResult
    metrics : TrackingMetrics

    """
    base = ControllerParams() if controller_params is None else controller_params
    cp = replace(base, adaptive=adaptive)
    res = run_closed_loop(trajectory, scenario.plant, None, scenario.perturbations, cp,
                          settle_s=settle_s, seed=seed)
    return res, res.metrics(scenario.plant.shell_radius)


def _plot(path: str, scenario: Scenario, runs: dict[str, ClosedLoopResult]) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(13.0, 3.2), dpi=75)
    ref = runs['adaptive'].reference
    axes[0].plot(ref[:, 0], ref[:, 1], 'k--', lw=1.0, label='reference')
    styles = {'non-adaptive': ('tab:red', 'non-adaptive'), 'adaptive': ('tab:blue', 'FAT')}
    for key, res in runs.items():
        color, label = styles[key]
        axes[0].plot(res.state[:, 0], res.state[:, 1], color=color, lw=1.2, label=label)
        axes[1].plot(res.t, 1e3 * res.tracking_error, color=color, lw=1.0, label=label)
        axes[2].plot(res.t, res.torque[:, 0], color=color, lw=0.9, label=f'{label} tau1')
        axes[2].plot(res.t, res.torque[:, 1], color=color, lw=0.9, ls=':',
                     label=f'{label} tau2')
        axes[3].plot(res.t, np.degrees(res.lean), color=color, lw=1.0, label=label)
    axes[0].set_xlabel('x [m]')
    axes[0].set_ylabel('y [m]')
    axes[0].set_aspect('equal', adjustable='datalim')
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel('t [s]')
    axes[1].set_ylabel('|p - p_ref| [mm]')
    axes[1].set_yscale('log')
    axes[1].set_ylim(bottom=1e-3)
    axes[2].set_xlabel('t [s]')
    axes[2].set_ylabel('torque [N m]')
    axes[2].legend(fontsize=6, ncol=2)
    axes[3].set_xlabel('t [s]')
    axes[3].set_ylabel('pendulum angle from vertical [deg]')
    axes[3].legend(fontsize=7)
    for ax in axes:
        ax.grid(True, lw=0.3)
    fig.suptitle(scenario.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


_COLUMNS = ('scenario', 'controller', 'final_error_mm', 'rms_error_mm', 'max_error_mm',
            'peak_torque_nm', 'saturated_pct', 'max_lean_deg', 'max_weight_norm')


def _row(name: str, controller: str, m: TrackingMetrics) -> tuple[str, ...]:
    return (name, controller, f'{1e3 * m.final_position_error:.3f}',
            f'{1e3 * m.rms_tracking_error:.2f}', f'{1e3 * m.max_tracking_error:.2f}',
            f'{m.peak_torque:.3f}', f'{100.0 * m.saturated_fraction:.1f}',
            f'{math.degrees(m.max_lean):.1f}', f'{m.max_weight_norm:.1f}')


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the scenarios, write the metrics table and the plots; return the exit status."""
    parser = argparse.ArgumentParser(
        prog='fat_scenarios',
        description='Closed-loop perturbation scenarios of the FAT tracking controller, each '
                    'with and without adaptation (no ROS). Writes fat_metrics.csv, '
                    'fat_metrics.md and fat_<scenario>.png to --out.')
    parser.add_argument('--out', default='fat_scenarios_out',
                        help='output directory (created; default: %(default)s)')
    parser.add_argument('--scenarios', default='all',
                        help='comma-separated subset of: '
                             + ', '.join(s.name for s in SCENARIOS) + ' (default: all)')
    parser.add_argument('--plots', default='all',
                        help="scenarios to plot: 'all', 'none' or a comma-separated list")
    parser.add_argument('--seed', type=int, default=0, help='noise seed (default: 0)')
    parser.add_argument('--settle', type=float, default=SETTLE_S,
                        help='rest after the reference ends [s] (default: %(default)s)')
    args = parser.parse_args(argv)

    wanted = [s.name for s in SCENARIOS] if args.scenarios == 'all' \
        else [w.strip() for w in args.scenarios.split(',') if w.strip()]
    known = {s.name: s for s in SCENARIOS}
    unknown = [w for w in wanted if w not in known]
    if unknown:
        parser.error(f'unknown scenario(s): {", ".join(unknown)}')
    plots = set(wanted) if args.plots == 'all' else set() if args.plots == 'none' \
        else {w.strip() for w in args.plots.split(',') if w.strip()}
    unknown = sorted(plots - set(wanted))
    if unknown:
        parser.error(f'--plots names scenario(s) not run: {", ".join(unknown)}')
    os.makedirs(args.out, exist_ok=True)
    traj = scenario_trajectory()
    rows = []
    drawn = 0
    t_start = time.perf_counter()
    for name in wanted:
        sc = known[name]
        runs = {}
        for adaptive, label in ((False, 'non-adaptive'), (True, 'adaptive')):
            try:
                res, m = run_scenario(sc, adaptive, traj, seed=args.seed, settle_s=args.settle)
            except FloatingPointError as exc:  # SimulationError: report the blow-up
                print(f'{name:14s} {label:13s} FAILED: {exc}')
                rows.append((name, label) + ('nan',) * (len(_COLUMNS) - 2))
                continue
            runs[label] = res
            rows.append(_row(name, label, m))
            print(f'{name:14s} {label:13s} final {1e3 * m.final_position_error:8.3f} mm  '
                  f'rms {1e3 * m.rms_tracking_error:7.2f} mm  '
                  f'max {1e3 * m.max_tracking_error:7.2f} mm  peak tau {m.peak_torque:.3f} N m')
        if name in plots and len(runs) == 2:
            _plot(os.path.join(args.out, f'fat_{name}.png'), sc, runs)
            drawn += 1
    with open(os.path.join(args.out, 'fat_metrics.csv'), 'w', encoding='utf-8') as fh:
        fh.write(','.join(_COLUMNS) + '\n')
        for r in rows:
            fh.write(','.join(r) + '\n')
    with open(os.path.join(args.out, 'fat_metrics.md'), 'w', encoding='utf-8') as fh:
        fh.write('| ' + ' | '.join(_COLUMNS) + ' |\n')
        fh.write('|' + '---|' * len(_COLUMNS) + '\n')
        for r in rows:
            fh.write('| ' + ' | '.join(r) + ' |\n')
    print(f'wrote {args.out}/fat_metrics.csv, fat_metrics.md and {drawn} plot(s) '
          f'in {time.perf_counter() - t_start:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
