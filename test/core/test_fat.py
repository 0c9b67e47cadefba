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

"""FAT building blocks: orthonormal bases, the adaptive law, projection and leakage."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.fat import FatEstimator, FatParams, FourierBasis, LegendreBasis


def _gram(basis, n_nodes=200):
    """Gram matrix int_0^T z z^T dt by Gauss-Legendre quadrature (exact for these degrees)."""
    nodes, weights = np.polynomial.legendre.leggauss(n_nodes)
    t = 0.5 * basis.window_s * (nodes + 1.0)
    z = basis(t)
    return (z * (0.5 * basis.window_s * weights)[:, None]).T @ z


@pytest.mark.parametrize('basis', [FourierBasis(0, 3.0), FourierBasis(5, 7.5),
                                   LegendreBasis(0, 2.0), LegendreBasis(8, 12.0)],
                         ids=['fourier0', 'fourier5', 'legendre0', 'legendre8'])
def test_bases_are_orthonormal_over_their_window(basis):
    gram = _gram(basis)
    np.testing.assert_allclose(
        gram, np.eye(basis.size), atol=1e-10,
        err_msg='int_0^T z_i z_j dt must be the identity (orthonormal basis)')


def test_basis_sizes_and_shapes():
    assert FourierBasis(3, 1.0).size == 7, 'Fourier: constant + 3 (cos, sin) pairs'
    assert LegendreBasis(4, 1.0).size == 5, 'Legendre: degrees 0..4'
    assert FourierBasis(2, 1.0)(0.3).shape == (5,)
    assert LegendreBasis(2, 1.0)(np.zeros((4, 3))).shape == (4, 3, 3)


def test_shifted_legendre_matches_numpy():
    basis = LegendreBasis(6, 4.0)
    t = np.linspace(0.0, 3.999, 37)
    for k in range(7):
        ref = np.polynomial.legendre.Legendre.basis(k)(2.0 * t / 4.0 - 1.0)
        np.testing.assert_allclose(basis(t)[:, k], math.sqrt((2 * k + 1) / 4.0) * ref,
                                   atol=1e-12, err_msg=f'shifted Legendre degree {k}')


@pytest.mark.parametrize('basis', [FourierBasis(3, 2.5), LegendreBasis(4, 2.5)],
                         ids=['fourier', 'legendre'])
def test_bases_repeat_beyond_the_window(basis):
    t = np.array([0.1, 0.7, 2.2])
    for shift in (2.5, 5.0, -2.5, 250.0):
        np.testing.assert_allclose(basis(t + shift), basis(t), atol=1e-9,
                                   err_msg='periodic extension z(t + k T) = z(t)')


@pytest.mark.parametrize('basis', [FourierBasis(4, 3.0), LegendreBasis(5, 3.0)],
                         ids=['fourier', 'legendre'])
def test_scalar_and_array_evaluation_agree(basis):
    ts = np.array([-1.7, 0.0, 0.4, 2.99, 7.3])
    np.testing.assert_allclose(np.array([basis(float(t)) for t in ts]), basis(ts), atol=1e-12,
                               err_msg='the scalar fast path must equal the vectorised one')


def test_bad_basis_arguments_raise():
    with pytest.raises(ParameterError):
        FourierBasis(-1, 1.0)
    with pytest.raises(ParameterError):
        LegendreBasis(2, 0.0)
    with pytest.raises(InvalidInputError):
        FourierBasis(1, 1.0)(float('nan'))
    with pytest.raises(ParameterError):
        FatParams(basis='wavelet')
    with pytest.raises(ParameterError):
        FatEstimator(FatParams(), 0)


def test_one_step_matches_the_analytic_update():
    """With z, e held over dt: W(dt) = e^(-a dt) W0 + (1 - e^(-a dt)) / a G z e^T, a = s G."""
    params = FatParams(basis='legendre', basis_order=3, window_s=5.0, gain=4.0, leakage=0.5,
                       weight_bound=1e6)
    est = FatEstimator(params, 2)
    rng = np.random.default_rng(1)
    w0 = rng.normal(size=(4, 2))
    est.set_weights(w0)
    t, dt, e = 1.3, 0.07, np.array([0.4, -1.1])
    est.update(t, dt, e)
    z = est.basis(t)
    a = params.leakage * params.gain
    expected = math.exp(-a * dt) * w0 + (1 - math.exp(-a * dt)) / a * params.gain * np.outer(z, e)
    np.testing.assert_allclose(est.weights, expected, rtol=1e-12,
                               err_msg='exact ZOH solution of W_dot = G z e^T - s G W')
    np.testing.assert_allclose(est.estimate(2.0), expected.T @ est.basis(2.0), rtol=1e-12)

    plain = FatEstimator(FatParams(gain=3.0, leakage=0.0), 2)
    plain.update(t, dt, e)
    np.testing.assert_allclose(plain.weights, dt * 3.0 * np.outer(plain.basis(t), e),
                               rtol=1e-12, err_msg='sigma = 0: forward Euler step is exact')


def test_projection_keeps_the_weight_norm_bounded():
    est = FatEstimator(FatParams(gain=1e4, weight_bound=2.5), 3)
    for k in range(200):
        est.update(0.01 * k, 0.01, np.array([5.0, -3.0, 1.0]))
        assert est.weight_norm <= 2.5 * (1 + 1e-12), 'projection onto ||W||_F <= bound'
    assert est.weight_norm == pytest.approx(2.5), 'a persistent error drives W to the bound'


def test_disabled_estimator_is_inert():
    est = FatEstimator(FatParams(enabled=False), 2)
    est.update(0.0, 0.1, np.ones(2))
    assert est.weight_norm == 0.0
    np.testing.assert_array_equal(est.estimate(0.3), np.zeros(2))
    with pytest.raises(InvalidInputError):
        est.update(0.0, -0.1, np.ones(2))
    with pytest.raises(InvalidInputError):
        est.update(0.0, 0.1, np.ones(3))


def _disturbance(t):
    """Unknown time-varying disturbance, periodic with 10 s (inside the basis span)."""
    w = 2.0 * math.pi / 10.0
    return 1.0 + 0.8 * math.sin(w * t) - 0.5 * math.cos(2.0 * w * t + 0.4)


def _run_scalar(params, k=1.0, duration=60.0, dt=0.01, noise=0.0, seed=0):
    """
    Simulate x_dot = -k x + d(t) + u, u = -W_hat^T z(t), at 100 Hz (RK4, ZOH input).

    Returns the time grid, the state history and the weight-norm history.
    """
    rng = np.random.default_rng(seed)
    est = FatEstimator(params, 1)
    n = int(round(duration / dt))
    xs = np.empty(n + 1)
    norms = np.empty(n + 1)
    x = 0.0
    xs[0], norms[0] = x, 0.0
    for i in range(n):
        t = i * dt
        u = -float(est.estimate(t)[0])
        measured = x + noise * rng.normal()
        est.update(t, dt, np.array([measured]))

        def f(tt, xx):
            return -k * xx + _disturbance(tt) + u
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs[i + 1], norms[i + 1] = x, est.weight_norm
    return np.arange(n + 1) * dt, xs, norms


def test_adaptation_compensates_an_unknown_time_varying_disturbance():
    base = {'basis': 'fourier', 'basis_order': 3, 'window_s': 10.0, 'weight_bound': 50.0}
    t, x_off, _ = _run_scalar(FatParams(enabled=False, **base))
    _, x_on, norms = _run_scalar(FatParams(gain=20.0, **base))
    last = t >= 50.0
    rms_off = float(np.sqrt(np.mean(x_off[last] ** 2)))
    rms_on = float(np.sqrt(np.mean(x_on[last] ** 2)))
    # Without adaptation x tracks d/(s + k): about 1.0 mean plus ripple.
    assert rms_off > 0.8, f'non-adaptive residual should be O(1), got {rms_off:.3f}'
    assert rms_on < rms_off / 20.0, (
        f'FAT should cut the residual error >= 20x: {rms_on:.4f} vs {rms_off:.4f}')
    assert norms.max() <= 50.0 + 1e-9


def test_weights_stay_bounded_with_noise_under_leakage_and_projection():
    """Measurement noise keeps e from vanishing; leakage and projection bound W_hat."""
    base = {'basis': 'legendre', 'basis_order': 4, 'window_s': 10.0, 'gain': 50.0,
            'weight_bound': 1e6}
    _, _, norms_free = _run_scalar(FatParams(leakage=0.0, **base), duration=80.0, noise=2.0,
                                   seed=3)
    _, _, norms_sigma = _run_scalar(FatParams(leakage=0.5, **base), duration=80.0, noise=2.0,
                                    seed=3)
    assert np.all(np.isfinite(norms_sigma))
    assert norms_sigma.max() < 0.5 * norms_free.max(), (
        f'sigma-modification should at least halve the weight excursions: '
        f'{norms_sigma.max():.2f} vs {norms_free.max():.2f} without leakage')
    # Exact ZOH steps are convex combinations of W and z e^T / sigma, so
    # ||W|| <= max ||z|| max |e| / sigma (|e| <= 10 with this noise, 5 sigma).
    z_max = math.sqrt(sum((2 * k + 1) / 10.0 for k in range(5)))
    assert norms_sigma.max() < z_max * 10.0 / 0.5, 'leakage bound max||z|| max|e| / sigma'
    proj = dict(base, weight_bound=4.0)
    _, _, norms_proj = _run_scalar(FatParams(leakage=0.0, **proj), duration=80.0, noise=2.0,
                                   seed=3)
    assert norms_proj.max() <= 4.0 + 1e-9, 'projection bounds the weights under noise'
