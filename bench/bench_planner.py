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
Benchmark of the geometric-phase planner against the minimum-effort optimal-control baseline.

Run: ``python bench/bench_planner.py`` (``--help`` for options). Prints figures; it is not a
pass/fail test. Both methods run on the same problems in the same process: for each reduced
system (hoop-pendulum of the example robot, cart-pole, planar ballbot), durations
0.5 / 1 / 2 s and moves of 10 / 50 / 90 % of the reach. Reported per case: the median time of
the theta_m root-find, of the full plan (root-find plus the dense grid behind sample(t)), of
one sample(t) call on a 200 Hz grid, of the full plan with the optimised swing
(``shape='optimised'``: root-find, KKT Newton, dense grid) and of the direct (pseudospectral)
optimal solve; the speed-ups t_opt / t_plan and t_opt / t_plan*; with ``--bvp`` also the
Pontryagin ``solve_bvp`` baseline. Times are
process CPU time (``time.process_time``) with single-threaded BLAS (the script re-executes
itself with ``OPENBLAS_NUM_THREADS=1``): on shared cores wall-clock time penalises the longer
optimal solves, which get descheduled, far more than the sub-millisecond plans.
Targets from the brief: theta_m solve <= 0.2 ms median; >= 50x faster than the
optimal-control baseline on every case.
"""

import argparse
import os
import statistics
import sys
import time

import numpy as np
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.optimal import solve_minimum_effort
from ros_sphere_robot.core.planner import GeometricPhasePlanner
from ros_sphere_robot.core.reduced import CartPole, HoopPendulum, PlanarBallbot


def _median(fun, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fun()
        times.append(time.process_time() - t0)
    return statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=51,
                        help='repeats of each planner timing (median reported; default 51)')
    parser.add_argument('--repeat-opt', type=int, default=3,
                        help='repeats of each optimal-control timing (default 3)')
    parser.add_argument('--bvp', action='store_true',
                        help='also time the Pontryagin solve_bvp baseline (slow)')
    args = parser.parse_args(argv)
    if os.environ.get('OPENBLAS_NUM_THREADS') != '1' and argv is None:
        # Single-threaded BLAS for both methods: the optimal solves' small matrix products
        # otherwise spin a second BLAS thread, which on 2 shared cores inflates their time.
        os.environ['OPENBLAS_NUM_THREADS'] = '1'
        os.execv(sys.executable, [sys.executable] + sys.argv)

    systems = [HoopPendulum.from_sphere(SphereParams()), CartPole(), PlanarBallbot()]
    solve_times, ratios, solve_ratios, bvp_ratios, star_ratios = [], [], [], [], []
    plan_times, star_times = [], []
    print(f'{"system":15s} {"T":>4s} {"reach":>6s} {"theta_m":>9s} {"plan":>9s} '
          f'{"sample200":>9s} {"plan*":>9s} {"opt":>9s} {"speed-up":>9s} {"speed-up*":>9s}'
          + (f' {"bvp":>9s} {"speed-up":>9s}' if args.bvp else ''))
    print(f'{"":15s} {"[s]":>4s} {"[%]":>6s} {"[ms]":>9s} {"[ms]":>9s} {"[ms]":>9s} '
          f'{"[ms]":>9s} {"[ms]":>9s} {"[x]":>9s} {"[x]":>9s}')
    for system in systems:
        planner = GeometricPhasePlanner(system)
        optimised = GeometricPhasePlanner(system, shape='optimised')
        for T in (0.5, 1.0, 2.0):
            reach = planner.reach(T).phi_max
            t_grid = np.arange(0.0, T, 1.0 / 200.0)
            for frac in (0.1, 0.5, 0.9):
                phi = frac * reach
                planner.plan(phi, T)  # warm up
                t_solve = _median(lambda: planner.solve_amplitude(phi, T), args.repeat)
                t_plan = _median(lambda: planner.plan(phi, T), args.repeat)
                plan = planner.plan(phi, T)
                t_sample = _median(lambda: plan.sample(t_grid), args.repeat)
                optimised.plan(phi, T)  # warm up
                t_star = _median(lambda: optimised.plan(phi, T), args.repeat)
                t_opt = _median(lambda: solve_minimum_effort(system, phi, T), args.repeat_opt)
                solve_times.append(t_solve)
                plan_times.append(t_plan)
                star_times.append(t_star)
                ratios.append(t_opt / t_plan)
                star_ratios.append(t_opt / t_star)
                solve_ratios.append(t_opt / t_solve)
                line = (f'{system.name:15s} {T:4.1f} {100 * frac:6.0f} {1e3 * t_solve:9.3f} '
                        f'{1e3 * t_plan:9.3f} {1e3 * t_sample:9.3f} {1e3 * t_star:9.3f} '
                        f'{1e3 * t_opt:9.1f} {t_opt / t_plan:9.0f} {t_opt / t_star:9.0f}')
                if args.bvp:
                    try:
                        t_bvp = _median(lambda: solve_minimum_effort(
                            system, phi, T, method='pontryagin', tol=1e-6), 1)
                        line += f' {1e3 * t_bvp:9.0f} {t_bvp / t_plan:9.0f}'
                        bvp_ratios.append(t_bvp / t_plan)
                    except (RuntimeError, ValueError) as exc:
                        line += f'  failed: {type(exc).__name__}'
                print(line, flush=True)
    med = statistics.median(solve_times)
    print(f'\ntheta_m solve: median {1e3 * med:.3f} ms, max {1e3 * max(solve_times):.3f} ms '
          f'over {len(solve_times)} cases (target <= 0.2 ms median)')
    print(f'full plan: median {1e3 * statistics.median(plan_times):.3f} ms, max '
          f'{1e3 * max(plan_times):.3f} ms (B(4, 4) swing); median '
          f'{1e3 * statistics.median(star_times):.3f} ms, max {1e3 * max(star_times):.3f} ms '
          f'(optimised swing)')
    print(f'speed-up t_opt / t_plan (direct baseline): min {min(ratios):.0f}x, median '
          f'{statistics.median(ratios):.0f}x (target >= 50x on every case)')
    print(f'speed-up t_opt / t_plan* (optimised swing, direct baseline): min '
          f'{min(star_ratios):.0f}x, median {statistics.median(star_ratios):.0f}x '
          f'(target >= 50x on every case)')
    print(f'speed-up t_opt / t_theta_m (direct baseline): min {min(solve_ratios):.0f}x, '
          f'median {statistics.median(solve_ratios):.0f}x')
    if bvp_ratios:
        print(f'speed-up t_bvp / t_plan (Pontryagin baseline): min {min(bvp_ratios):.0f}x, '
              f'median {statistics.median(bvp_ratios):.0f}x over {len(bvp_ratios)} converged '
              f'cases')


if __name__ == '__main__':
    main()
