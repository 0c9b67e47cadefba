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
Benchmark of the reference generator: 4-segment plan + 200 Hz reference, pose-goal solves.

Run: ``python bench/bench_reference.py`` (``--help`` for options). Prints figures; it is not a
pass/fail test (target of issue 4: a 4-segment plan with its 200 Hz reference <= 20 ms).
Times are CPU times of this process (``time.process_time``; wall times on a loaded machine
are longer). Figures are for the machine it runs on. Parts:

1. ``plan_polyline`` of a 4-segment polyline (default limits, fast single-swing durations),
   then ``Trajectory.sample_rate(200)`` of the whole reference (median of repeats, planner
   reused as a node would).
2. The same with the planner's general ``plan_with_limits`` path (a torque limit set, so the
   duration bisection runs).
3. ``solve_pose_goal`` (4 segments, least squares with multistart) on random goals: success
   rate and solve time; ``plan_to_pose`` (solve + plan + gimbal check) time.
4. The APPROXIMATE smooth mode (``plan_smooth``): shell residual and open-loop end error.
5. ``Trajectory.sample(t)`` and ``SampledTrajectory.sample(t)`` per call (controller side).
"""

import argparse
import statistics
import time

import numpy as np
from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.orientation import plan_to_pose, solve_pose_goal
from ros_sphere_robot.core.planner import GeometricPhasePlanner, PlanLimits, SWING_SHAPES
from ros_sphere_robot.core.reduced import HoopPendulum
from ros_sphere_robot.core.reference import (plan_polyline, plan_smooth, ReferenceOptions,
                                             SampledTrajectory)
from scipy.spatial.transform import Rotation

POLYLINE = np.array([[0.3, 0.1], [0.6, -0.1], [0.9, 0.15], [1.2, 0.0]])


def _median_ms(fun, repeat):
    """
    Return the median and best CPU time of this process per call [ms].

    CPU time (``time.process_time``), not wall time: on a shared machine other processes
    inflate wall times; the README quotes both where they differ.
    """
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fun()
        times.append(time.process_time() - t0)
    return 1e3 * statistics.median(times), 1e3 * min(times)


def _open_loop_end_error(reference, start, params, dt=2.5e-4):
    """Apply ``reference.tau_ff`` open loop (RK4, torque at the stage times); end error [m]."""
    model = CompiledDynamics(params)
    n = int(round(reference.duration / dt))
    ts = np.arange(n + 1) * dt
    tau0 = reference.sample_many(ts[:-1]).tau_ff
    taum = reference.sample_many(ts[:-1] + 0.5 * dt).tau_ff
    tau1 = reference.sample_many(ts[1:]).tau_ff
    x = start.to_array()
    for k in range(n):
        k1 = model.derivative(x, tau0[k])
        k2 = model.derivative(x + 0.5 * dt * k1, taum[k])
        k3 = model.derivative(x + 0.5 * dt * k2, taum[k])
        k4 = model.derivative(x + dt * k3, tau1[k])
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        x[2:6] /= np.linalg.norm(x[2:6])
    goal = reference.sample(reference.duration + 1.0).position
    return float(np.linalg.norm(x[:2] - goal))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=20, help='repeats per figure (20)')
    parser.add_argument('--goals', type=int, default=50, help='random pose goals (50)')
    parser.add_argument('--rate', type=float, default=200.0, help='reference rate [Hz] (200)')
    parser.add_argument('--shape', choices=SWING_SHAPES, default=ReferenceOptions().swing_shape,
                        help='swing shape of the planner (default: the stack default, '
                             f'{ReferenceOptions().swing_shape})')
    args = parser.parse_args(argv)

    params = SphereParams()
    start = SphereState.at_rest()
    planner = GeometricPhasePlanner(HoopPendulum.from_sphere(params), shape=args.shape)
    print(f'swing shape: {args.shape}')
    traj = plan_polyline(start, POLYLINE, params, planner=planner)  # warm-up (numba, caches)
    traj.sample_rate(args.rate)

    def plan_and_sample(limits=PlanLimits()):
        tr = plan_polyline(start, POLYLINE, params, limits, planner=planner)
        return tr.sample_rate(args.rate)

    n_samples = len(plan_and_sample())
    med, best = _median_ms(plan_and_sample, args.repeat)
    plan_med, _ = _median_ms(lambda: plan_polyline(start, POLYLINE, params, planner=planner),
                             args.repeat)
    print(f'4-segment polyline, {traj.duration:.3f} s, {n_samples} samples at {args.rate:g} Hz')
    print(f'  plan + sample (default limits): median {med:.1f} ms, best {best:.1f} ms '
          f'(plan alone {plan_med:.1f} ms; target <= 20 ms)')
    limited = PlanLimits(max_torque_nm=0.45)
    med, best = _median_ms(lambda: plan_and_sample(limited), max(3, args.repeat // 4))
    print(f'  plan + sample (torque limit 0.45 N m, bisection over durations): median '
          f'{med:.1f} ms, best {best:.1f} ms')

    rng = np.random.default_rng(0)
    solved, times, lengths = 0, [], []
    goals = []
    for _ in range(args.goals):
        q0 = Rotation.random(random_state=int(rng.integers(1e9))).as_quat()
        goal_xy = rng.uniform(-1.0, 1.0, 2)
        goal_q = Rotation.random(random_state=int(rng.integers(1e9))).as_quat()
        goals.append((goal_xy, goal_q))
        t0 = time.process_time()
        try:
            sol = solve_pose_goal([0.0, 0.0], q0, goal_xy, goal_q, params.shell_radius)
        except (ValueError, RuntimeError):
            times.append(time.process_time() - t0)
            continue
        times.append(time.process_time() - t0)
        solved += 1
        lengths.append(sol.total_length_m)
    print(f'pose goals (4 segments, R = {params.shell_radius} m, goals within 1 m): solved '
          f'{solved}/{args.goals}; solve time median {1e3 * statistics.median(times):.1f} ms, '
          f'max {1e3 * max(times):.1f} ms; median length {statistics.median(lengths):.2f} m')
    ok, ptimes = 0, []
    for goal_xy, goal_q in goals[:min(20, len(goals))]:
        t0 = time.process_time()
        try:
            plan_to_pose(start, goal_xy, goal_q, params, planner=planner)
            ok += 1
        except (ValueError, RuntimeError):
            pass
        ptimes.append(time.process_time() - t0)
    print(f'plan_to_pose (solve + plan + gimbal check): {ok}/{len(ptimes)} planned; median '
          f'{1e3 * statistics.median(ptimes):.1f} ms, max {1e3 * max(ptimes):.1f} ms')

    smooth_path = [[0.5, 0.0], [0.9, 0.3], [1.3, 0.3]]
    for label, limits in (('default limits', PlanLimits()),
                          ('max speed 0.3 m/s', PlanLimits(max_speed_mps=0.3))):
        smooth = plan_smooth(start, smooth_path, params, limits, planner=planner)
        err = _open_loop_end_error(smooth, start, params)
        peak = float(np.max(np.abs(smooth.arrays.residual)))
        print(f'smooth mode (APPROXIMATE), 0.5 m + 37 deg corner + 0.4 m, {label}: '
              f'{smooth.duration:.2f} s, peak shell residual {peak:.2f} N m (peak torque '
              f'{float(np.max(np.abs(smooth.arrays.tau_ff))):.2f} N m), open-loop end error '
              f'{err:.3f} m')

    sampled = SampledTrajectory.from_trajectory(traj, args.rate)
    ts = np.linspace(0.0, traj.duration, 500)
    med_a, _ = _median_ms(lambda: [traj.sample(t) for t in ts], 3)
    med_s, _ = _median_ms(lambda: [sampled.sample(t) for t in ts], 3)
    print(f'sample(t) per call: Trajectory {1e3 * med_a / len(ts):.0f} us, SampledTrajectory '
          f'{1e3 * med_s / len(ts):.0f} us')


if __name__ == '__main__':
    main()
