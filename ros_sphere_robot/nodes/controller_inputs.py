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
The inputs of the fat_controller node: the robot's state and the planned trajectories.

Two mixins of ``nodes.fat_controller_node.FatControllerNode`` (they use its attributes and
its control step, ``_on_tick``):

* :class:`StateInput` takes ``joint_states`` (a raw subscription with a callback) and
  ``odom`` (polled when the joint_states arrives, ``nodes.polling``; a source that sends odom
  last gets an odom callback instead), pairs the two halves of one state
  (``core.monitoring.StatePairing``), feeds the staleness watchdogs, waits for ``/clock`` on
  simulated time and runs the control step once per state (``trigger_on_state``).
* :class:`PlanInput` decodes ``planned_trajectory`` and ``planned_shell_trajectory`` (raw,
  ``adapters.plan_wire``), adopts a plan once both halves of it are in, and checks it on its
  first use: one that has ended, or whose reference is far from the robot, is refused; a plan
  from rest that reaches the controller late is executed from its start (re-timed).
"""

from __future__ import annotations

import time

from nav_msgs.msg import Odometry
import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.adapters.plan_wire import decode_joint_trajectory, decode_shell_trajectory
from ros_sphere_robot.adapters.qos import STATE_QOS
from ros_sphere_robot.adapters.trajectory import arrays_to_trajectory
from ros_sphere_robot.adapters.wire import decode_stamp_ns
from ros_sphere_robot.core.errors import SphereRobotError
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.reference import ReferenceSample
from ros_sphere_robot.core.supervisor import SupervisorMode
from ros_sphere_robot.nodes.polling import PolledReader

__all__ = ['StateInput', 'PlanInput']

_NS = 1_000_000_000
_ODOM_POLL_S = 1e-4      # poll interval while a joint_states waits for its odom [s]
_ODOM_MISSES_TO_SWITCH = 3  # joint_states in a row before their odom: odom gets a callback
_REST_RAD_S = 0.05        # shell and gimbal rates below this: at rest (a late plan re-timed)
_RETIME_M = 0.01          # ... and this near the late plan's start [m]


class StateInput:
    """Mixin of ``FatControllerNode``: take odom and joint_states, run the control step."""

    def _reject(self, topic: str, exc: Exception) -> None:
        self._rejected += 1
        self.get_logger().error(f'malformed {topic} ignored ({self._rejected} so far): {exc}',
                                throttle_duration_sec=5.0)

    def _take_odom(self, now_ns: int, upto_ns: int | None = None) -> bool:
        """
        Take queued odom, oldest first; return whether one completed a waiting joint_states.

        With ``upto_ns`` (the stamp of the joint_states in hand) the taking stops at the
        first odom at least that new: later ones stay queued for the joint_states they
        belong to, so after a backlog each update still pairs a state's two halves (and the
        supervisor compares positions over the interval of the stamps it is given). Without
        it every queued odom is taken (the newest is kept).
        """
        if self._odom_sub is None:
            return False                       # odom has its own callback (see _odom_late)
        completed = False
        while (got := PolledReader.take(self._odom_sub)) is not None:
            completed = self._accept_odom(got.data, now_ns) or completed
            if upto_ns is not None and self._odom_stamp_ns >= upto_ns:
                break
        return completed

    def _accept_odom(self, data: bytes, now_ns: int) -> bool:
        try:
            stamp = decode_stamp_ns(data)
        except SphereRobotError as exc:
            self._reject('odom', exc)
            return False
        self._odom = data
        self._odom_stamp_ns = stamp
        self._odom_dog.feed(now_ns)
        return self._pairing.odom(stamp)

    def _on_odom(self, data: bytes) -> None:
        if self._accept_odom(data, self.get_clock().now().nanoseconds) \
                and self._cfg.value.trigger_on_state:
            self._on_tick()

    def _odom_late(self) -> None:
        """
        Give odom its own callback: a source that publishes it after joint_states.

        After ``_ODOM_MISSES_TO_SWITCH`` joint_states in a row whose odom did not come within
        ``odom_wait_s``, every update would wait for the retry timer; with a callback the
        update runs at whichever of the two arrives last (``StatePairing``), at one callback
        more per state. The polled subscription stays until the state waiting now is
        answered (its odom may be queued there already), then goes.
        """
        self._odom_callback = True
        self.create_subscription(Odometry, 'odom', self._on_odom, STATE_QOS, raw=True)
        self.get_logger().warning(
            f'odom came after joint_states {self._misses_in_row} times in a row: odom now has '
            'its own callback (one more callback per state)')

    def _retire_polled_odom(self) -> None:
        self._odom_retry.cancel()
        if self._odom_callback and self._odom_sub is not None:
            self._polled.node.destroy_subscription(self._odom_sub)
            self._odom_sub = None

    def _on_joint_states(self, data: bytes) -> None:
        try:
            stamp = decode_stamp_ns(data)
        except SphereRobotError as exc:
            self._reject('joint_states', exc)
            return
        now_ns = self.get_clock().now().nanoseconds
        if now_ns == 0:
            # use_sim_time and no /clock yet (a restart in a simulated run): no time base to
            # control on. The state is answered as soon as the clock runs (a lockstep plant
            # sends its /clock after the state and waits for this answer), not at time 0,
            # which would be a 'stall' when the clock starts.
            if not self._clock_waiting:
                self._clock_waiting = True
                self.get_logger().info('state received, waiting for /clock')
            self._pending_joints = data
            self._clock_retry.reset()
            return
        self._clock_waiting = False
        self._joints = data
        self._joints_stamp_ns = stamp
        self._joints_ns = now_ns
        self._joints_dog.feed(self._joints_ns)
        self._take_odom(self._joints_ns, upto_ns=stamp)
        if not self._cfg.value.trigger_on_state:
            return
        if self._pairing.joints(stamp):
            self._misses_in_row = 0
            self._on_tick()
        elif not self._odom_callback:
            if self._wait_for_odom():
                self._misses_in_row = 0
                self._on_tick()
                return
            self._misses_in_row += 1
            if self._misses_in_row >= _ODOM_MISSES_TO_SWITCH:
                self._odom_late()
            # keep looking (a lockstep plant sends no next state before this one's answer)
            self._retry_since = time.perf_counter()
            self._odom_retry.reset()

    def _on_clock_retry(self) -> None:
        """Steady 1 ms retry while a state waits for /clock; answer it once the clock runs."""
        if self.get_clock().now().nanoseconds == 0:
            return
        self._clock_retry.cancel()
        data, self._pending_joints = self._pending_joints, None
        if data is not None:
            self._on_joint_states(data)

    def _on_odom_retry(self) -> None:
        """Steady 1 ms retry while a joint_states waits for a late odom; answer when it comes."""
        if not self._pairing.waiting:
            self._retire_polled_odom()         # answered (e.g. by the odom callback)
        elif self._take_odom(self.get_clock().now().nanoseconds, upto_ns=self._joints_stamp_ns):
            self._retire_polled_odom()
            self._on_tick()
        elif time.perf_counter() - self._retry_since > self._cfg.value.state_timeout_s:
            self._retire_polled_odom()         # gone: the staleness watchdog takes over

    def _wait_for_odom(self) -> bool:
        """
        Wait a little for the odom of the joint_states just in; return whether it came.

        The plant publishes odom first, so it is nearly always queued already; when it is not
        (two writers, two deliveries), it follows within microseconds. After
        ``odom_wait_s`` (counted) a 1 ms steady timer keeps looking and answers when it
        comes (a lockstep plant sends no next state before the answer); a lasting absence is
        the watchdog's (zero torque), a source that always sends odom last gets an odom
        callback (:meth:`_odom_late`).
        """
        self._odom_waits += 1
        deadline = time.perf_counter() + self._cfg.value.odom_wait_s
        while True:
            if self._take_odom(self.get_clock().now().nanoseconds, upto_ns=self._joints_stamp_ns):
                return True
            if time.perf_counter() >= deadline:
                self._odom_misses += 1
                return False
            time.sleep(_ODOM_POLL_S)

    def _on_watchdog(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        if self._take_odom(now_ns) or self._odom_dog.is_stale(now_ns) \
                or self._joints_dog.is_stale(now_ns):
            self._on_tick()


class PlanInput:
    """Mixin of ``FatControllerNode``: adopt planned trajectories, check them on first use."""

    def _on_joint_traj(self, data: bytes) -> None:
        try:
            self._joint_traj = decode_joint_trajectory(data)
        except SphereRobotError as exc:
            self._refuse_plan(exc)
            return
        self._rebuild_trajectory()

    def _on_shell_traj(self, data: bytes) -> None:
        try:
            self._shell_traj = decode_shell_trajectory(data)
        except SphereRobotError as exc:
            self._refuse_plan(exc)
            return
        self._rebuild_trajectory()

    def _refuse_plan(self, exc: Exception) -> None:
        self._trajectory_error = str(exc)
        self.get_logger().error(f'planned trajectory rejected: {exc}; keeping the previous '
                                'reference')

    def _rebuild_trajectory(self) -> None:
        """Adopt the planned trajectory once both halves of the same plan have arrived."""
        j, s = self._joint_traj, self._shell_traj
        if j is None or s is None or j.stamp_ns != s.stamp_ns:
            return
        if j.stamp_ns == self._plan_stamp_ns:
            # The plan taken last, delivered again (a latched half read anew after discovery
            # was lost and found): it runs on as it is, retimed, checked or refused; taking it
            # anew would put back its original start and check it again.
            return
        if not j.t.size and not s.t.size:
            self._trajectory = None        # an empty plan cancels: hold where the robot is
            self._hold = None
            self._plan_stamp_ns = j.stamp_ns
            self._trajectory_error = ''    # no plan, so no refused one either
            self.get_logger().info('empty planned trajectory: holding at rest')
            return
        try:
            trajectory, start_ns = arrays_to_trajectory(j, s)
        except SphereRobotError as exc:
            self._refuse_plan(exc)
            return
        self._trajectory_error = ''
        if self._brake is not None:
            # A stop asked for by the service ends with the next plan once the robot is at
            # rest; a fault's stop only when the timing is healthy again (then the generator
            # replans, after 'resume').
            if not (self._external_stop and self._mode is SupervisorMode.STOPPED):
                self._trajectory_error = (f'plan refused during the safe stop '
                                          f'({self._mode_cause})')
                self.get_logger().warning(f'{self._trajectory_error}: holding')
                return
            self._end_stop('a new plan released the stop')
            # out of the stop for the generator too: it reports the goal's end and handles
            # the next stop only once it knows ('stopped: ...' was the last it heard)
            self._publish_mode('nominal')
        self._trajectory, self._trajectory_start_ns = trajectory, start_ns
        self._plan_stamp_ns = j.stamp_ns
        self._trajectory_checked = False
        self.get_logger().info(f'new planned trajectory: {j.t.size} points, '
                               f'{self._trajectory.duration:.3g} s')

    def _check_trajectory(self, now_ns: int, x: NDArray[np.float64]) -> None:
        """
        Refuse stale work on a plan's first use: ended already, or not where the robot is.

        A plan the generator publishes starts at the robot's rest state (or splices onto the
        running plan the robot tracks), so its reference is near the robot when it arrives;
        a latched plan read by a restarted controller may have ended long ago, or belong to
        a plant that has rebooted elsewhere since. Executing either would move the robot
        without a goal.
        """
        self._trajectory_checked = True
        traj = self._trajectory
        if traj is None:
            return
        t = (now_ns - self._trajectory_start_ns) / _NS
        why = ''
        if t >= traj.duration:
            why = f'it ended {t - traj.duration:.3g} s before its first use (a finished plan)'
        else:
            # Near where it starts or near where it is now: a fresh plan that reaches a loaded
            # controller late has moved on from the robot at rest at its start (seen: 0.18 m
            # after 0.5 s), and is its own plan, not stale work.
            ref = traj.sample(max(0.0, t))
            start = traj.sample(0.0)
            d_ref = float(np.hypot(ref.position[0] - x[0], ref.position[1] - x[1]))
            d_start = float(np.hypot(start.position[0] - x[0], start.position[1] - x[1]))
            limit = self._cfg.value.max_plan_offset_m
            if min(d_ref, d_start) > limit:
                why = (f'its reference is {min(d_ref, d_start):.3g} m from the robot (> '
                       f'max_plan_offset_m {limit:g} m)')
            elif t > 0.0 and d_start < d_ref and self._at_rest_start(start, x):
                # A plan from rest that reached us after its start (a loaded machine, a
                # large message): its reference has moved on from the robot still at rest
                # at its start (0.15 m error seen, a safe stop). It is executed from its
                # start now: a rest-to-rest plan is exact at any start time.
                self._trajectory_start_ns = now_ns
                self._late_plans += 1
                self.get_logger().info(f'planned trajectory first used {t:.3g} s after its '
                                       'start with the robot at rest at its start: executed '
                                       'from its start now')
                # the generator's schedule (its goal's end, its replans) follows the plan
                self._publish_mode(f'retimed: plan {self._plan_stamp_ns} started '
                                   f'{int(round(t * _NS))} ns late')
        if why:
            self._trajectory = None
            self._hold = None
            self._trajectory_error = f'not executed: {why}'
            self.get_logger().warning(f'planned trajectory {self._trajectory_error}; '
                                      'holding where the robot is')
            self._publish_mode(f'refused: plan {self._plan_stamp_ns}: {why}')

    def _at_rest_start(self, start: ReferenceSample, x: NDArray[np.float64]) -> bool:
        """Whether the plan starts at rest and the robot is at rest at that start."""
        state = SphereState.from_array(x)
        rates = (start.omega, start.q_dot, state.omega, state.q_dot)
        return (max(float(np.abs(r).max()) for r in rates) <= _REST_RAD_S
                and float(np.hypot(*(start.position - state.position))) <= _RETIME_M)
