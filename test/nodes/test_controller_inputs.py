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
nodes.controller_inputs: fat_controller's state and plan inputs, without ROS.

``StateInput`` and ``PlanInput`` are mixins of the controller node; here each runs on a small
host with the attributes it uses: real watchdogs, pairing and parameters, real serialized
messages, and stand-ins for the node's clock, timers, logger and polled odom subscription
(a queue the test fills). Checked: a state's two halves pair (also after a backlog), a
joint_states before its odom waits and is answered by the retry timer, three in a row give
odom its own callback, a state before ``/clock`` waits for it, malformed messages are
counted and change nothing, the watchdog tick; a plan is adopted once both halves of it are
in, refused when broken or during a safe stop, and checked on its first use (ended, far from
the robot, re-timed when it reached the controller late with the robot at rest at its start).
"""

from collections import deque
from dataclasses import asdict
import math
import time
from types import SimpleNamespace

from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from ros_sphere_robot.adapters.paths import ns_to_stamp
from ros_sphere_robot.adapters.qos import STATE_QOS
from ros_sphere_robot.adapters.state import JOINT_NAMES
from ros_sphere_robot.adapters.trajectory import (trajectory_to_joint_trajectory,
                                                  trajectory_to_shell_trajectory)
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.monitoring import StalenessWatchdog, StatePairing
from ros_sphere_robot.core.reference import ReferenceArrays
from ros_sphere_robot.core.supervisor import SupervisorMode
from ros_sphere_robot.nodes.controller_inputs import PlanInput, StateInput
from ros_sphere_robot.params.fat_controller import FatControllerParams
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from .common import RecordingLogger

R = SphereParams().shell_radius
NS = 1_000_000_000
T0 = 7 * NS                      # the node clock when the tests start [ns]


class _Clock:
    def __init__(self, ns):
        self.ns = ns

    def now(self):
        return SimpleNamespace(nanoseconds=self.ns)


class _Timer:
    def __init__(self):
        self.resets = self.cancels = 0

    def reset(self):
        self.resets += 1

    def cancel(self):
        self.cancels += 1


class _PolledOdom:
    """A polled raw subscription (what ``PolledReader.take`` reads): a queue of CDR bytes."""

    msg_type = Odometry

    def __init__(self):
        self.handle = self
        self.queue = deque()
        self.hidden = 0              # takes that find nothing before the queue shows up

    def take_message(self, msg_type, raw):
        assert msg_type is Odometry and raw is True
        if self.hidden:
            self.hidden -= 1
            return None
        if not self.queue:
            return None
        return self.queue.popleft(), {'source_timestamp': 1, 'received_timestamp': 2}


def _cfg(**overrides):
    """Return the defaults of FatControllerParams with overrides (beyond their ROS ranges)."""
    fields = asdict(FatControllerParams())
    assert set(overrides) <= set(fields), 'a parameter the mixin reads was renamed'
    return SimpleNamespace(value=SimpleNamespace(**{**fields, **overrides}))


class StateHost(StateInput):
    """What FatControllerNode gives StateInput, the control step recorded."""

    def __init__(self, **overrides):
        self._destroyed = []                    # subscriptions destroyed on the polled node
        self._cfg = _cfg(**overrides)
        self.clock = _Clock(T0)
        self.logger = RecordingLogger()
        self._odom = self._joints = None
        self._odom_stamp_ns = self._joints_stamp_ns = self._joints_ns = 0
        self._odom_dog = StalenessWatchdog(self._cfg.value.state_timeout_s)
        self._joints_dog = StalenessWatchdog(self._cfg.value.state_timeout_s)
        self._pairing = StatePairing()
        self._polled = SimpleNamespace(node=SimpleNamespace(
            destroy_subscription=self._destroyed.append))
        self._odom_sub = self.polled = _PolledOdom()
        self._odom_waits = self._odom_misses = self._misses_in_row = self._rejected = 0
        self._clock_waiting = self._odom_callback = False
        self._retry_since = 0.0
        self._odom_retry, self._clock_retry = _Timer(), _Timer()
        self._pending_joints = None
        self.ticks, self.subscriptions = [], []

    def get_clock(self):
        return self.clock

    def get_logger(self):
        return self.logger

    def create_subscription(self, *args, **kwargs):
        self.subscriptions.append((args, kwargs))

    def _on_tick(self):
        self.ticks.append((self._odom_stamp_ns, self._joints_stamp_ns))


def _odom(stamp_ns):
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = 'odom'
    msg.pose.pose.orientation.w = 1.0
    return serialize_message(msg)


def _joints(stamp_ns):
    msg = JointState(name=list(JOINT_NAMES), position=[0.0, 0.0], velocity=[0.0, 0.0])
    msg.header.stamp = ns_to_stamp(stamp_ns)
    return serialize_message(msg)


S1, S2, S3, S4 = (T0 - 20_000_000 + k * 5_000_000 for k in range(4))   # 200 Hz stamps

MALFORMED = [b'', b'\x00\x01', b'\x07\x07\x07\x07\x07\x07\x07\x07', b'\x00\x01\x00\x00\x01']


# --- StateInput: pairing the two halves of a state ------------------------------------------

def test_a_joint_states_whose_odom_is_queued_runs_one_update_on_that_pair():
    host = StateHost()
    host.polled.queue.append(_odom(S1))
    host._on_joint_states(_joints(S1))
    assert host.ticks == [(S1, S1)]
    assert not host.polled.queue and host._odom == _odom(S1) and host._joints == _joints(S1)
    assert host._joints_ns == T0, 'arrival on the node clock'
    assert not host._odom_dog.is_stale(T0) and not host._joints_dog.is_stale(T0)
    assert host._odom_waits == 0 and host._misses_in_row == 0
    assert host._odom_retry.resets == 0


def test_after_a_backlog_each_joint_states_takes_the_odom_up_to_its_own_stamp():
    host = StateHost()
    host.polled.queue.extend([_odom(S1), _odom(S2), _odom(S3)])
    host._on_joint_states(_joints(S1))
    assert host.ticks == [(S1, S1)] and len(host.polled.queue) == 2, (
        'the newer odoms stay queued for the joint_states they belong to')
    host._on_joint_states(_joints(S2))
    host._on_joint_states(_joints(S3))
    assert host.ticks == [(S1, S1), (S2, S2), (S3, S3)]
    assert host._odom_waits == 0


def test_without_a_joint_stamp_every_queued_odom_is_taken_and_the_newest_kept():
    host = StateHost()
    host.polled.queue.extend([_odom(S1), _odom(S2), _odom(S3)])
    assert host._take_odom(T0) is False, 'no joint_states waits: nothing completed'
    assert not host.polled.queue
    assert host._odom_stamp_ns == S3 and host._odom == _odom(S3)
    assert host._odom_dog.count == 3


def test_an_odom_that_comes_during_the_wait_answers_the_joint_states_at_once():
    host = StateHost(odom_wait_s=3600.0)      # the wait ends when it comes, not at a time
    host.polled.queue.append(_odom(S1))
    host.polled.hidden = 3                     # queued a few polls after the joint_states
    host._on_joint_states(_joints(S1))
    assert host.ticks == [(S1, S1)]
    assert host._odom_waits == 1 and host._odom_misses == 0
    assert host._odom_retry.resets == 0 and host._misses_in_row == 0


def test_a_joint_states_before_its_odom_is_answered_by_the_retry_timer_when_it_comes():
    host = StateHost(odom_wait_s=0.0, state_timeout_s=3600.0)
    host._on_joint_states(_joints(S1))
    assert host.ticks == [], 'no update on half a state'
    assert host._odom_waits == 1 and host._odom_misses == 1 and host._misses_in_row == 1
    assert host._odom_retry.resets == 1 and host._pairing.waiting
    host._on_odom_retry()                      # nothing yet: keep looking
    assert host.ticks == [] and host._odom_retry.cancels == 0
    host.polled.queue.append(_odom(S1))
    host._on_odom_retry()
    assert host.ticks == [(S1, S1)] and host._odom_retry.cancels == 1
    assert host._odom_sub is host.polled and host._destroyed == [], (
        'odom keeps its polled subscription: one late odom is no pattern')


def test_a_retry_gives_up_after_state_timeout_and_leaves_the_state_to_the_watchdog():
    host = StateHost(odom_wait_s=0.0)
    host._on_joint_states(_joints(S1))
    host._retry_since = time.perf_counter() - 20 * host._cfg.value.state_timeout_s
    host._on_odom_retry()
    assert host.ticks == [] and host._odom_retry.cancels == 1


def test_the_retry_timer_stops_once_the_waiting_state_was_answered_elsewhere():
    host = StateHost(odom_wait_s=0.0, state_timeout_s=3600.0)
    host._on_joint_states(_joints(S1))
    host.polled.queue.append(_odom(S1))
    host._on_watchdog()                         # the watchdog tick took the odom first
    assert host.ticks == [(S1, S1)]
    host._on_odom_retry()
    assert host.ticks == [(S1, S1)], 'one update per state'
    assert host._odom_retry.cancels == 1


def test_an_odom_of_another_timeline_never_completes_a_state():
    host = StateHost(odom_wait_s=0.0, state_timeout_s=3600.0)
    host.polled.queue.append(_odom(S1 + 5 * NS))   # a rebooted plant's stamps differ by 5 s
    host._on_joint_states(_joints(S1))
    host._on_odom_retry()
    assert host.ticks == [] and host._pairing.waiting


def _late(host, stamp_ns):
    """Play a joint_states whose odom comes after it, answered by the retry timer."""
    host._on_joint_states(_joints(stamp_ns))
    host.polled.queue.append(_odom(stamp_ns))
    host._on_odom_retry()


def test_three_joint_states_in_a_row_before_their_odom_give_odom_its_own_callback():
    host = StateHost(odom_wait_s=0.0, state_timeout_s=3600.0)
    _late(host, S1)
    _late(host, S2)
    assert host.subscriptions == [] and host._misses_in_row == 2
    host._on_joint_states(_joints(S3))          # the third
    assert host._odom_callback is True
    [(args, kwargs)] = host.subscriptions
    assert args == (Odometry, 'odom', host._on_odom, STATE_QOS) and kwargs == {'raw': True}
    assert host.logger.count('warning', 'odom came after joint_states 3 times in a row') == 1
    assert host._odom_sub is host.polled, 'the polled one stays until this state is answered'
    host._on_odom(_odom(S3))                    # its odom, on the new callback
    assert host.ticks == [(S1, S1), (S2, S2), (S3, S3)]
    host._on_odom_retry()                       # answered: the polled subscription goes
    assert host._destroyed == [host.polled] and host._odom_sub is None
    # from now on the update runs at whichever half comes last, without waiting
    waits = host._odom_waits
    host._on_joint_states(_joints(S4))
    assert host._odom_waits == waits and host.ticks[-1] == (S3, S3)
    host._on_odom(_odom(S4))
    assert host.ticks[-1] == (S4, S4) and len(host.ticks) == 4


def test_an_odom_on_both_subscriptions_after_the_switch_runs_one_update():
    host = StateHost(odom_wait_s=0.0, state_timeout_s=3600.0)
    _late(host, S1)
    _late(host, S2)
    host._on_joint_states(_joints(S3))
    host.polled.queue.append(_odom(S3))         # queued on the polled one as well
    host._on_odom_retry()
    assert host.ticks[-1] == (S3, S3) and host._odom_sub is None
    host._on_odom(_odom(S3))                    # the same odom on the callback
    assert len(host.ticks) == 3, 'one update per state'


def test_a_paired_state_resets_the_count_of_late_odoms():
    host = StateHost(odom_wait_s=0.0, state_timeout_s=3600.0)
    _late(host, S1)
    _late(host, S2)
    host.polled.queue.append(_odom(S3))
    host._on_joint_states(_joints(S3))          # its odom came first
    assert host._misses_in_row == 0
    _late(host, S4)
    assert host.subscriptions == [] and host._odom_callback is False
    assert len(host.ticks) == 4


def test_in_timer_mode_states_are_taken_and_only_the_timer_runs_the_update():
    host = StateHost(trigger_on_state=False)
    host.polled.queue.append(_odom(S1))
    host._on_joint_states(_joints(S1))
    assert host._joints == _joints(S1) and host._odom == _odom(S1)
    host._on_odom(_odom(S2))
    assert host._odom_stamp_ns == S2
    assert host.ticks == [] and host._odom_waits == 0


# --- StateInput: simulated time before /clock -----------------------------------------------

def test_states_before_the_clock_runs_wait_for_it_and_the_newest_is_answered_once_it_runs():
    host = StateHost()
    host.clock.ns = 0                            # use_sim_time, no /clock yet
    host._on_joint_states(_joints(S1))
    host._on_joint_states(_joints(S2))
    assert host.ticks == [] and host._pending_joints == _joints(S2)
    assert host._clock_waiting and host._clock_retry.resets == 2
    assert host.logger.count('info', 'waiting for /clock') == 1, 'said once'
    assert not host._joints_dog.ever_fed(), 'no time base: nothing is fed at time 0'
    host._on_clock_retry()                       # still no clock
    assert host._clock_retry.cancels == 0 and host.ticks == []
    host.polled.queue.append(_odom(S2))
    host.clock.ns = T0
    host._on_clock_retry()
    assert host._clock_retry.cancels == 1 and host._pending_joints is None
    assert host.ticks == [(S2, S2)] and host._joints_ns == T0
    assert host._clock_waiting is False


# --- StateInput: bad input ------------------------------------------------------------------

@pytest.mark.parametrize('data', MALFORMED)
def test_a_malformed_joint_states_is_counted_logged_and_changes_nothing(data):
    host = StateHost()
    host.polled.queue.append(_odom(S1))
    host._on_joint_states(data)
    assert host._rejected == 1 and host._joints is None and host.ticks == []
    assert host.logger.count('error', 'malformed joint_states ignored (1 so far)') == 1
    assert len(host.polled.queue) == 1 and not host._joints_dog.ever_fed()


@pytest.mark.parametrize('data', MALFORMED)
def test_a_malformed_odom_is_skipped_and_the_next_good_one_pairs(data):
    host = StateHost()
    host.polled.queue.extend([data, _odom(S1)])
    host._on_joint_states(_joints(S1))
    assert host._rejected == 1 and host.ticks == [(S1, S1)]
    assert host.logger.count('error', 'malformed odom ignored (1 so far)') == 1
    assert host._odom_dog.count == 1


def test_a_malformed_odom_on_its_callback_keeps_the_last_good_one():
    host = StateHost()
    host._on_odom(_odom(S1))
    host._on_odom(b'\x00\x01')
    assert host._rejected == 1 and host._odom == _odom(S1) and host._odom_stamp_ns == S1
    assert host.ticks == []


# --- StateInput: the watchdog tick ----------------------------------------------------------

def test_the_watchdog_runs_an_update_only_for_a_completing_odom_or_a_stale_stream():
    host = StateHost(odom_wait_s=0.0, state_timeout_s=0.05)
    host.polled.queue.append(_odom(S1))
    host._on_joint_states(_joints(S1))
    assert len(host.ticks) == 1
    host.clock.ns = T0 + 40_000_000             # fresh (40 ms < 50 ms), nothing new
    host._on_watchdog()
    assert len(host.ticks) == 1
    host.clock.ns = T0 + 60_000_000             # both streams stale: zero torque update
    host._on_watchdog()
    assert len(host.ticks) == 2


# --- PlanInput ------------------------------------------------------------------------------

class PlanHost(PlanInput):
    """What FatControllerNode gives PlanInput, the control_mode notices recorded."""

    def __init__(self, **overrides):
        self._cfg = _cfg(**overrides)
        self.logger = RecordingLogger()
        self._joint_traj = self._shell_traj = self._trajectory = self._hold = None
        self._trajectory_error = ''
        self._brake = None
        self._external_stop = False
        self._mode, self._mode_cause = SupervisorMode.NOMINAL, ''
        self._trajectory_start_ns = self._plan_stamp_ns = self._late_plans = 0
        self._trajectory_checked = True
        self.modes, self.stop_ends = [], []

    def get_logger(self):
        return self.logger

    def _publish_mode(self, text):
        self.modes.append(text)

    def _end_stop(self, why):
        self.stop_ends.append(why)
        self._external_stop = False
        self._brake = self._hold = None
        self._mode = SupervisorMode.NOMINAL

    def receive(self, plan):
        joint, shell = plan
        self._on_joint_traj(joint)
        self._on_shell_traj(shell)


def _plan_msgs(stamp_ns, start_xy=(0.0, 0.0), end_xy=None, duration=1.0,
               start_omega=(0, 0, 0)):
    """Return the messages of a plan from ``start_xy`` to ``end_xy`` (default: a rest there)."""
    a = SphereState.at_rest(*start_xy)
    b = SphereState.at_rest(*(start_xy if end_xy is None else end_xy))
    two = np.ones((2, 1))
    arrays = ReferenceArrays(
        t=np.array([0.0, duration]), position=np.vstack([a.position, b.position]),
        quaternion=two * a.quaternion, omega=np.array([start_omega, (0.0, 0.0, 0.0)]),
        omega_dot=np.zeros((2, 3)), q=two * a.q, q_dot=np.zeros((2, 2)),
        q_ddot=np.zeros((2, 2)), tau_ff=np.zeros((2, 2)), residual=np.zeros((2, 3)),
        segment=np.zeros(2, dtype=np.int64))
    return (trajectory_to_joint_trajectory(arrays, stamp_ns),
            trajectory_to_shell_trajectory(arrays, stamp_ns, R))


def _plan(*args, **kwargs):
    """Return the halves of a plan (:func:`_plan_msgs`) as the CDR bytes the node receives."""
    return tuple(serialize_message(m) for m in _plan_msgs(*args, **kwargs))


def _empty_plan(stamp_ns):
    header = Header(frame_id='odom', stamp=ns_to_stamp(stamp_ns))
    return (serialize_message(JointTrajectory(header=header, joint_names=list(JOINT_NAMES))),
            serialize_message(MultiDOFJointTrajectory(header=header, joint_names=['shell'])))


def _robot(x=0.0, y=0.0, omega=(0.0, 0.0, 0.0), q_dot=(0.0, 0.0)):
    """Return the measured state array (13,) of the robot, pendulum hanging."""
    rest = SphereState.at_rest(x, y)
    return SphereState(position=rest.position, quaternion=rest.quaternion, omega=omega,
                       q=rest.q, q_dot=q_dot).to_array()


P1, P2 = 3 * NS, 4 * NS                     # plan stamps: the plans' t = 0 [ns]


@pytest.mark.parametrize('order', ['joint first', 'shell first'])
def test_a_plan_is_adopted_once_both_its_halves_are_in_whichever_comes_first(order):
    host = PlanHost()
    joint, shell = _plan(P1, (0.0, 0.0), (0.5, 0.0), duration=2.0)
    first, second = ((host._on_joint_traj, joint), (host._on_shell_traj, shell))[
        ::1 if order == 'joint first' else -1]
    first[0](first[1])
    assert host._trajectory is None, 'half a plan is no plan'
    second[0](second[1])
    traj = host._trajectory
    assert traj is not None and traj.duration == pytest.approx(2.0)
    np.testing.assert_allclose(traj.sample(2.0).position, (0.5, 0.0), atol=1e-12)
    assert host._trajectory_start_ns == P1 and host._plan_stamp_ns == P1
    assert host._trajectory_checked is False, 'checked on its first use'
    assert host._trajectory_error == '' and host.modes == []
    assert host.logger.count('info', 'new planned trajectory: 2 points, 2 s') == 1


def test_halves_of_different_plans_wait_for_their_partner():
    host = PlanHost()
    host.receive(_plan(P1))
    old = host._trajectory
    joint, shell = _plan(P2, (0.0, 0.0), (0.3, 0.0))
    host._on_joint_traj(joint)
    assert host._trajectory is old and host._plan_stamp_ns == P1
    host._on_shell_traj(shell)
    assert host._trajectory is not old and host._plan_stamp_ns == P2


def test_an_empty_plan_cancels_the_trajectory_and_holds_where_the_robot_is():
    host = PlanHost()
    host.receive(_plan(P1))
    host._hold = object()
    host.receive(_empty_plan(P2))
    assert host._trajectory is None and host._hold is None, (
        'the hold is rebuilt at the robot on the next update')
    assert host.logger.count('info', 'empty planned trajectory: holding at rest') == 1


@pytest.mark.parametrize('half', ['joint', 'shell'])
@pytest.mark.parametrize('data', MALFORMED)
def test_a_malformed_half_is_refused_and_the_previous_plan_kept(half, data):
    host = PlanHost()
    host.receive(_plan(P1))
    old = host._trajectory
    if half == 'joint':
        host._on_joint_traj(data)
    else:
        host._on_shell_traj(data)
    assert host._trajectory is old and host._plan_stamp_ns == P1
    assert host._trajectory_error != ''
    assert host.logger.count('error', 'planned trajectory rejected: ') == 1
    assert host.logger.count('error', 'keeping the previous reference') == 1


def test_a_plan_whose_halves_do_not_match_is_refused_and_a_good_one_clears_the_error():
    host = PlanHost()
    host.receive(_plan(P1))
    old = host._trajectory
    joint, _ = _empty_plan(P2)
    _, shell = _plan(P2)
    host._on_joint_traj(joint)                  # 0 points against 2: not one plan
    host._on_shell_traj(shell)
    assert host._trajectory is old
    assert 'must have the same, non-zero number' in host._trajectory_error
    host.receive(_plan(P2 + 1))
    assert host._trajectory is not old and host._trajectory_error == ''


@pytest.mark.parametrize('spoil, what', [
    (lambda j, s: setattr(s.points[1].transforms[0].translation, 'x', math.nan), 'position'),
    (lambda j, s: setattr(s.points[0].transforms[0].rotation, 'w', math.inf), 'quaternion'),
    (lambda j, s: setattr(s.points[1].velocities[0].angular, 'y', math.nan), 'omega'),
    (lambda j, s: j.points[0].positions.__setitem__(1, math.nan), 'q'),
    (lambda j, s: j.points[1].effort.__setitem__(0, -math.inf), 'tau_ff')])
def test_a_plan_holding_nan_or_inf_is_refused_and_the_previous_plan_kept(spoil, what):
    host = PlanHost()
    host.receive(_plan(P1))
    old = host._trajectory
    joint, shell = _plan_msgs(P2, (0.0, 0.0), (0.3, 0.0))
    spoil(joint, shell)
    host.receive((serialize_message(joint), serialize_message(shell)))
    assert host._trajectory is old and host._plan_stamp_ns == P1
    assert host._trajectory_error == f'trajectory {what} holds NaN or Inf'


@pytest.mark.parametrize('external, mode', [(False, SupervisorMode.STOPPING),
                                            (False, SupervisorMode.STOPPED),
                                            (True, SupervisorMode.STOPPING)])
def test_a_plan_during_a_fault_stop_or_while_still_braking_is_refused(external, mode):
    host = PlanHost()
    brake = host._brake = object()
    host._external_stop, host._mode, host._mode_cause = external, mode, 'rate 40 Hz'
    host.receive(_plan(P1))
    assert host._trajectory is None and host._brake is brake and host.stop_ends == []
    assert host._trajectory_error == 'plan refused during the safe stop (rate 40 Hz)'
    assert host.logger.count('warning', 'plan refused during the safe stop') == 1
    assert host.modes == []


def test_a_plan_releases_a_requested_stop_once_the_robot_is_at_rest():
    host = PlanHost()
    host._brake = object()
    host._external_stop, host._mode = True, SupervisorMode.STOPPED
    host.receive(_plan(P1))
    assert host.stop_ends == ['a new plan released the stop']
    assert host.modes == ['nominal'], 'the generator learns the stop is over'
    assert host._trajectory is not None and host._plan_stamp_ns == P1
    assert host._trajectory_error == ''


# --- PlanInput: the check on a plan's first use ---------------------------------------------

def _adopted(host, plan):
    host.receive(plan)
    assert host._trajectory is not None and not host._trajectory_checked
    return host._trajectory


def test_the_first_use_of_no_plan_only_marks_it_checked():
    host = PlanHost()
    host._trajectory_checked = False
    host._check_trajectory(T0, _robot())
    assert host._trajectory_checked and host.modes == [] and host._trajectory_error == ''


def test_a_live_plan_where_the_robot_is_is_executed_on_its_own_timing():
    host = PlanHost()
    traj = _adopted(host, _plan(P1, (0.02, 0.0), duration=10.0))
    host._check_trajectory(P1 + NS, _robot())
    assert host._trajectory is traj and host._trajectory_start_ns == P1
    assert host._trajectory_checked and host.modes == [] and host._late_plans == 0


def test_a_plan_that_ended_before_its_first_use_is_refused_and_the_robot_held():
    host = PlanHost()
    host._hold = object()
    _adopted(host, _plan(P1, duration=0.5))
    host._check_trajectory(P1 + 800_000_000, _robot())
    why = 'it ended 0.3 s before its first use (a finished plan)'
    assert host._trajectory is None and host._hold is None
    assert host._trajectory_error == f'not executed: {why}'
    assert host.modes == [f'refused: plan {P1}: {why}']
    assert host.logger.count('warning', 'holding where the robot is') == 1


def test_a_plan_first_used_at_its_very_end_has_ended():
    host = PlanHost()
    _adopted(host, _plan(P1, duration=1.0))
    host._check_trajectory(P1 + NS, _robot())
    assert host._trajectory is None
    assert host.modes == [f'refused: plan {P1}: it ended 0 s before its first use '
                          '(a finished plan)']


def test_a_live_plan_far_from_the_robot_is_refused():
    host = PlanHost()
    _adopted(host, _plan(P1, (0.5, 0.0), duration=10.0))
    host._check_trajectory(P1 + 100_000_000, _robot())
    why = 'its reference is 0.5 m from the robot (> max_plan_offset_m 0.1 m)'
    assert host._trajectory is None and host._trajectory_error == f'not executed: {why}'
    assert host.modes == [f'refused: plan {P1}: {why}']


def test_the_offset_limit_is_the_max_plan_offset_m_parameter():
    host = PlanHost(max_plan_offset_m=1.0)
    traj = _adopted(host, _plan(P1, (0.5, 0.0), duration=10.0))
    host._check_trajectory(P1 + 100_000_000, _robot())
    assert host._trajectory is traj and host.modes == []


def test_a_plan_from_rest_first_used_late_with_the_robot_at_rest_at_its_start_is_retimed():
    host = PlanHost()
    traj = _adopted(host, _plan(P1, (0.0, 0.0), (0.5, 0.0), duration=1.0))
    now = P1 + 500_000_000                     # its reference is 0.25 m on: > 0.1 m
    assert np.hypot(*traj.sample(0.5).position) > 0.1
    host._check_trajectory(now, _robot())
    assert host._trajectory is traj and host._trajectory_error == ''
    assert host._trajectory_start_ns == now, 'executed from its start now'
    assert host._late_plans == 1
    assert host.modes == [f'retimed: plan {P1} started 500000000 ns late']


def test_the_plan_taken_last_delivered_again_runs_on_as_it_was_retimed():
    """A latched half read anew (discovery lost and found) must not put back the old start."""
    host = PlanHost()
    traj = _adopted(host, _plan(P1, (0.0, 0.0), (0.5, 0.0), duration=1.0))
    now = P1 + 500_000_000
    host._check_trajectory(now, _robot())
    assert host._trajectory_start_ns == now
    joint, shell = _plan(P1, (0.0, 0.0), (0.5, 0.0), duration=1.0)
    host._on_joint_traj(joint)
    host._on_shell_traj(shell)
    assert host._trajectory is traj and host._trajectory_start_ns == now, 'still retimed'
    assert host._trajectory_checked, 'not checked again'
    assert host.logger.count('info', 'new planned trajectory') == 1


def test_a_cancelled_plan_stays_cancelled_when_the_cancel_is_delivered_again():
    host = PlanHost()
    host.receive(_plan(P1))
    host._trajectory_error = 'not executed: an earlier refusal'
    host.receive(_empty_plan(P2))
    assert host._trajectory is None and host._plan_stamp_ns == P2
    assert host._trajectory_error == '', 'no plan, so no refused one either'
    host.receive(_empty_plan(P2))
    assert host.logger.count('info', 'empty planned trajectory') == 1
    host.receive(_plan(P1 + P2))                  # a new plan is taken as always
    assert host._trajectory is not None and host._plan_stamp_ns == P1 + P2


def test_a_plan_first_used_before_its_start_is_not_retimed():
    host = PlanHost()
    _adopted(host, _plan(P1, (0.0, 0.0), (0.5, 0.0), duration=1.0))
    host._check_trajectory(P1 - 10_000_000, _robot())
    assert host._trajectory_start_ns == P1 and host._late_plans == 0 and host.modes == []


@pytest.mark.parametrize('what, robot, start_omega', [
    ('the robot rolls', _robot(omega=(0.0, 0.2, 0.0)), (0, 0, 0)),
    ('the pendulum swings', _robot(q_dot=(0.1, 0.0)), (0, 0, 0)),
    ('the robot is 2 cm from the start', _robot(0.02, 0.0), (0, 0, 0)),
    ('the plan does not start at rest', _robot(), (0.0, 1.0, 0.0))])
def test_a_late_plan_is_not_retimed_unless_plan_and_robot_are_at_rest_at_its_start(
        what, robot, start_omega):
    host = PlanHost()
    traj = _adopted(host, _plan(P1, (0.0, 0.0), (0.5, 0.0), 1.0, start_omega))
    host._check_trajectory(P1 + 500_000_000, robot)
    assert host._trajectory is traj, f'{what}: near its start, so not refused'
    assert host._trajectory_start_ns == P1 and host._late_plans == 0, what
    assert host.modes == [], what


def test_a_late_plan_nearer_the_robot_at_its_reference_than_at_its_start_is_not_retimed():
    host = PlanHost()
    traj = _adopted(host, _plan(P1, (0.0, 0.0), (0.5, 0.0), duration=1.0))
    ref = traj.sample(0.5).position
    host._check_trajectory(P1 + 500_000_000, _robot(*ref))
    assert host._trajectory is traj and host._trajectory_start_ns == P1
    assert host.modes == []


def test_the_at_rest_test_uses_the_documented_thresholds():
    host = PlanHost()
    traj = _adopted(host, _plan(P1))
    start = traj.sample(0.0)
    assert host._at_rest_start(start, _robot(0.009, 0.0, omega=(0.0, 0.049, 0.0)))
    assert not host._at_rest_start(start, _robot(0.011, 0.0))
    assert not host._at_rest_start(start, _robot(omega=(0.051, 0.0, 0.0)))
    assert not host._at_rest_start(start, _robot(q_dot=(0.0, -0.051)))
