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
``gp_tables``: our analogues of the thesis's Tables 2.1, 3.1 and 3.2 (planner versus optimum).

For the hoop-pendulum of the example robot, the cart-pole and the planar ballbot
(:mod:`ros_sphere_robot.core.reduced`, default parameters), over a grid of durations and of
moves from small to near the reach, the tool plans each move with the geometric-phase planner
and solves the minimum-effort optimal-control problem with the same boundary conditions
(:mod:`ros_sphere_robot.core.optimal`), in the same run, and writes a Markdown document with

* the reach ``phi_max(T)`` of one swing per system and duration;
* per system: ``J_gp`` of the thesis's B(4, 4) swing and of the optimised swing
  (``shape='optimised'``), ``J_opt``, the ratios, the planning times (median of repeats) and
  the speed-ups, plus the degree-convergence of ``J_opt``.

Usage::

    gp_tables --out docs/tables.md            # the documented command (about 5 s here)
    gp_tables --quick                         # a small grid to stdout
    gp_tables --with-bvp --systems hoop       # adds the Pontryagin (solve_bvp) cross-check

The thesis's own table values are unknown (THESIS_NOTES Sec. 8): these are ours.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from typing import Any, Callable, Sequence

import numpy as np

from ros_sphere_robot.core.errors import ConvergenceError
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.optimal import solve_minimum_effort
from ros_sphere_robot.core.planner import GeometricPhasePlanner
from ros_sphere_robot.core.reduced import BaseFibreSystem, CartPole, HoopPendulum, PlanarBallbot
import scipy

__all__ = ['SYSTEMS', 'make_tables', 'main']

#: name -> (table label, factory)
SYSTEMS: dict[str, tuple[str, Callable[[], BaseFibreSystem]]] = {
    'hoop': ('Table 2.1 analogue: hoop-pendulum (example robot, straight rolling)',
             lambda: HoopPendulum.from_sphere(SphereParams())),
    'cartpole': ('Table 3.1 analogue: cart-pole (pole hanging)', CartPole),
    'ballbot': ('Table 3.2 analogue: planar ballbot (body above the ball)', PlanarBallbot),
}
_DURATIONS = {'hoop': (0.5, 1.0, 2.0, 4.0), 'cartpole': (0.5, 1.0, 2.0),
              'ballbot': (0.5, 1.0, 2.0)}
_FRACTIONS = (0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99)


def _median_time(fun: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times = []
    out = None
    for _ in range(max(1, repeat)):
        t0 = time.process_time()
        out = fun()
        times.append(time.process_time() - t0)
    return statistics.median(times), out


def _system_table(key: str, durations: Sequence[float], fractions: Sequence[float],
                  repeat_gp: int, repeat_opt: int, degree: int, with_bvp: bool) -> list[str]:
    label, factory = SYSTEMS[key]
    system = factory()
    planner = GeometricPhasePlanner(system)
    optimised = GeometricPhasePlanner(system, shape='optimised')
    unit = system.fibre_unit
    head = ['T [s]', '% reach', f'phi_des [{unit}]', 'theta_m [rad]', 'J_gp', 'J_opt',
            'J_gp/J_opt', 'J_gp*/J_opt', 'conv J_opt', 'seed', 't theta_m [ms]', 't plan [ms]',
            't plan* [ms]', 't opt [ms]', 'speed-up', 'speed-up*']
    if with_bvp:
        head += ['J_bvp/J_opt - 1', 't bvp [ms]']
    lines = [f'### {label}', '',
             f'`{system!r}`', '',
             f'Linearisation: a = {system.a:.6g} 1/s^2, b = {system.b:.6g}; amplitude cap '
             f'{planner.amplitude_cap:.4g} rad.', '',
             '| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    worst: dict[float, float] = {}
    worst_opt: dict[float, float] = {}
    speedups: list[tuple[float, float, float]] = []
    for T in durations:
        reach = planner.reach(T).phi_max
        for frac in fractions:
            phi = frac * reach
            t_solve, _ = _median_time(lambda: planner.solve_amplitude(phi, T), repeat_gp)
            t_plan, plan = _median_time(lambda: planner.plan(phi, T), repeat_gp)
            t_star, star = _median_time(lambda: optimised.plan(phi, T), repeat_gp)
            try:
                t_opt, opt = _median_time(
                    lambda: solve_minimum_effort(system, phi, T, degree=degree), repeat_opt)
                richer = solve_minimum_effort(system, phi, T, degree=degree + 8, seed='planner')
            except ConvergenceError as exc:
                lines.append(f'| {T:g} | {100 * frac:g} | {phi:.5g} | optimal solve failed: '
                             f'{exc} |')
                continue
            ratio = plan.cost / opt.cost
            ratio_star = star.cost / opt.cost
            worst[frac] = max(worst.get(frac, 0.0), ratio)
            worst_opt[frac] = max(worst_opt.get(frac, 0.0), ratio_star)
            speedups.append((t_opt / t_plan, t_opt / t_solve, t_opt / t_star))
            row = [f'{T:g}', f'{100 * frac:g}', f'{phi:.5g}', f'{plan.theta_m:+.4f}',
                   f'{plan.cost:.6g}', f'{opt.cost:.6g}', f'{ratio:.5f}',
                   f'{ratio_star:.5f}' + ('' if star.shape == 'optimised' else ' (B44)'),
                   f'{abs(opt.cost / richer.cost - 1.0):.1e}', opt.seed, f'{1e3 * t_solve:.3f}',
                   f'{1e3 * t_plan:.3f}', f'{1e3 * t_star:.3f}', f'{1e3 * t_opt:.1f}',
                   f'{t_opt / t_plan:.0f}x', f'{t_opt / t_star:.0f}x']
            if with_bvp:
                try:
                    t_bvp, bvp = _median_time(lambda: solve_minimum_effort(
                        system, phi, T, method='pontryagin', tol=1e-6), 1)
                    row += [f'{bvp.cost / opt.cost - 1.0:+.1e}', f'{1e3 * t_bvp:.0f}']
                except (RuntimeError, ValueError) as exc:
                    row += [f'failed ({type(exc).__name__})', '-']
            lines.append('| ' + ' | '.join(row) + ' |')
    lines += ['', 'Worst J_gp/J_opt over the durations, B(4, 4) swing: ' + ', '.join(
        f'{100 * f:g} %: {r:.4f}' for f, r in sorted(worst.items())) + '.', '',
        'Worst J_gp*/J_opt over the durations, optimised swing: ' + ', '.join(
        f'{100 * f:g} %: {r:.4f}' for f, r in sorted(worst_opt.items())) + '.', '']
    if speedups:
        plan_x = sorted(x for x, _, _ in speedups)
        solve_x = sorted(x for _, x, _ in speedups)
        star_x = sorted(x for _, _, x in speedups)
        lines += [f'Speed-up over the direct optimal solve: t opt / t plan min '
                  f'{plan_x[0]:.0f}x, median {statistics.median(plan_x):.0f}x; '
                  f't opt / t plan* (optimised swing) min {star_x[0]:.0f}x, median '
                  f'{statistics.median(star_x):.0f}x; '
                  f't opt / t theta_m min {solve_x[0]:.0f}x, median '
                  f'{statistics.median(solve_x):.0f}x.', '']
    return lines


def _reach_table(keys: Sequence[str]) -> list[str]:
    durations = (0.25, 0.5, 1.0, 2.0, 4.0)
    head = ['system'] + [f'T = {T:g} s' for T in durations]
    lines = ['### Reach of one swing: phi_max(T) (theta_m at the maximum; * = set by the '
             'amplitude cap)', '', '| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for key in keys:
        system = SYSTEMS[key][1]()
        planner = GeometricPhasePlanner(system)
        cells = [f'{system.name} [{system.fibre_unit}]']
        for T in durations:
            r = planner.reach(T)
            cells.append(f'{r.phi_max:.4g} ({r.theta_m:.3f}{"*" if r.capped else ""})')
        lines.append('| ' + ' | '.join(cells) + ' |')
    return lines + ['']


def make_tables(keys: Sequence[str], fractions: Sequence[float],
                durations: Sequence[float] | None, repeat_gp: int, repeat_opt: int,
                degree: int, with_bvp: bool, command: str) -> str:
    """
    Return the Markdown document of the tables.

    Parameters
    ----------
    keys : sequence of str
        Systems (keys of :data:`SYSTEMS`).
    fractions : sequence of float
        Moves as fractions of the reach of each duration.
    durations : sequence of float or None
        Durations [s]; None: the per-system defaults.
    repeat_gp, repeat_opt : int
        Repeats of the timed planner / optimal solves (the median is reported).
    degree : int
        Polynomial degree of the direct optimal-control transcription.
    with_bvp : bool
        Also solve the Pontryagin BVP (slow) as a cross-check.
    command : str
        The command line, recorded in the document.

    Returns
    -------
    str
        Markdown.

    """
    lines = ['# Geometric-phase planner versus minimum-effort optimal control', '',
             f'Generated by `{command}` (ros_sphere_robot.tools.gp_tables); do not edit.', '',
             f'Machine: {platform.machine()}, {os.cpu_count()} cores, Python '
             f'{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}. '
             'Timings are medians of repeated calls in one process, measured as process CPU '
             'time (time.process_time, so that other jobs sharing the cores do not inflate '
             'the longer solves) with single-threaded BLAS (OPENBLAS_NUM_THREADS=1), Python '
             'overhead included.', '',
             'Definitions: both methods solve the same rest-to-rest problem (theta, theta_dot, '
             'phi_dot zero at both ends, phi: 0 -> phi_des in T) and report '
             'J = 1/2 int u^2 dt, u = theta_ddot (thesis eq. (2.30)). `% reach` is phi_des '
             'as a fraction of phi_max(T), the largest phase of one swing. '
             '`t theta_m`: the amplitude root-find alone; `t plan`: the full plan (root-find, '
             'checks and the dense grid used by sample(t)); `J_gp*`, `t plan*`, `speed-up*`: '
             'the same for the optimised swing (shape=\'optimised\', "(B44)" where it fell '
             'back to the B(4, 4) swing); `t opt`: the direct '
             '(pseudospectral, SLSQP) minimum-effort solve seeded by the linear solution '
             '(2.34), falling back to the planner swing when that fails (column `seed`); '
             '`conv J_opt`: |J_opt(degree) / J_opt(degree + 8) - 1|, the transcription '
             'error; speed-up = t opt / t plan. With --with-bvp, `J_bvp` is the Pontryagin '
             'solve_bvp optimum (tol 1e-6) seeded by the linear solution.', '']
    lines += _reach_table(keys)
    for key in keys:
        lines += _system_table(key, durations or _DURATIONS[key], fractions, repeat_gp,
                               repeat_opt, degree, with_bvp)
    return '\n'.join(lines).rstrip() + '\n'


def main(argv: Sequence[str] | None = None) -> int:
    """Run the tool (see the module docstring); return the exit status."""
    parser = argparse.ArgumentParser(
        prog='gp_tables', description='Planner versus minimum-effort optimal control: reach, '
        'J_gp, J_opt, ratios and planning times for the hoop-pendulum, cart-pole and planar '
        'ballbot (our analogues of Tables 2.1, 3.1, 3.2 of the thesis).')
    parser.add_argument('--out', default='-',
                        help='output Markdown file (default: stdout), e.g. docs/tables.md')
    parser.add_argument('--systems', nargs='+', choices=tuple(SYSTEMS), default=list(SYSTEMS),
                        help='systems to tabulate')
    parser.add_argument('--fractions', nargs='+', type=float, default=list(_FRACTIONS),
                        help='moves as fractions of the reach (0 < f <= 1)')
    parser.add_argument('--durations', nargs='+', type=float, default=None,
                        help='swing durations [s] (default: per system)')
    parser.add_argument('--repeat-gp', type=int, default=21,
                        help='repeats of the timed planner calls (median reported)')
    parser.add_argument('--repeat-opt', type=int, default=3,
                        help='repeats of the timed optimal solves (median reported)')
    parser.add_argument('--degree', type=int, default=24,
                        help='polynomial degree of the direct optimal-control solve')
    parser.add_argument('--with-bvp', action='store_true',
                        help='add the Pontryagin solve_bvp cross-check (slow)')
    parser.add_argument('--quick', action='store_true',
                        help='small grid: T = 1 s, 10/50/90 %% of the reach, few repeats')
    args = parser.parse_args(argv)
    if os.environ.get('OPENBLAS_NUM_THREADS') != '1' and argv is None:
        # Single-threaded BLAS for both methods (see the document header); numpy is already
        # loaded here, so re-execute the tool with the variable set.
        os.environ['OPENBLAS_NUM_THREADS'] = '1'
        os.execv(sys.executable, [sys.executable, '-m', 'ros_sphere_robot.tools.gp_tables']
                 + sys.argv[1:])
    if any(not 0.0 < f <= 1.0 for f in args.fractions):
        parser.error('--fractions must lie in (0, 1]')
    if args.durations is not None and any(T <= 0.0 for T in args.durations):
        parser.error('--durations must be positive')
    if args.quick:
        args.fractions, args.durations = [0.1, 0.5, 0.9], [1.0]
        args.repeat_gp, args.repeat_opt = 5, 1
    command = 'gp_tables ' + ' '.join(argv if argv is not None else sys.argv[1:])
    text = make_tables(args.systems, args.fractions, args.durations, args.repeat_gp,
                       args.repeat_opt, args.degree, args.with_bvp, command.strip())
    if args.out == '-':
        sys.stdout.write(text)
    else:
        with open(args.out, 'w', encoding='utf-8') as handle:
            handle.write(text)
        print(f'gp_tables: wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
