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


"""The loop supervisor of core/supervisor.py: timing and tracking faults, sticky stop, resume."""

import math
import time

import numpy as np
import pytest

from ros_sphere_robot.core.braking import plan_brake
from ros_sphere_robot.core.controller import ControllerParams, FatTrackingController
from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.monitoring import tracking_sample, TrackingSample
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline
from ros_sphere_robot.core.simulation import SpherePlant
from ros_sphere_robot.core.supervisor import (LoopSupervisor, stop_controller_params,
                                              SupervisorMode, SupervisorParams)

MS = 1_000_000
REST = TrackingSample()
MOVING = TrackingSample(speed_mps=0.5, pendulum_rate_rad_s=1.0)


def _feed(sup, t_ns, period_ns, n, tracking=REST, age_ns=0):
    """Feed n updates every period_ns from t_ns; return (decisions, next time)."""
    out = []
    for _ in range(n):
        out.append(sup.update(stamp_ns=t_ns - age_ns, now_ns=t_ns + 0, tracking=tracking))
        t_ns += period_ns
    return out, t_ns


def test_nominal_timing_is_nominal_with_the_stamp_interval():
    sup = LoopSupervisor()
    ds, _ = _feed(sup, 0, 5 * MS, 400, MOVING)
    assert all(d.mode is SupervisorMode.NOMINAL and d.cause == '' for d in ds)
    assert ds[-1].rate_hz == pytest.approx(200.0, rel=1e-6)
    assert ds[-1].dt_s == pytest.approx(0.005)


def test_dt_follows_jittered_stamps():
    sup = LoopSupervisor()
    rng = np.random.default_rng(3)
    t = 0
    stamps = []
    for _ in range(50):
        t += int(rng.integers(3 * MS, 7 * MS))
        stamps.append(t)
        d = sup.update(stamp_ns=t, now_ns=t + MS, tracking=MOVING)
    assert d.dt_s == pytest.approx((stamps[-1] - stamps[-2]) * 1e-9)
    # a repeated stamp (the same state twice) integrates nothing
    assert sup.update(stamp_ns=t, now_ns=t + 2 * MS, tracking=MOVING).dt_s == 0.0


def test_missed_periods_degrade_then_stop():
    sup = LoopSupervisor()
    _, t = _feed(sup, 0, 5 * MS, 200, MOVING)
    # every 10th update two periods are missed (a 15 ms gap > 1/min_rate_hz = 10 ms): warn
    d = None
    for k in range(100):
        t += 15 * MS if k % 10 == 0 else 5 * MS
        d = sup.update(stamp_ns=t, now_ns=t, tracking=MOVING)
    assert d.mode is SupervisorMode.DEGRADED and 'periods longer' in d.cause
    # every second update 12 ms late: the average (117 Hz) passes, but more than
    # late_periods_limit (25) late periods fill the window -> stop
    for k in range(80):
        t += 12 * MS if k % 2 == 0 else 5 * MS
        d = sup.update(stamp_ns=t, now_ns=t, tracking=MOVING)
        if d.mode is SupervisorMode.STOPPING:
            break
    assert d.mode is SupervisorMode.STOPPING and 'late_periods_limit' in d.cause
    assert d.started_stop


def test_a_200_ms_stall_starts_a_stop_with_its_length():
    sup = LoopSupervisor()
    _, t = _feed(sup, 0, 5 * MS, 100, MOVING)
    t += 205 * MS
    d = sup.update(stamp_ns=t, now_ns=t, tracking=MOVING)
    assert d.mode is SupervisorMode.STOPPING and d.started_stop
    assert d.cause == 'control stall of 0.21 s (> max_gap_s 0.1 s)'
    assert d.dt_s == pytest.approx(0.1), 'the integration step is capped at max_gap_s'


def test_rate_drop_to_40_hz_stops_within_the_window():
    sup = LoopSupervisor(SupervisorParams(late_periods_limit=100000))
    _, t = _feed(sup, 0, 5 * MS, 200, MOVING)
    t_drop = t
    for _ in range(40):
        d = sup.update(stamp_ns=t, now_ns=t, tracking=MOVING)
        if d.mode is SupervisorMode.STOPPING:
            break
        t += 25 * MS
    assert d.mode is SupervisorMode.STOPPING
    assert d.cause.startswith('control rate') and 'below min_rate_hz 100 Hz' in d.cause
    assert (t - t_drop) * 1e-9 <= SupervisorParams().rate_window_s
    _, t = _feed(sup, t + 25 * MS, 25 * MS, 40, MOVING)
    assert sup.update(stamp_ns=t, now_ns=t, tracking=MOVING).rate_hz == pytest.approx(40.0)


def test_the_default_rules_catch_the_same_drop_within_the_window():
    sup = LoopSupervisor()
    _, t = _feed(sup, 0, 5 * MS, 200, MOVING)
    ds, _ = _feed(sup, t, 25 * MS, 20, MOVING)
    first = next(d for d in ds if d.mode is SupervisorMode.STOPPING)
    assert first.cause.startswith('control rate'), first.cause


def test_stale_state_stops():
    sup = LoopSupervisor()
    _, t = _feed(sup, 0, 5 * MS, 50, MOVING, age_ns=2 * MS)
    # the stamps still advance, but the state arrives 60 ms late: ridden out (like a gap)
    d = sup.update(stamp_ns=t - 2 * MS, now_ns=t + 58 * MS, tracking=MOVING)
    assert d.mode is not SupervisorMode.STOPPING, d.cause
    # 120 ms late: stale, the robot is stopped
    d = sup.update(stamp_ns=t + 3 * MS, now_ns=t + 123 * MS, tracking=MOVING)
    assert d.mode is SupervisorMode.STOPPING
    assert d.cause == 'state is 0.12 s old when used (> max_state_age_s 0.1 s)'


@pytest.mark.parametrize('which', ['clock', 'stamp'])
def test_time_running_backwards_stops(which):
    sup = LoopSupervisor()
    _, t = _feed(sup, 10_000 * MS, 5 * MS, 50, MOVING)
    back = t - 1000 * MS
    d = (sup.update(stamp_ns=t, now_ns=back, tracking=MOVING) if which == 'clock' else
         sup.update(stamp_ns=back, now_ns=t, tracking=MOVING))
    assert d.mode is SupervisorMode.STOPPING and 'ran backwards by' in d.cause
    assert d.dt_s == 0.0 or which == 'clock'


def _rolling(sup, x0, speed, t_ns, n, frame='odom'):
    """Feed n states of a robot rolling along +x at ``speed`` from x0; return (last, t, x)."""
    x = x0
    d = None
    for _ in range(n):
        d = sup.update(stamp_ns=t_ns, now_ns=t_ns,
                       tracking=TrackingSample(speed_mps=speed, x_m=x, y_m=0.0),
                       frame_id=frame)
        t_ns += 5 * MS
        x += speed * 0.005
    return d, t_ns, x


def test_rolling_fast_is_motion_not_a_discontinuity():
    # 1.5 m/s (the stack's top speed) moves 7.5 mm per 5 ms state: the speed explains it
    d, _, _ = _rolling(LoopSupervisor(), 0.0, 1.5, 0, 400)
    assert d.mode is SupervisorMode.NOMINAL and not d.discontinuity, d.cause


def test_a_state_stall_while_rolling_is_a_stall_not_a_discontinuity():
    # A loaded machine: 0.35 s without a state at 0.3 m/s, then the state 0.105 m further on.
    # The controller's dt is clamped at max_gap_s (0.1 s); the motion over the real interval
    # explains the move: a (resumable) stall fault, never a discontinuity.
    sup = LoopSupervisor()
    _, t, x = _rolling(sup, 0.0, 0.3, 10_000 * MS, 100)
    t += 350 * MS - 5 * MS
    x += 0.3 * 0.35 - 0.3 * 0.005
    d = sup.update(stamp_ns=t, now_ns=t, frame_id='odom',
                   tracking=TrackingSample(speed_mps=0.3, x_m=x, y_m=0.0))
    assert not d.discontinuity, d.cause
    assert d.started_stop and 'stall' in d.cause, d.cause


@pytest.mark.parametrize('kind', ['jump', 'frame', 'reboot'])
def test_a_state_discontinuity_stops_for_good_and_is_reported_once(kind):
    sup = LoopSupervisor()
    _, t, x = _rolling(sup, 1.0, 0.5, 10_000 * MS, 100)
    if kind == 'jump':          # a relocalised or swapped state source: 0.3 m in one step
        d = sup.update(stamp_ns=t, now_ns=t, frame_id='odom',
                       tracking=TrackingSample(speed_mps=0.5, x_m=x + 0.3, y_m=0.0))
        want = 'position jumped'
        x += 0.3
    elif kind == 'frame':
        d = sup.update(stamp_ns=t, now_ns=t, frame_id='map',
                       tracking=TrackingSample(speed_mps=0.5, x_m=x, y_m=0.0))
        want = "frame changed from 'odom' to 'map'"
    else:                       # the plant rebooted: its clock and its pose back at 0
        t, x = 0, 0.0
        d = sup.update(stamp_ns=t, now_ns=t, frame_id='odom',
                       tracking=TrackingSample(x_m=x, y_m=0.0))
        want = 'ran backwards'
    assert d.started_stop and d.discontinuity and d.mode is SupervisorMode.STOPPING
    assert d.cause.startswith('state discontinuity: ') and want in d.cause, d.cause
    # the new time base and position are the reference now: reported once, not every state
    frame = 'map' if kind == 'frame' else 'odom'
    rest = [sup.update(stamp_ns=t + k * 5 * MS, now_ns=t + k * 5 * MS, frame_id=frame,
                       tracking=TrackingSample(x_m=x, y_m=0.0)) for k in range(1, 400)]
    assert not any(r.discontinuity or r.started_stop for r in rest)
    assert rest[-1].mode is SupervisorMode.STOPPED and rest[-1].cause == d.cause
    assert not any(r.may_resume for r in rest), (
        'after a discontinuity the goal is over: the stop never resumes by itself')


def test_a_discontinuity_during_a_stop_restarts_the_stop_from_the_new_state():
    sup = LoopSupervisor()
    _, t, x = _rolling(sup, 0.0, 0.5, 0, 50)
    sup.stop('stop requested (test)')
    d, t, x = _rolling(sup, x, 0.5, t, 5)
    assert d.mode is SupervisorMode.STOPPING
    d = sup.update(stamp_ns=t, now_ns=t, tracking=TrackingSample(x_m=x - 1.0, y_m=0.0))
    assert d.started_stop and d.discontinuity, 'the brake planned from the old state is void'


def test_stop_is_sticky_until_at_rest_then_may_resume_exactly_once():
    p = SupervisorParams()
    sup = LoopSupervisor(p)
    _, t = _feed(sup, 0, 5 * MS, 100, MOVING)
    t += 250 * MS
    t_fault = t
    assert sup.update(stamp_ns=t, now_ns=t, tracking=MOVING).mode is SupervisorMode.STOPPING
    # healthy timing but still moving: STOPPING, whatever the figures
    ds, t = _feed(sup, t + 5 * MS, 5 * MS, 300, MOVING)
    assert all(d.mode is SupervisorMode.STOPPING and 'stall' in d.cause for d in ds)
    assert not any(d.may_resume for d in ds)
    # at rest: STOPPED after rest_time_s, then one may_resume, then holding
    ds, t = _feed(sup, t, 5 * MS, 600, REST)
    modes = [d.mode for d in ds]
    i_stopped = modes.index(SupervisorMode.STOPPED)
    assert i_stopped * 5 * MS * 1e-9 == pytest.approx(p.rest_time_s, abs=0.006)
    resumes = [i for i, d in enumerate(ds) if d.may_resume]
    assert len(resumes) == 1
    assert (t - 600 * 5 * MS + resumes[0] * 5 * MS - t_fault) * 1e-9 >= p.resume_after_s
    assert sup.resume() and sup.mode is SupervisorMode.NOMINAL
    assert sup.update(stamp_ns=t, now_ns=t, tracking=MOVING).mode is SupervisorMode.NOMINAL


def test_timing_faults_while_stopped_restart_the_resume_clock():
    sup = LoopSupervisor()
    _, t = _feed(sup, 0, 5 * MS, 100, MOVING)
    sup.stop('x')
    sup.reset()
    t += 300 * MS
    sup.update(stamp_ns=t, now_ns=t, tracking=REST)    # stall -> STOPPING
    for _ in range(4):   # a stall every 0.5 s: never a second of healthy timing
        ds, t = _feed(sup, t + 5 * MS, 5 * MS, 100, REST)
        t += 150 * MS
        ds.append(sup.update(stamp_ns=t, now_ns=t, tracking=REST))
        assert not any(d.may_resume for d in ds)
    ds, t = _feed(sup, t + 5 * MS, 5 * MS, 300, REST)
    assert sum(d.may_resume for d in ds) == 1


def test_position_error_above_the_bound_stops():
    sup = LoopSupervisor()
    _, t = _feed(sup, 0, 5 * MS, 10, MOVING)
    d = sup.update(stamp_ns=t, now_ns=t,
                   tracking=TrackingSample(position_error_m=0.32, speed_mps=0.5))
    assert d.mode is SupervisorMode.STOPPING
    assert d.cause == 'position error 0.32 m > position_error_limit_m 0.15 m'


def test_saturation_stops_only_when_continuous_for_the_limit():
    p = SupervisorParams()
    sup = LoopSupervisor(p)
    sat = TrackingSample(saturated=True, speed_mps=0.5)
    # saturated for 0.3 s, released, saturated again: no stop
    _, t = _feed(sup, 0, 5 * MS, 60, sat)
    _, t = _feed(sup, t, 5 * MS, 1, MOVING)
    ds, t = _feed(sup, t, 5 * MS, 60, sat)
    assert all(d.mode is SupervisorMode.NOMINAL for d in ds)
    ds, t = _feed(sup, t, 5 * MS, 60, sat)
    i = next(k for k, d in enumerate(ds) if d.mode is SupervisorMode.STOPPING)
    assert (60 + i) * 0.005 == pytest.approx(p.saturation_time_limit_s, abs=0.006)
    assert ds[i].cause.startswith('torque saturated for 0.5')


def test_lean_and_pendulum_rate_faults():
    for tr, word in ((TrackingSample(lean_rad=1.45), 'lean'),
                     (TrackingSample(pendulum_rate_rad_s=20.0), 'pendulum rate')):
        sup = LoopSupervisor()
        d = sup.update(stamp_ns=0, now_ns=0, tracking=tr)
        assert d.mode is SupervisorMode.STOPPING and word in d.cause


def test_tracking_fault_does_not_resume_while_the_timing_is_bad():
    sup = LoopSupervisor(SupervisorParams(late_periods_limit=100000))
    _, t = _feed(sup, 0, 5 * MS, 100, MOVING)
    sup.update(stamp_ns=t, now_ns=t, tracking=TrackingSample(position_error_m=1.0))
    ds, t = _feed(sup, t + 25 * MS, 25 * MS, 200, REST)     # at rest, but 40 Hz
    assert ds[-1].mode is SupervisorMode.STOPPED
    assert not any(d.may_resume for d in ds)
    assert 'position error' in ds[-1].cause, 'the first cause is kept'
    ds, t = _feed(sup, t, 5 * MS, 400, REST)                 # timing back
    assert sum(d.may_resume for d in ds) == 1


def test_external_stop_never_resumes_by_itself():
    sup = LoopSupervisor()
    _, t = _feed(sup, 0, 5 * MS, 10, MOVING)
    sup.stop('operator pressed stop')
    d = sup.update(stamp_ns=t, now_ns=t, tracking=MOVING)
    assert d.mode is SupervisorMode.STOPPING and d.cause == 'operator pressed stop'
    ds, t = _feed(sup, t + 5 * MS, 5 * MS, 1000, REST)
    assert ds[-1].mode is SupervisorMode.STOPPED and not any(d.may_resume for d in ds)
    assert not sup.resume()
    sup.reset()
    assert sup.update(stamp_ns=t, now_ns=t, tracking=REST).mode is SupervisorMode.NOMINAL


def test_parameters_are_checked():
    with pytest.raises(ParameterError, match='min_rate_hz'):
        SupervisorParams(min_rate_hz=190.0, degraded_rate_hz=150.0)
    with pytest.raises(ParameterError, match='max_gap_s'):
        SupervisorParams(max_gap_s=0.005)


def test_stop_controller_params_rule():
    cp = ControllerParams()
    for rate in (200.0, 40.0):
        stop = stop_controller_params(cp, rate)
        assert not stop.adaptive and stop.position_gain == cp.position_gain
    off = ControllerParams(adaptive=False)
    assert stop_controller_params(off, 40.0) is off


def test_update_is_cheap():
    sup = LoopSupervisor()
    n = 20000
    t = 0
    start = time.perf_counter()
    for _ in range(n):
        sup.update(stamp_ns=t, now_ns=t, tracking=MOVING)
        t += 5 * MS
    per_call = (time.perf_counter() - start) / n
    print(f'LoopSupervisor.update: {per_call * 1e6:.2f} us per call')
    assert sup.mode is SupervisorMode.NOMINAL


def test_rate_drop_mid_swing_ends_in_a_safe_stop_and_may_resume_once():
    """The whole story in closed loop: 200 Hz -> 40 Hz at peak speed -> stop -> 200 Hz."""
    P = SphereParams()
    plan = plan_polyline(SphereState.at_rest(), [[1.0, 0.0]], P, PlanLimits())
    plant = SpherePlant(P, dt=1e-3)
    plant.reset(plan.sample(0.0).state_array())
    ctrl = FatTrackingController(ControllerParams())
    sup = LoopSupervisor()
    t_ns, reference, t_ref0 = 0, plan, 0.0
    starts, resumes, max_lean = [], [], 0.0
    stopped_at = None
    while t_ns < 9_000 * MS:
        period = 25 * MS if 937 * MS <= t_ns < 4_000 * MS else 5 * MS
        x = plant.measure()
        t = t_ns * 1e-9
        ref = reference.sample(t - t_ref0)
        dt = sup.interval(t_ns)
        tau, diag = ctrl.update(t, dt, x, ref)
        d = sup.update(stamp_ns=t_ns, now_ns=t_ns, tracking=tracking_sample(
            x, diag.position_error_norm, diag.saturated, P.shell_radius))
        assert d.dt_s == dt
        if d.started_stop:
            starts.append(t)
            reference, t_ref0 = plan_brake(x, P), t
            ctrl = FatTrackingController(stop_controller_params(ctrl.params, d.rate_hz))
            tau, _ = ctrl.update(t, 0.0, x, reference.sample(0.0))
        if d.mode is SupervisorMode.STOPPED and stopped_at is None:
            stopped_at = t
        if d.may_resume:
            resumes.append(t)
        plant.step(t, period * 1e-9, tau)
        max_lean = max(max_lean, tracking_sample(plant.state, 0.0, False, 1.0).lean_rad)
        t_ns += period
    assert len(starts) == 1 and 0.94 <= starts[0] <= 0.94 + 0.5, starts
    assert stopped_at is not None and stopped_at < 4.0 + 1.0
    assert max_lean < 1.3, f'pendulum swung to {max_lean:.2f} rad'
    assert len(resumes) == 1 and resumes[0] >= 4.0 + SupervisorParams().resume_after_s
    speed = P.shell_radius * math.hypot(*plant.state[6:8])
    assert speed < 0.01
