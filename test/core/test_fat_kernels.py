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
Tests of core/_fat_kernels.py: the fused controller update equals the NumPy path it replaced.

``_NumpyController`` below is the update of ``FatTrackingController`` as it was before the
fusion (public ``FatEstimator.estimate/update``, ``reference_array``, ``orientation_error``,
``wrap_angle``, the NumPy derivative filter and observer; the hold-midpoint prediction in
NumPy), kept as the reference. Both run
side by side over random steps; torques, every diagnostic and the weights must agree to
rounding (the only differences are the order of the sums in W^T z and the norms, where BLAS
and the kernel's loops differ by a few ulps).
"""

import dataclasses
import math

import numpy as np
import pytest

from ros_sphere_robot.core import _fat_kernels as K
from ros_sphere_robot.core.controller import (backstepping_gains, ControllerParams,
                                              FatTrackingController, hoop_coefficients,
                                              reference_array)
from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.fat import FatEstimator, FatParams, FourierBasis, LegendreBasis
from ros_sphere_robot.core.kinematics import orientation_error, quat_multiply, wrap_angle
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.tools.fat_scenarios import scenario_trajectory

#: Relative agreement required; the absolute floor is RTOL times the quantity's typical scale.
RTOL = 1e-12


class _NumpyController:
    """The pre-fusion ``FatTrackingController.update`` (NumPy per step), the reference."""

    def __init__(self, p: ControllerParams) -> None:
        self.p = p
        a, self.b = hoop_coefficients(p.model)
        self.k_u, self.k_a = backstepping_gains(
            a, (p.position_gain, p.velocity_gain, p.lean_gain, p.lean_rate_gain))
        self.model = CompiledDynamics(p.model)
        self.fat = FatEstimator(p.fat_params(), n_outputs=4)
        self.bias = FatEstimator(FatParams(basis='fourier', basis_order=0, window_s=1.0,
                                           gain=p.fat_bias_gain, leakage=0.0,
                                           weight_bound=p.fat_weight_bound,
                                           enabled=p.adaptive), n_outputs=4)
        self.H = np.empty((5, 5))
        self.h = np.empty(5)
        self.tau = np.zeros(2)
        self.diag = np.zeros(K.N_DIAG)
        self.d_hat = np.zeros((3, 4))
        self.filt = np.zeros((2, 4))
        self.filter_ready = False
        self.rates_hat = np.zeros(4)
        self.observer_ready = False

    @property
    def weight_norm(self):
        return math.hypot(self.fat.weight_norm, self.bias.weight_norm)

    def _disturbance_with_derivatives(self, d, dt):
        self.d_hat[0] = d
        if not self.filter_ready:
            self.filt[0] = d
            self.filt[1] = 0.0
            self.filter_ready = True
        elif dt > 0.0:
            w = 2.0 * math.pi * self.p.derivative_filter_hz
            decay = math.exp(-w * dt)
            y = self.filt[0] - d
            yd = self.filt[1].copy()
            self.filt[0] = decay * ((1.0 + w * dt) * y + dt * yd) + d
            self.filt[1] = decay * (-w * w * dt * y + (1.0 - w * dt) * yd)
        w = 2.0 * math.pi * self.p.derivative_filter_hz
        self.d_hat[1] = self.filt[1]
        self.d_hat[2] = w * w * (d - self.filt[0]) - 2.0 * w * self.filt[1]

    def _reference_disturbance(self, reference):
        out = np.zeros(4)
        residual = getattr(reference, 'residual', None)
        if residual is None or not self.p.residual_feedforward:
            return out
        r = np.asarray(residual, dtype=float)
        if r.shape != (3,) or not np.all(np.isfinite(r)):
            raise InvalidInputError('reference.residual must be 3 finite values [N m]')
        if r @ r == 0.0:
            return out
        out[:2] = -np.linalg.solve(self.H[:3, :3], r)[:2]
        return out

    def update(self, t, dt, state, reference):
        if not (math.isfinite(t) and math.isfinite(dt) and dt >= 0.0):
            raise InvalidInputError(f't and dt must be finite with dt >= 0, got {t!r}, {dt!r}')
        x = np.ascontiguousarray(state, dtype=float)
        if x.shape != (13,) or not np.all(np.isfinite(x)):
            raise InvalidInputError('state must be a finite array of shape (13,)')
        qn = float(x[2:6] @ x[2:6])
        if not 0.25 < qn < 4.0:
            raise InvalidInputError('state quaternion must be (nearly) unit')
        if abs(math.cos(x[10])) < 1e-3:
            raise InvalidInputError(f'q2 = {x[10]:.4g} rad is at the gimbal singularity')
        ref = reference_array(reference)
        p = self.p
        x_law = _midpoint_state(x, ref, 0.5 * dt, p.model.shell_radius) \
            if p.hold_midpoint and dt > 0.0 else x
        self.model.blocks_into(x_law, self.H, self.h)
        if p.adaptive:
            d_hat = self.fat.estimate(t) + self.bias.estimate(t)
        else:
            d_hat = np.zeros(4)
        self._disturbance_with_derivatives(d_hat + self._reference_disturbance(reference), dt)
        K.control_kernel(x_law, ref, self.H, self.h, self.k_u, self.k_a, self.b,
                         p.model.shell_radius, self.d_hat, p.torque_limit,
                         p.lean_command_limit, self.tau, self.diag)
        dg = self.diag
        # the observer: measured rates at t (the lean rate of x, not of the predicted state)
        if x_law is x:
            lean_rate = dg[20:22]
        else:
            e_dot = K._pendulum_kinematics(x[2:6], x[6:9], x[9:11], x[11:13])[2]
            lean_rate = np.array([e_dot[1], -e_dot[0]])
        rates = np.concatenate([x[6:8], lean_rate])
        if not self.observer_ready:
            self.rates_hat[:] = rates
            self.observer_ready = True
        tau_a = rates - self.rates_hat
        if dt > 0.0:
            self.rates_hat += dt * (dg[16:20] + d_hat + p.observer_gain * tau_a)
        if p.adaptive and dt > 0.0:
            self.fat.update(t, dt, tau_a)
            self.bias.update(t, dt, tau_a)
        diag = {
            'position_error': x[0:2] - ref[0:2],
            'omega_error': np.array([dg[2], dg[3], dg[15]]),
            'lean_error': dg[4:6].copy(),
            'q_error': wrap_angle(x[9:11] - ref[12:14]),
            'orientation_error': orientation_error(x[2:6], ref[2:6]),
            'disturbance_estimate': np.array(d_hat, dtype=float),
            'adaptation_error': tau_a,
            'weight_norm': self.weight_norm,
            'torque_unsaturated': dg[10:12].copy(),
            'saturated': bool(dg[14] > 0.0),
            'q_ddot_command': dg[12:14].copy(),
            'velocity_error': dg[8:10].copy()}
        return self.tau.copy(), diag


def _midpoint_state(x, ref, half, radius):
    """Return the state predicted ``half`` ahead to first order (the law's input)."""
    out = x.copy()
    w = x[6:9]
    out[0:2] += half * radius * np.array([w[1], -w[0]])
    q = x[2:6] + 0.5 * half * quat_multiply(np.append(w, 0.0), x[2:6])
    out[2:6] = q / np.linalg.norm(q)
    out[6:9] += half * ref[9:12]
    out[9:11] += half * ref[14:16]
    out[11:13] += half * ref[16:18]
    return out


def _assert_close(actual, expected, what, scale=1.0):
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale,
                               err_msg=f'{what}: the fused kernel departs from the NumPy path')


CASES = {
    'fourier': {},
    'legendre': {'fat_basis': 'legendre', 'fat_order': 6, 'fat_window_s': 3.0},
    'no_leakage': {'fat_leakage': 0.0, 'fat_gain': 2000.0},
    'strong_leakage_projected': {'fat_leakage': 0.5, 'fat_weight_bound': 0.05,
                                 'fat_gain': 5000.0, 'fat_bias_gain': 3000.0},
    'legendre_projected': {'fat_basis': 'legendre', 'fat_order': 4, 'fat_window_s': 0.7,
                           'fat_weight_bound': 0.02, 'fat_gain': 5000.0},
    'non_adaptive': {'adaptive': False},
    'start_of_hold': {'hold_midpoint': False},
    'residual_feedforward_saturating': {'residual_feedforward': True, 'torque_limit': 0.2},
}


@pytest.fixture(scope='module')
def trajectory():
    return scenario_trajectory()


def _random_step(rng, trajectory, t):
    """Return a reference sample near t and a measured state near it (rest or mid-motion)."""
    ref = trajectory.sample(t % trajectory.duration)
    if rng.random() < 0.3:
        x = SphereState.at_rest(x=float(rng.normal(0.0, 0.05)),
                                y=float(rng.normal(0.0, 0.05))).to_array()
        x[6:13] += rng.normal(0.0, 0.02, 7)
    else:
        x = ref.state_array() + rng.normal(0.0, 0.05, 13)
        x[6:9] += rng.normal(0.0, 0.5, 3)
    x[2:6] *= 1.0 + rng.normal(0.0, 0.02)  # a not quite unit quaternion, as measured
    if rng.random() < 0.5:
        ref = dataclasses.replace(ref, residual=rng.normal(0.0, 0.05, 3))
    return x, ref


@pytest.mark.parametrize('case', sorted(CASES))
def test_fused_update_equals_the_numpy_path(trajectory, case):
    params = ControllerParams(**CASES[case])
    fused = FatTrackingController(params)
    numpy_path = _NumpyController(params)
    rng = np.random.default_rng(sum(map(ord, case)))
    t = float(rng.uniform(0.0, 2.0))
    projected = saturated = 0
    for k in range(400):
        # nominal period, no time step (no adaptation), a missed period, or a jittered one
        dt = float(rng.choice([0.005, 0.0, 0.01, rng.uniform(0.001, 0.02)],
                              p=[0.6, 0.1, 0.15, 0.15]))
        x, ref = _random_step(rng, trajectory, t)
        tau_ref, diag_ref = numpy_path.update(t, dt, x, ref)
        tau, diag = fused.update(t, dt, x, ref)
        where = f'{case}, step {k}, t = {t:.4f} s, dt = {dt} s'
        _assert_close(tau, tau_ref, f'torque ({where})', params.torque_limit)
        for field in dataclasses.fields(diag):
            value = getattr(diag, field.name)
            expected = diag_ref[field.name]
            assert type(value) is type(expected), f'{field.name} changed type ({where})'
            if field.name == 'saturated':
                assert value == expected, f'saturation flag differs ({where})'
            else:
                scale = max(1.0, float(np.max(np.abs(expected))))
                _assert_close(value, expected, f'{field.name} ({where})', scale)
        w_scale = max(1.0, numpy_path.weight_norm)
        _assert_close(fused.estimator.weights, numpy_path.fat.weights,
                      f'time-varying weights ({where})', w_scale)
        _assert_close(fused._bias.weights, numpy_path.bias.weights,
                      f'bias weights ({where})', w_scale)
        projected += numpy_path.fat.weight_norm >= params.fat_weight_bound * (1 - 1e-12)
        saturated += diag_ref['saturated']
        t += dt
    if params.adaptive:
        assert fused.weight_norm > 0.0, f'{case}: the weights never moved'
    else:
        assert fused.weight_norm == 0.0, f'{case}: weights moved without adaptation'
    if 'projected' in case:
        assert projected > 0, f'{case}: the projection never acted, the case tests nothing'
    if 'saturating' in case:
        assert saturated > 0, f'{case}: the torque never saturated'


def test_refused_inputs_raise_as_before_and_change_nothing(trajectory):
    """Each bad input raises the NumPy path's error and leaves the adaptive state as it was."""
    params = ControllerParams(residual_feedforward=True)
    fused = FatTrackingController(params)
    numpy_path = _NumpyController(params)
    rng = np.random.default_rng(7)
    for k in range(20):
        x, ref = _random_step(rng, trajectory, k * 0.005)
        fused.update(k * 0.005, 0.005, x, ref)
        numpy_path.update(k * 0.005, 0.005, x, ref)
    good_x, good_ref = _random_step(rng, trajectory, 0.1)
    nan_x = good_x.copy()
    nan_x[4] = math.nan
    singular_x = good_x.copy()
    singular_x[10] = 0.5 * math.pi
    big_quat_x = good_x.copy()
    big_quat_x[2:6] *= 3.0
    bad = [
        (0.1, 0.005, nan_x, good_ref),
        (0.1, 0.005, big_quat_x, good_ref),
        (0.1, 0.005, singular_x, good_ref),
        (0.1, 0.005, good_x[:12], good_ref),
        (0.1, 0.005, nan_x, dataclasses.replace(good_ref, q=np.zeros(3))),
        (0.1, 0.005, good_x, dataclasses.replace(good_ref, q=np.zeros(3))),
        (0.1, 0.005, good_x, dataclasses.replace(good_ref, omega=np.array([0, math.inf, 0]))),
        (0.1, 0.005, good_x, dataclasses.replace(good_ref, quaternion=np.zeros(4))),
        (0.1, 0.005, good_x, dataclasses.replace(good_ref, residual=np.full(3, math.nan))),
        (0.1, 0.005, good_x, dataclasses.replace(good_ref, residual=np.zeros(2))),
        (0.1, -0.005, good_x, good_ref),
        (math.nan, 0.005, good_x, good_ref),
    ]
    before = fused.estimator.weights
    for t, dt, x, ref in bad:
        with pytest.raises(InvalidInputError) as expected:
            numpy_path.update(t, dt, x, ref)
        with pytest.raises(InvalidInputError) as got:
            fused.update(t, dt, x, ref)
        assert str(got.value) == str(expected.value), 'a refused input reports differently'
    np.testing.assert_array_equal(fused.estimator.weights, before,
                                  err_msg='a refused input changed the weights')
    # a refused input must not have advanced the filter or the observer either
    tau_ref, diag_ref = numpy_path.update(0.1, 0.005, good_x, good_ref)
    tau, diag = fused.update(0.1, 0.005, good_x, good_ref)
    _assert_close(tau, tau_ref, 'torque after refused inputs', params.torque_limit)
    _assert_close(diag.adaptation_error, diag_ref['adaptation_error'],
                  'observer error after refused inputs')


def test_reference_with_plain_sequences_takes_the_slow_path(trajectory):
    """Fields given as lists/tuples (not arrays) are packed by the generic path, same result."""
    params = ControllerParams()
    fused = FatTrackingController(params)
    numpy_path = _NumpyController(params)
    ref = trajectory.sample(0.7)
    plain = dataclasses.replace(ref, position=list(ref.position), q=tuple(ref.q))
    x = ref.state_array() + 1e-3
    tau_ref, diag_ref = numpy_path.update(0.7, 0.005, list(x), plain)
    tau, diag = fused.update(0.7, 0.005, list(x), plain)
    _assert_close(tau, tau_ref, 'torque (list inputs)', params.torque_limit)


def test_warm_started_weights_are_used_and_reset_clears_them(trajectory):
    """The kernel works on the estimator's live weights: set_weights and reset reach it."""
    params = ControllerParams()
    fused = FatTrackingController(params)
    numpy_path = _NumpyController(params)
    w = np.random.default_rng(3).normal(0.0, 0.1, fused.estimator.weights.shape)
    fused.estimator.set_weights(w)
    numpy_path.fat.set_weights(w)
    ref = trajectory.sample(1.3)
    x = ref.state_array() + 1e-3
    _, diag_ref = numpy_path.update(1.3, 0.005, x, ref)
    _, diag = fused.update(1.3, 0.005, x, ref)
    assert np.any(diag.disturbance_estimate != 0.0)
    _assert_close(diag.disturbance_estimate, diag_ref['disturbance_estimate'],
                  'estimate from warm-started weights')
    fused.reset()
    assert fused.weight_norm == 0.0
    _, diag = fused.update(1.3, 0.005, x, ref)
    np.testing.assert_array_equal(diag.disturbance_estimate, 0.0)


@pytest.mark.parametrize('basis', [FourierBasis(0, 1.0), FourierBasis(7, 2.5),
                                   LegendreBasis(0, 2.0), LegendreBasis(9, 4.0)],
                         ids=['fourier0', 'fourier7', 'legendre0', 'legendre9'])
def test_basis_kernel_equals_the_basis_classes(basis):
    est = FatEstimator(FatParams(basis='fourier' if isinstance(basis, FourierBasis)
                                 else 'legendre',
                                 basis_order=getattr(basis, 'n_harmonics',
                                                     getattr(basis, 'order', 0)),
                                 window_s=basis.window_s), n_outputs=1)
    _, spec = est._kernel_arrays()
    z = np.empty(basis.size)
    for t in np.random.default_rng(5).uniform(-30.0, 30.0, 200):
        K.basis_into(int(spec[0]), int(spec[1]), spec[2], float(t), z)
        _assert_close(z, basis(float(t)), f'basis at t = {t}', max(1.0, basis.size))


@pytest.mark.parametrize('leakage, bound', [(0.0, 1e6), (0.3, 1e6), (0.3, 0.01)])
def test_weight_update_kernel_equals_fat_estimator_update(leakage, bound):
    rng = np.random.default_rng(11)
    est = FatEstimator(FatParams(basis_order=3, gain=50.0, leakage=leakage,
                                 weight_bound=bound), n_outputs=3)
    w = est.weights
    _, spec = est._kernel_arrays()
    for _ in range(100):
        t = float(rng.uniform(0.0, 50.0))
        dt = float(rng.uniform(0.0, 0.02))
        e = rng.normal(0.0, 0.1, 3)
        est.update(t, dt, e)
        if dt > 0.0:
            K.zoh_weight_update(w, est.basis(t), e, dt, spec[3], spec[4], spec[5])
        _assert_close(w, est.weights, 'ZOH weight update', max(1.0, est.weight_norm))


def test_midpoint_prediction_is_exact_to_first_order(trajectory):
    """advance_to_midpoint on a reference state lands on the reference at t + half, O(half^2)."""
    radius = ControllerParams().model.shell_radius
    for t in (0.4, 1.3, 2.2):
        x = trajectory.sample(t).state_array()
        ref = reference_array(trajectory.sample(t))
        misses = []
        for half in (0.004, 0.002):
            out = np.empty(13)
            K.advance_to_midpoint(x, ref, half, radius, out)
            ahead = trajectory.sample(t + half).state_array()
            if ahead[2:6] @ out[2:6] < 0.0:
                ahead[2:6] *= -1.0
            misses.append(np.max(np.abs(out - ahead)))
            np.testing.assert_allclose(out, _midpoint_state(x, ref, half, radius), atol=1e-15)
        # second-order remainder: halving the step quarters the miss (up to rounding)
        assert misses[1] < 0.3 * misses[0] + 1e-12, (t, misses)
        assert misses[0] < 1e-3, (t, misses)
