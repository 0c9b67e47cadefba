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
``nonsquare_demo``: FAT point stabilisation of the three non-square examples of thesis Ch. 4.

Runs the scenario catalogue :func:`scenarios` (double integrator, cart-pole balanced upright,
unicycle with Aicardi's polar law), each from its initial conditions, adaptive and
non-adaptive, with and without the unknown time-varying input disturbance, prints a metrics
table and writes into ``--out``:

================================== =======================================================
file                               content (thesis figure it mirrors)
================================== =======================================================
``nonsquare_<case>_response.png``  states vs time, adaptive vs non-adaptive, with d(t)
                                   (Figs 4.1, 4.3, 4.6)
``nonsquare_<case>_input.png``     inputs u(t), disturbance d(t) vs estimate W_hat^T z(t),
                                   weight norm ||W_hat||_F (Figs 4.2, 4.4, 4.7)
``nonsquare_unicycle_path.png``    unicycle paths in the plane from every initial state
                                   (Fig. 4.5 shows the vehicle)
``nonsquare_metrics.json``         the metrics table
================================== =======================================================

Metrics per run: time after which |x| stays below 0.05 (``t_conv``; inf if never), RMS of |x|
over the last 10 s (``residual``), final |x|, peak |u| and peak ||W_hat||_F. Fixed-step RK4 at
100 Hz with zero-order-hold input; all values are ours (the thesis's are unknown).

Scenario catalogue
------------------
:func:`scenarios` defines the three Ch. 4 examples on the plants, controllers and simulation of
:mod:`ros_sphere_robot.core.nonsquare` (our systems, gains and disturbances; THESIS_NOTES
Sec. 8): a Fourier basis with 3 harmonics over a 10 s window, gain 10, 100 Hz control, 30 s;
LQR with Q = I, R = 1, lambda = 1, q_l = 10 and leakage 0.01 1/s for the linear-nominal cases,
Aicardi's law with gamma = 1, k = 3, h = 2 and no leakage for the unicycle. Each disturbance is
a constant, a harmonic of the 10 s basis window and one off-basis sinusoid, so FAT cannot
represent it exactly.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import json
import math
from pathlib import Path
import sys
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.fat import FatParams
from ros_sphere_robot.core.nonsquare import (ControlAffineSystem, convergence_time,
                                             DoubleIntegrator, FatNonSquareController,
                                             InvertedCartPole, LinearisableSystem,
                                             NonSquareParams, PolarGains, PolarNominal,
                                             residual_error, simulate, SimulationResult, Unicycle)

__all__ = ['Scenario', 'scenarios', 'run_case', 'main']

Array = NDArray[np.float64]

_THRESHOLD = 0.05
_TAIL_S = 10.0
_VARIANTS = (('adaptive', True, True), ('nominal', False, True), ('adaptive_clean', True, False),
             ('nominal_clean', False, False))
_STATE_LABELS = {
    'double_integrator': ('position [m]', 'velocity [m/s]'),
    'cart_pole': ('p [m]', 'theta [rad]', 'p_dot [m/s]', 'theta_dot [rad/s]'),
    'unicycle': ('x [m]', 'y [m]', 'phi [rad]'),
}
_INPUT_LABELS = {
    'double_integrator': ('u [m/s^2]',),
    'cart_pole': ('F [N]',),
    'unicycle': ('u [m/s]', 'omega [rad/s]'),
}


_W10 = 2.0 * math.pi / 10.0  # fundamental of the 10 s basis window


def _d_double_integrator(t: float) -> Array:
    return np.array([0.4 + 0.3 * math.sin(_W10 * t) + 0.1 * math.sin(1.7 * t)])


def _d_cart_pole(t: float) -> Array:
    return np.array([0.5 + 0.4 * math.sin(_W10 * t) + 0.2 * math.sin(2.3 * t)])


def _d_unicycle(t: float) -> Array:
    return np.array([0.05 + 0.05 * math.sin(_W10 * t),
                     0.1 + 0.1 * math.cos(_W10 * t) + 0.05 * math.sin(1.3 * t)])


@dataclass(frozen=True)
class Scenario:
    """
    One of the three Ch. 4 point-stabilisation examples, with our gains and disturbance.

    Attributes
    ----------
    name : str
        ``double_integrator``, ``cart_pole`` or ``unicycle``.
    system : ControlAffineSystem
        The plant.
    disturbance : callable
        d(t) -> (m,), the unknown input disturbance (a constant, a harmonic of the 10 s basis
        window and one off-basis sinusoid, so FAT cannot represent it exactly).
    initial_states : tuple of tuple of float
        The initial conditions of the demo.
    duration_s, dt_s : float
        Simulated time and controller period [s].
    description : str
        Units of the disturbance and state, for plots.
    factory : callable
        ``factory(adaptive) -> FatNonSquareController``, a fresh controller per call.

    """

    name: str
    system: ControlAffineSystem
    disturbance: Callable[[float], Array]
    initial_states: tuple[tuple[float, ...], ...]
    duration_s: float
    dt_s: float
    description: str
    factory: Callable[[bool], FatNonSquareController] = field(repr=False)

    def controller(self, adaptive: bool = True) -> FatNonSquareController:
        """Build a fresh controller; ``adaptive=False`` disables FAT (nominal law only)."""
        return self.factory(adaptive)

    def run(self, x0: ArrayLike, adaptive: bool = True,
            disturbed: bool = True) -> SimulationResult:
        """Simulate from ``x0`` with or without adaptation and disturbance."""
        return simulate(self.system, self.controller(adaptive), x0, self.duration_s, self.dt_s,
                        self.disturbance if disturbed else None)


def _linear_factory(system: LinearisableSystem) -> Callable[[bool], FatNonSquareController]:
    def make(adaptive: bool) -> FatNonSquareController:
        fat = FatParams(basis='fourier', basis_order=3, window_s=10.0, gain=10.0, leakage=0.01,
                        weight_bound=100.0, enabled=adaptive)
        params = NonSquareParams(mode='matched', aux_rate=1.0, state_weight=1.0,
                                 input_weight=1.0, lyapunov_weight=10.0, fat=fat)
        return FatNonSquareController.linear(system, params)
    return make


def _unicycle_factory(adaptive: bool) -> FatNonSquareController:
    fat = FatParams(basis='fourier', basis_order=3, window_s=10.0, gain=10.0, leakage=0.0,
                    weight_bound=100.0, enabled=adaptive)
    return FatNonSquareController(Unicycle(), PolarNominal(PolarGains()),
                                  NonSquareParams(fat=fat))


def scenarios() -> dict[str, Scenario]:
    """
    Return the three Ch. 4 examples (our systems, gains and disturbances; THESIS_NOTES Sec. 8).

    All use a Fourier basis with 3 harmonics over a 10 s window, gain 10, 100 Hz control, 30 s.
    The linear-nominal cases use LQR with Q = I, R = 1, lambda = 1, q_l = 10 and leakage 0.01
    1/s; the unicycle uses Aicardi's law with gamma = 1, k = 3, h = 2 and no leakage.
    """
    di, cp = DoubleIntegrator(), InvertedCartPole()
    return {
        'double_integrator': Scenario(
            name='double_integrator', system=di, disturbance=_d_double_integrator,
            initial_states=((1.0, 0.0), (-2.0, 1.0), (1.5, -1.5)), duration_s=30.0,
            dt_s=0.01, description='x = (position [m], velocity [m/s]), d in m/s^2',
            factory=_linear_factory(di)),
        'cart_pole': Scenario(
            name='cart_pole', system=cp, disturbance=_d_cart_pole,
            initial_states=((0.5, 0.2, 0.0, 0.0), (-0.5, -0.3, 0.0, 0.0),
                            (0.0, 0.25, 0.3, -0.3)), duration_s=30.0, dt_s=0.01,
            description='x = (p [m], theta [rad], p_dot [m/s], theta_dot [rad/s]), d in N',
            factory=_linear_factory(cp)),
        'unicycle': Scenario(
            name='unicycle', system=Unicycle(), disturbance=_d_unicycle,
            initial_states=((-2.0, 1.0, 0.0), (1.0, 2.0, math.pi / 2), (2.0, -1.0, math.pi - 0.1)),
            duration_s=30.0, dt_s=0.01,
            description='x = (x [m], y [m], phi [rad]), d = (m/s, rad/s)',
            factory=_unicycle_factory),
    }


def _metrics(run: SimulationResult) -> dict[str, float]:
    return {
        't_conv': convergence_time(run, _THRESHOLD),
        'residual': residual_error(run, _TAIL_S),
        'final': float(np.linalg.norm(run.x[-1])),
        'peak_u': float(np.abs(run.u).max()),
        'peak_w': float(run.weight_norm.max()),
    }


def run_case(scenario: Scenario) -> list[dict[str, Any]]:
    """
    Run every initial state and variant of one scenario.

    Parameters
    ----------
    scenario : Scenario
        One of :func:`scenarios`.

    Returns
    -------
    list of dict
        One row per (initial state, variant): ``x0``, ``variant``, the metrics and ``run``
        (the :class:`SimulationResult`).

    """
    rows = []
    for i, x0 in enumerate(scenario.initial_states):
        for variant, adaptive, disturbed in _VARIANTS:
            run = scenario.run(x0, adaptive=adaptive, disturbed=disturbed)
            rows.append({'case': scenario.name, 'ic': i, 'x0': list(x0), 'variant': variant,
                         **_metrics(run), 'run': run})
    return rows


def _plot_response(plt: Any, scenario: Scenario, rows: list[dict[str, Any]],
                   out: Path) -> Path:
    runs = {r['variant']: r['run'] for r in rows if r['ic'] == 0}
    labels = _STATE_LABELS[scenario.name]
    fig, axes = plt.subplots(len(labels), 1, figsize=(6.4, 1.5 + 1.3 * len(labels)),
                             sharex=True)
    for j, ax in enumerate(axes):
        ax.plot(runs['adaptive'].t, runs['adaptive'].x[:, j], 'C0', label='FAT, with d(t)')
        ax.plot(runs['nominal'].t, runs['nominal'].x[:, j], 'C3--', label='no FAT, with d(t)')
        ax.plot(runs['nominal_clean'].t, runs['nominal_clean'].x[:, j], 'k:', lw=1,
                label='no FAT, no d')
        ax.axhline(0.0, color='0.6', lw=0.6)
        ax.set_ylabel(labels[j])
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc='best')
    axes[0].set_title(f'{scenario.name}: response from x0 = {tuple(scenario.initial_states[0])}',
                      fontsize=9)
    axes[-1].set_xlabel('t [s]')
    fig.tight_layout()
    path = out / f'nonsquare_{scenario.name}_response.png'
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _plot_input(plt: Any, scenario: Scenario, rows: list[dict[str, Any]], out: Path) -> Path:
    runs = {r['variant']: r['run'] for r in rows if r['ic'] == 0}
    labels = _INPUT_LABELS[scenario.name]
    m = len(labels)
    fig, axes = plt.subplots(2 * m + 1, 1, figsize=(6.4, 1.5 + 1.3 * (2 * m + 1)), sharex=True)
    ad, nom = runs['adaptive'], runs['nominal']
    t = ad.t[:-1]
    for j in range(m):
        ax = axes[j]
        ax.plot(t, ad.u[:, j], 'C0', label='FAT')
        ax.plot(t, nom.u[:, j], 'C3--', label='no FAT')
        ax.set_ylabel(labels[j])
        ax.grid(alpha=0.3)
        ax = axes[m + j]
        ax.plot(t, ad.disturbance[:, j], 'k', lw=1, label='d(t)')
        ax.plot(t, ad.estimate[:, j], 'C0', label='W_hat^T z(t)')
        ax.set_ylabel(f'd{j + 1}')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc='best')
    axes[0].legend(fontsize=7, loc='best')
    ax = axes[-1]
    ax.plot(ad.t, ad.weight_norm, 'C0', label='with d(t)')
    ax.plot(runs['adaptive_clean'].t, runs['adaptive_clean'].weight_norm, 'C2--', label='no d')
    ax.set_ylabel('||W_hat||_F')
    ax.set_xlabel('t [s]')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc='best')
    axes[0].set_title(f'{scenario.name}: inputs, disturbance estimate, weight norm', fontsize=9)
    fig.tight_layout()
    path = out / f'nonsquare_{scenario.name}_input.png'
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _plot_paths(plt: Any, rows: list[dict[str, Any]], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5.6, 5.0))
    for r in rows:
        if r['variant'] not in ('adaptive', 'nominal'):
            continue
        x = r['run'].x
        style = 'C0' if r['variant'] == 'adaptive' else 'C3--'
        label = None
        if r['ic'] == 0:
            label = 'FAT, with d(t)' if r['variant'] == 'adaptive' else 'no FAT, with d(t)'
        ax.plot(x[:, 0], x[:, 1], style, lw=1.2, label=label)
        if r['variant'] == 'adaptive':
            ax.plot(x[0, 0], x[0, 1], 'ko', ms=4)
            ax.annotate('', xy=(x[0, 0] + 0.25 * math.cos(x[0, 2]),
                                x[0, 1] + 0.25 * math.sin(x[0, 2])),
                        xytext=(x[0, 0], x[0, 1]), arrowprops={'arrowstyle': '->'})
    ax.plot(0.0, 0.0, 'k*', ms=10, label='goal (heading 0)')
    inset = ax.inset_axes((0.05, 0.05, 0.32, 0.32))
    for r in rows:
        if r['variant'] in ('adaptive', 'nominal') and r['ic'] == 0:
            x = r['run'].x
            inset.plot(x[:, 0], x[:, 1], 'C0' if r['variant'] == 'adaptive' else 'C3--', lw=1)
    inset.plot(0.0, 0.0, 'k*', ms=8)
    inset.set_xlim(-0.12, 0.12)
    inset.set_ylim(-0.12, 0.12)
    inset.set_title('first start, +-0.12 m', fontsize=7)
    inset.tick_params(labelsize=6)
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc='best')
    ax.set_title('unicycle: Aicardi polar law with FAT', fontsize=9)
    fig.tight_layout()
    path = out / 'nonsquare_unicycle_path.png'
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _format_table(rows: list[dict[str, Any]]) -> str:
    head = (f'{"case":<18} {"ic":>2} {"variant":<15} {"t_conv[s]":>9} {"residual":>9} '
            f'{"final":>9} {"peak|u|":>8} {"peak|W|":>8}')
    lines = [head, '-' * len(head)]
    for r in rows:
        lines.append(f'{r["case"]:<18} {r["ic"]:>2} {r["variant"]:<15} {r["t_conv"]:>9.2f} '
                     f'{r["residual"]:>9.4f} {r["final"]:>9.4f} {r["peak_u"]:>8.2f} '
                     f'{r["peak_w"]:>8.2f}')
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the demo (see the module docstring); return the exit code."""
    parser = argparse.ArgumentParser(
        prog='nonsquare_demo',
        description='FAT control of non-square systems (thesis Ch. 4): double integrator, '
                    'cart-pole, unicycle; adaptive vs non-adaptive, with and without an '
                    'unknown time-varying disturbance. Prints a metrics table, writes plots.')
    parser.add_argument('--out', type=Path, default=Path('nonsquare_demo'),
                        help='output directory for the PNGs and nonsquare_metrics.json '
                             '(default: ./nonsquare_demo)')
    parser.add_argument('--cases', nargs='+', choices=sorted(scenarios()),
                        default=None, help='subset of cases (default: all three)')
    args = parser.parse_args(argv)

    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    all_cases = scenarios()
    names = args.cases if args.cases else list(all_cases)
    args.out.mkdir(parents=True, exist_ok=True)
    table: list[dict[str, Any]] = []
    written: list[Path] = []
    for name in names:
        sc = all_cases[name]
        rows = run_case(sc)
        written.append(_plot_response(plt, sc, rows, args.out))
        written.append(_plot_input(plt, sc, rows, args.out))
        if name == 'unicycle':
            written.append(_plot_paths(plt, rows, args.out))
        table.extend(rows)
    print(_format_table(table))
    metrics = [{k: v for k, v in r.items() if k != 'run'} for r in table]
    for r in metrics:
        r['t_conv'] = None if math.isinf(r['t_conv']) else r['t_conv']
    (args.out / 'nonsquare_metrics.json').write_text(json.dumps(metrics, indent=1))
    print('\nwrote: ' + ', '.join(str(p) for p in written))
    return 0


if __name__ == '__main__':
    sys.exit(main())
