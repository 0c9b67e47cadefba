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
Splicing a continuous plan onto a moving one (core/reference/splice.py).

The old plan is the quarter circle then line of ``tools/curve_paths.py`` with the shipped
limits; the new paths are what a planner replanning from the robot's pose would send: dense
points from the current position, heading and curvature, bending the other way (an S-curve).
"""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, PathError, UnreachableError
from ros_sphere_robot.core.harness import run_closed_loop
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import (plan_continuous, ReferenceOptions,
                                             SampledTrajectory, splice_continuous)
from ros_sphere_robot.tools.curve_paths import quarter_circle_line

PARAMS = SphereParams()
LIMITS = PlanLimits(max_swing_rad=0.2, max_swing_rate_rad_s=2.0, min_duration_s=0.2,
                    max_duration_s=4.0)
REFERENCE = ReferenceOptions(max_gimbal_rate_rad_s=24.0)
R = PARAMS.shell_radius
MID_CURVE = 3.0025   # s: on the arc at 0.35 m/s, between two samples (200 Hz)


@pytest.fixture(scope='module')
def old():
    return plan_continuous(SphereState.at_rest(), quarter_circle_line(), PARAMS, LIMITS,
                           reference=REFERENCE)


def turn_back_path(traj, t, k_end=-1.5, turn=1.2, straight=0.8, ds=0.01):
    """
    Return dense points of an S-curve from the reference's pose at ``t``.

    It starts from the position, heading and curvature of ``traj``'s curve there, its
    curvature goes to ``k_end`` over 0.6 m (smoothstep), stays until the heading has turned
    by ``turn`` the other way, then a line of ``straight`` metres.
    """
    law_t = traj.motion_start_s + np.arange(len(traj.law.s)) * traj.law.dt
    arc = float(np.interp(t, law_t, traj.law.s))
    psi = float(np.interp(arc, traj.curve.s, traj.curve.heading))
    k0 = float(np.interp(arc, traj.curve.s, traj.curve.curvature))
    x = np.array(traj.sample(t).position, dtype=float)
    psi0, s, pts = psi, 0.0, []
    while True:
        u = min(1.0, s / 0.6)
        k = k0 + (k_end - k0) * u * u * (3.0 - 2.0 * u)
        if u >= 1.0 and (psi - psi0) * math.copysign(1.0, k_end) >= turn:
            break
        psi += k * ds
        x = x + ds * np.array([math.cos(psi), math.sin(psi)])
        pts.append(x)
        s += ds
    line = x + np.outer(np.arange(1, int(round(straight / ds)) + 1) * ds,
                        [math.cos(psi), math.sin(psi)])
    return np.vstack([np.array(pts), line])


class Concatenated:
    """The reference a caller runs: ``first`` before ``t_splice``, ``then`` after it."""

    def __init__(self, first, then, t_splice):
        self.first, self.then, self.t_splice = first, then, t_splice
        self.duration = t_splice + then.duration

    def sample(self, t):
        if t < self.t_splice:
            return self.first.sample(t)
        return self.then.sample(t - self.t_splice)


def jumps(before, after):
    """Largest differences of two reference samples, by quantity."""
    sign = 1.0 if float(before.quaternion @ after.quaternion) >= 0.0 else -1.0
    return {'position': np.max(np.abs(before.position - after.position)),
            'velocity': R * np.max(np.abs(before.omega[:2] - after.omega[:2])),
            'acceleration': R * np.max(np.abs(before.omega_dot[:2] - after.omega_dot[:2])),
            'quaternion': np.max(np.abs(before.quaternion - sign * after.quaternion)),
            'omega': np.max(np.abs(before.omega - after.omega)),
            'q': np.max(np.abs(before.q - after.q)),
            'q_dot': np.max(np.abs(before.q_dot - after.q_dot)),
            'q_ddot': np.max(np.abs(before.q_ddot - after.q_ddot)),
            'tau_ff': np.max(np.abs(before.tau_ff - after.tau_ff))}


# what the state may jump by: the state to interpolation rounding, the lean (q, its rates, the
# torques) by exp(-w0 lead_s) ~ 7e-4 of the change of motion (measured: 5e-7 rad, 1e-4 rad/s,
# 1e-4 rad/s^2, 6e-7 N m)
BOUNDS = {'position': 1e-8, 'velocity': 1e-8, 'acceleration': 1e-8, 'quaternion': 1e-8,
          'omega': 1e-7, 'q': 5e-6, 'q_dot': 1e-3, 'q_ddot': 1e-3}
TORQUE_JUMP = 1e-4   # of the plan's peak torque (the aim was 5 %)


@pytest.mark.parametrize('t_splice', [0.2, 3.0, MID_CURVE, 4.4, 6.9, 7.2],
                         ids=['pre-actuation', 'mid-curve', 'mid-curve-off-grid', 'line',
                              'braking-into-old-end', 'pendulum-settling'])
def test_splice_is_continuous(old, t_splice):
    new = splice_continuous(old, t_splice, turn_back_path(old, t_splice), PARAMS, LIMITS,
                            reference=REFERENCE)
    peak = new.info.max_torque_nm
    for before, after in ((old.sample(t_splice), new.sample(0.0)),
                          (old.sample(t_splice - 1e-9), new.sample(1e-9))):
        jump = jumps(before, after)
        for name, bound in BOUNDS.items():
            assert jump[name] <= bound, (
                f'{name} jumps by {jump[name]:.2g} at the splice ({t_splice} s), more than '
                f'{bound:g}: the new plan must start in the old state')
        assert jump['tau_ff'] <= TORQUE_JUMP * peak, (
            f'the feedforward torque jumps by {jump["tau_ff"]:.2g} N m at the splice, more '
            f'than {TORQUE_JUMP:g} of the peak {peak:.3g} N m: the lean must go on from the '
            f'old one')
    assert not new.starts_at_rest and list(new.rest_times()) == [new.duration], \
        'a spliced plan is at rest only at its end (a schedule must not cut it at 0)'


def test_splice_keeps_the_old_motion_for_lead_s(old):
    new = splice_continuous(old, MID_CURVE, turn_back_path(old, MID_CURVE), PARAMS, LIMITS,
                            reference=REFERENCE)
    lead = 0.5
    h = new.law.dt
    new_t = new.motion_start_s + np.arange(len(new.law.s)) * h + MID_CURVE
    old_t = old.motion_start_s + np.arange(len(old.law.s)) * h
    kept = new_t <= MID_CURVE + lead - h
    assert new_t[0] < MID_CURVE - 0.2, 'the law keeps a window of history (a re-splice)'
    assert np.max(np.abs(np.interp(new_t[kept], old_t, old.law.s_dot)
                         - new.law.s_dot[kept])) < 1e-12, (
        'the smoothed speed must be the old one up to t_splice + lead_s (the Hann window '
        'is local and the raw speed is kept up to t_keep)')
    ts = MID_CURVE + np.arange(0.0, lead, 0.01)
    a, b = old.sample_many(ts), new.sample_many(ts - MID_CURVE)
    assert np.max(np.abs(a.position - b.position)) < 1e-9, \
        'the path must be the old one while the old motion is kept'
    assert np.max(np.abs(a.omega_dot[:, :2] - b.omega_dot[:, :2])) < 1e-7, \
        'the centre acceleration (what drives the lean) must be the old one there'
    # after the splice the lean follows the new future: a departure growing as exp(w0 t)
    assert np.max(np.abs(a.q - b.q)) > 1e-6


def test_torque_jump_decays_with_the_lead_as_the_inversion_kernel(old):
    # on the line, the change of motion at t_splice + lead_s is about the same for both
    path = turn_back_path(old, 4.4)
    jump = []
    for lead in (0.5, 0.7):
        new = splice_continuous(old, 4.4, path, PARAMS, LIMITS, reference=REFERENCE,
                                lead_s=lead)
        jump.append(jumps(old.sample(4.4), new.sample(0.0))['q_dot'])
    w0 = 14.5
    assert jump[1] < 4.0 * math.exp(-w0 * 0.2) * jump[0], (
        f'the gimbal-rate jump fell from {jump[0]:.2g} to {jump[1]:.2g} rad/s with 0.2 s more '
        f'lead: the lean at the splice answers the new motion as exp(-{w0} dt)')


def test_spliced_plan_is_consistent_and_ends_at_the_goal(old):
    path = turn_back_path(old, MID_CURVE)
    new = splice_continuous(old, MID_CURVE, path, PARAMS, LIMITS, reference=REFERENCE)
    assert new.info.max_residual_nm < 1e-6, (
        f'residual {new.info.max_residual_nm:.2g} N m: the spliced reference must satisfy '
        f'the shell equations as plan_continuous does')
    assert np.max(np.abs(new.arrays.position[-1] - path[-1])) < 1e-9, 'ends at the new goal'
    assert new.law.s_dot[-1] == 0.0 and np.allclose(new.arrays.omega[-1, :2], 0.0)
    assert new.info.length_m > 1.5 and new.info.min_speed_mps > 0.1
    curve = new.curve
    dk = np.abs(np.diff(curve.curvature)) / np.diff(curve.s)
    assert np.max(dk) < 30.0, (
        f'curvature changes by {np.max(dk):.3g} 1/m per metre somewhere: the blend from the '
        f'old curve and the merge must be smooth (the lateral acceleration is continuous)')
    assert np.max(np.abs(curve.curvature)) * 0.2 <= 1.0, 'within the turn radius limit'
    assert new.info.max_lean_rad <= LIMITS.max_swing_rad


def test_closed_loop_follows_the_spliced_reference_without_stopping(old):
    path = turn_back_path(old, MID_CURVE)
    new = splice_continuous(old, MID_CURVE, path, PARAMS, LIMITS, reference=REFERENCE)
    ref = Concatenated(old, new, MID_CURVE)
    res = run_closed_loop(ref, PARAMS, settle_s=2.0)
    err = res.metrics(PARAMS.shell_radius).max_tracking_error
    final = float(np.hypot(*(res.state[-1, :2] - path[-1])))
    assert err < 0.02, f'largest tracking error {err:.3g} m across the splice'
    assert final < 0.005, f'the robot stops {final:.3g} m from the new goal'
    t_end = MID_CURVE + new.motion_start_s + new.law.duration
    ts = np.arange(old.motion_start_s + 0.6, t_end - 0.6, 0.01)
    speed = np.array([R * np.hypot(*ref.sample(t).omega[:2]) for t in ts])
    assert np.min(speed) > 0.05, (
        f'the reference slows to {np.min(speed):.3g} m/s at {ts[np.argmin(speed)]:.2f} s: the '
        f'splice must go on without a stop')


def test_splice_of_a_splice(old):
    first = splice_continuous(old, 3.0, turn_back_path(old, 3.0), PARAMS, LIMITS,
                              reference=REFERENCE)
    t2 = 1.0025
    second = splice_continuous(first, t2, turn_back_path(first, t2, k_end=1.0, turn=0.8),
                               PARAMS, LIMITS, reference=REFERENCE)
    jump = jumps(first.sample(t2), second.sample(0.0))
    for name, bound in BOUNDS.items():
        assert jump[name] <= bound, f'{name} jumps by {jump[name]:.2g} at the second splice'
    assert jump['tau_ff'] <= TORQUE_JUMP * second.info.max_torque_nm
    assert second.info.max_residual_nm < 1e-6


def test_splice_at_rest_is_planning_afresh(old):
    path = turn_back_path(old, old.duration)
    end = old.sample(old.duration)
    fresh = plan_continuous(SphereState(position=end.position, quaternion=end.quaternion,
                                        q=end.q), path, PARAMS, LIMITS, reference=REFERENCE)
    for t_splice in (old.duration, old.duration + 1.0):
        new = splice_continuous(old, t_splice, path, PARAMS, LIMITS, reference=REFERENCE)
        assert new.starts_at_rest and new.duration == fresh.duration
        for name in ('position', 'quaternion', 'omega', 'q', 'q_dot', 'tau_ff'):
            assert np.array_equal(getattr(new.arrays, name), getattr(fresh.arrays, name)), \
                f'{name}: at rest a splice is plan_continuous from the old end state'
    assert np.max(np.abs(fresh.arrays.q[0] - end.q)) < 1e-3, \
        'the old q carries the gimbal branch and 2 pi multiples on'


def test_bad_inputs_are_refused(old):
    path = turn_back_path(old, MID_CURVE)
    with pytest.raises(InvalidInputError, match='ContinuousTrajectory'):
        splice_continuous(SampledTrajectory(old.arrays, R), 1.0, path)
    for bad in (-0.1, math.nan, math.inf, 'soon'):
        with pytest.raises(InvalidInputError, match='t_splice'):
            splice_continuous(old, bad, path, PARAMS, LIMITS, reference=REFERENCE)
    for bad in (np.zeros(2), np.zeros((0, 2)), np.zeros((3, 3)), [[0.0, math.nan]]):
        with pytest.raises(PathError, match='vertices'):
            splice_continuous(old, MID_CURVE, bad, PARAMS, LIMITS, reference=REFERENCE)
    with pytest.raises(InvalidInputError, match='lead_s'):
        splice_continuous(old, MID_CURVE, path, PARAMS, LIMITS, reference=REFERENCE,
                          lead_s=0.0)
    # a goal on the stretch the robot is committed to
    committed = old.sample(MID_CURVE + 0.5).position
    with pytest.raises(PathError, match='committed'):
        splice_continuous(old, MID_CURVE, [committed], PARAMS, LIMITS, reference=REFERENCE)
    # a goal ahead on the old path that the robot, at 0.5 m/s on the line, cannot stop at
    near = old.sample(5.0).position + np.array([0.0, 0.3])
    with pytest.raises(UnreachableError, match='cannot stop'):
        splice_continuous(old, 4.3, [near], PARAMS, LIMITS, reference=REFERENCE)
    first = splice_continuous(old, MID_CURVE, path, PARAMS, LIMITS, reference=REFERENCE)
    with pytest.raises(InvalidInputError, match='within two samples'):
        splice_continuous(first, 0.004, turn_back_path(first, 0.004), PARAMS, LIMITS,
                          reference=REFERENCE)
