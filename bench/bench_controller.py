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
Benchmark of the FAT tracking controller and of the closed-loop harness.

Run: ``python bench/bench_controller.py`` (``--help`` for options). Prints the controller's
update time (median and 99th percentile of single calls, wall clock, goal <= 100 us median)
with and without adaptation, and the harness's real-time factor (simulated time / wall time)
for the 2 m scenario path (controller 200 Hz, plant 1 kHz RK4). Not a pass/fail test; the
figures are for the machine it runs on.
"""

import argparse
import os
import time

import numpy as np
from ros_sphere_robot.core.controller import ControllerParams, FatTrackingController
from ros_sphere_robot.core.harness import run_closed_loop
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.tools.fat_scenarios import scenario_trajectory


def _update_times(params, trajectory, n):
    ctrl = FatTrackingController(params)
    dt = 0.005
    ts = np.arange(n) * dt % trajectory.duration
    refs = [trajectory.sample(float(t)) for t in ts]
    states = [r.state_array() + 1e-3 for r in refs]
    for k in range(50):  # warm-up (numba dispatch, caches)
        ctrl.update(float(ts[k]), dt, states[k], refs[k])
    out = np.empty(n)
    clock = time.perf_counter
    for k in range(n):
        t0 = clock()
        ctrl.update(float(ts[k]), dt, states[k], refs[k])
        out[k] = clock() - t0
    return out * 1e6


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--calls', type=int, default=5000, help='update calls timed')
    parser.add_argument('--settle', type=float, default=4.0,
                        help='rest simulated after the reference [s]')
    args = parser.parse_args(argv)
    print(f'machine: {os.cpu_count()} cores')
    traj = scenario_trajectory()
    for adaptive in (True, False):
        us = _update_times(ControllerParams(adaptive=adaptive), traj, args.calls)
        print(f'controller update ({"FAT" if adaptive else "non-adaptive"}): median '
              f'{np.median(us):6.1f} us, p99 {np.percentile(us, 99):6.1f} us, min '
              f'{us.min():6.1f} us ({args.calls} calls)')
    for adaptive in (True, False):
        run_closed_loop(traj, SphereParams(), t_end=0.1,
                        controller_params=ControllerParams(adaptive=adaptive))  # warm-up
        t0 = time.perf_counter()
        res = run_closed_loop(traj, SphereParams(), settle_s=args.settle,
                              controller_params=ControllerParams(adaptive=adaptive))
        wall = time.perf_counter() - t0
        sim = res.t[-1] + 0.005
        print(f'closed loop ({"FAT" if adaptive else "non-adaptive"}): {sim:.2f} s simulated in '
              f'{wall:.2f} s wall: real-time factor {sim / wall:.1f} '
              f'({len(res.t)} control steps, {5 * len(res.t)} plant steps)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
