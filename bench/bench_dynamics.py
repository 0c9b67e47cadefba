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
Benchmark of the full 3-D model: right-hand side, RK4 step, real-time factor.

Run: ``python bench/bench_dynamics.py`` (``--help`` for options). Prints figures; it is not a
pass/fail test. Figures are for the machine it runs on (see the README for ours).
"""

import argparse
import os
import time
import timeit

from numba import njit
import numpy as np
from ros_sphere_robot.core import _dynamics_kernels as K
from ros_sphere_robot.core import dynamics as dyn
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.perturbations import Perturbations
from ros_sphere_robot.core.simulation import simulate, SpherePlant


@njit(cache=False)
def _rhs_loop(p, g, pert, x, tau, n, H, h, acc, xdot):  # pragma: no cover
    s = 0.0
    for i in range(n):
        x[6] += 1e-12  # defeat loop-invariant hoisting
        K._rhs_kernel(p, g, pert, x, tau, 0.0, H, h, acc, xdot)
        s += xdot[6]
    return s


def _per_call(fun, number):
    """Return 'wall / cpu us' per call, each the best of 5 repeats."""
    wall = min(timeit.repeat(fun, number=number, repeat=5)) / number * 1e6
    cpu = min(timeit.repeat(fun, number=number, repeat=5, timer=time.process_time))
    return f'{wall:7.3f} / {cpu / number * 1e6:7.3f}'


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=10.0,
                        help='simulated time of the real-time-factor runs [s] (default 10)')
    parser.add_argument('--rate', type=float, default=1000.0,
                        help='plant step rate [Hz] (default 1000)')
    args = parser.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, 'getloadavg') else float('nan')
    print(f'{os.cpu_count()} CPUs, load average {load:.1f}; per-call figures: wall / CPU time, '
          'best of 5')

    t0 = time.perf_counter()
    params = SphereParams()
    x = SphereState.at_rest(quaternion=(0.1, 0.2, -0.1, 1.0)).to_array()
    x[6:9] = (0.5, -0.3, 0.2)
    x[11:13] = (0.4, -0.6)
    tau = np.array([0.002, -0.001])
    model = dyn.CompiledDynamics(params, perturbations=Perturbations(rolling_resistance=0.01))
    model.derivative(x, tau)
    plant = SpherePlant(params)
    plant.reset(x)
    plant.step(0.0, 1e-3, tau)
    simulate(params, x, tau, 0.01, 1e-3)
    first = time.perf_counter() - t0
    print(f'first call (numba cache load or compile) : {first * 1e3:7.1f} ms')

    H = np.empty((5, 5))
    h = np.empty(5)
    acc = np.empty(5)
    xdot = np.empty(13)
    n = 200000
    xx = x.copy()
    _rhs_loop(model.p, model.g, model.pert, xx, tau, 10, H, h, acc, xdot)
    t1 = time.perf_counter()
    c1 = time.process_time()
    _rhs_loop(model.p, model.g, model.pert, xx, tau, n, H, h, acc, xdot)
    wall = (time.perf_counter() - t1) / n * 1e6
    cpu = (time.process_time() - c1) / n * 1e6
    print(f'RHS, compiled (inside numba)             : {wall:7.3f} / {cpu:7.3f} us')
    print(f'RHS, CompiledDynamics.derivative         : '
          f'{_per_call(lambda: model.derivative(x, tau), 20000)} us')
    print(f'H, h, CompiledDynamics.blocks_into       : '
          f'{_per_call(lambda: model.blocks_into(x, H, h), 20000)} us')
    print(f'H, h, dynamics_blocks (checked API)      : '
          f'{_per_call(lambda: dyn.dynamics_blocks(params, x), 20000)} us')
    print(f'RHS, state_derivative (checked API)      : '
          f'{_per_call(lambda: dyn.state_derivative(x, tau, params), 20000)} us')
    out = np.empty(13)
    limits = np.array([1e3, 1e3, 1e-4])
    work = np.empty(dyn.WORK_SIZE)

    def kernel_step():
        K._rk4_kernel(model.p, model.g, model.pert, x, tau, 0.0, 1e-3, 1, limits, work, out)

    print(f'RK4 step, kernel call (4 RHS)            : {_per_call(kernel_step, 20000)} us')
    wall = cpu = np.inf
    for _ in range(5):
        plant.reset(x)
        t1 = time.perf_counter()
        c1 = time.process_time()
        for k in range(2000):
            plant.step(k * 1e-3, 1e-3, tau)
        wall = min(wall, (time.perf_counter() - t1) / 2000 * 1e6)
        cpu = min(cpu, (time.process_time() - c1) / 2000 * 1e6)
    print(f'RK4 step, SpherePlant.step (checked)     : {wall:7.3f} / {cpu:7.3f} us')

    dt = 1.0 / args.rate
    steps = int(round(args.duration / dt))
    plant.reset(x)
    t1 = time.perf_counter()
    c1 = time.process_time()
    for k in range(steps):
        plant.step(k * dt, dt, tau)
    wall = time.perf_counter() - t1
    cpu = time.process_time() - c1
    print(f'real-time factor, SpherePlant.step loop  : {args.duration / wall:8.0f} x '
          f'({steps} steps of {dt * 1e3:g} ms in {wall:.3f} s wall; '
          f'{args.duration / cpu:.0f} x by CPU time)')

    def law(t, state):
        return tau

    t1 = time.perf_counter()
    simulate(params, x, law, args.duration, dt)
    wall = time.perf_counter() - t1
    print(f'real-time factor, simulate(callable ZOH) : {args.duration / wall:8.0f} x '
          f'({wall:.3f} s)')
    t1 = time.perf_counter()
    simulate(params, x, tau, args.duration, dt)
    wall = time.perf_counter() - t1
    print(f'real-time factor, simulate(constant tau) : {args.duration / wall:8.0f} x '
          f'({wall:.3f} s, one compiled loop)')
    t1 = time.perf_counter()
    simulate(params, x, None, args.duration, 0.01, method='DOP853')
    wall = time.perf_counter() - t1
    print(f'real-time factor, DOP853 rtol=atol=1e-12 : {args.duration / wall:8.0f} x '
          f'({wall:.3f} s)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
