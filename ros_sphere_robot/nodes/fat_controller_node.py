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
``fat_controller``: the FAT adaptive tracking controller (``core.controller``) as a node.

A timer at ``rate_hz`` (200 Hz by default) samples the latest planned trajectory on the node's
clock (the trajectory's header stamp is its start time ``t = 0``), rebuilds the measured state
from the latest ``odom`` and ``joint_states``, calls ``FatTrackingController.update`` once and
publishes the torques. Without a trajectory the reference holds the robot at rest where it was
when the state (re)appeared. With ``trigger_on_state`` the update runs on every
``joint_states`` message instead (the plant's rate; lowest state-to-command latency), once its
``odom`` of the same stamp is in (whichever of the two arrives second triggers it).

Topics (relative names: one namespace per robot)
------------------------------------------------
========================== =========================================== ===== ===============
topic                       type                                        dir   QoS
========================== =========================================== ===== ===============
odom                        nav_msgs/Odometry                           sub   STATE_QOS
joint_states                sensor_msgs/JointState                      sub   STATE_QOS
planned_trajectory          trajectory_msgs/JointTrajectory             sub   LATCHED_QOS
planned_shell_trajectory    trajectory_msgs/MultiDOFJointTrajectory     sub   LATCHED_QOS
effort_cmd                  std_msgs/Float64MultiArray [tau1, tau2]     pub   COMMAND_QOS
diagnostics                 diagnostic_msgs/DiagnosticArray             pub   DIAGNOSTICS_QOS
========================== =========================================== ===== ===============

Parameters: :class:`FatControllerParams` (no prefix) and ``controller.*``
(``core.controller.ControllerParams``: gains, FAT settings, torque limit and the controller's
own model ``controller.model.*``); see ``docs/interfaces_plant_controller.md``.

Safety: no state within ``state_timeout_s`` (odom or joint_states missing) -> zero torque and
an ERROR diagnostic; an error from the core (bad state, bad reference) -> zero torque, one
throttled log line, an ERROR diagnostic; the node keeps running.
"""

from __future__ import annotations

from dataclasses import dataclass
import time

from nav_msgs.msg import Odometry
import numpy as np
from numpy.typing import NDArray
from rclpy.node import Node

from ros_sphere_robot.adapters.paths import stamp_to_ns
from ros_sphere_robot.adapters.state import effort_to_msg, state_from_messages
from ros_sphere_robot.adapters.trajectory import messages_to_trajectory
from ros_sphere_robot.core.controller import (ControllerDiagnostics, ControllerParams,
                                              FatTrackingController)
from ros_sphere_robot.core.errors import SphereRobotError
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.reference import SampledTrajectory
from ros_sphere_robot.nodes.common import (COMMAND_QOS, DurationWindow, ERROR, LATCHED_QOS,
                                           NodeDiagnostics, OK, RateMonitor, run_node,
                                           StalenessWatchdog, STATE_QOS, StatePairing, Status,
                                           WARN)
from ros_sphere_robot.nodes.parameters import DataclassParameters

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

__all__ = ['FatControllerParams', 'HoldReference', 'FatControllerNode', 'main']

_NS = 1_000_000_000


@dataclass(frozen=True)
class FatControllerParams:
    """Rates and watchdog of the controller node (the control law is ``controller.*``)."""

    rate_hz: float = param(200.0, unit='Hz', low=1.0, high=2000.0, read_only=True,
                           description='Control rate: effort_cmd is published from a timer at '
                                       'this rate.')
    state_timeout_s: float = param(0.05, unit='s', low=1e-3, high=60.0,
                                   description='odom or joint_states older than this -> zero '
                                               'torque and an ERROR diagnostic.')
    trigger_on_state: bool = param(False, unit='-', read_only=True,
                                   description='Compute on every joint_states message (with '
                                               'its odom) instead of the timer (latency-'
                                               'optimal, plant rate).')
    diagnostics_rate_hz: float = param(1.0, unit='Hz', low=0.1, high=50.0, read_only=True,
                                       description='Rate of the diagnostics topic.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class HoldReference:
    """
    Reference that holds the robot at rest: a fixed pose, pendulum hanging, no motion.

    Attributes follow ``core.controller.ReferenceLike`` (position (2,) [m], quaternion (4,),
    omega, omega_dot (3,), q, q_dot, q_ddot (2,)).
    """

    position: NDArray[np.float64]
    quaternion: NDArray[np.float64]
    omega: NDArray[np.float64]
    omega_dot: NDArray[np.float64]
    q: NDArray[np.float64]
    q_dot: NDArray[np.float64]
    q_ddot: NDArray[np.float64]

    @classmethod
    def at(cls, state: SphereState) -> HoldReference:
        """Hold at the position and orientation of ``state`` (pendulum hanging)."""
        rest = SphereState.at_rest(float(state.position[0]), float(state.position[1]),
                                   state.quaternion)
        return cls(position=rest.position, quaternion=rest.quaternion, omega=np.zeros(3),
                   omega_dot=np.zeros(3), q=rest.q, q_dot=np.zeros(2), q_ddot=np.zeros(2))


class FatControllerNode(Node):
    """FAT adaptive backstepping tracking controller of the spherical robot (200 Hz)."""

    def __init__(self, **kwargs) -> None:
        super().__init__('fat_controller', **kwargs)
        self._cfg = DataclassParameters(self, FatControllerParams, on_change=self._on_config)
        self._law = DataclassParameters(self, ControllerParams, prefix='controller.',
                                        on_change=self._on_law)
        cfg = self._cfg.value
        self._controller = self._make_controller(self._law.value)
        self._period_s = 1.0 / cfg.rate_hz
        self._odom: Odometry | None = None
        self._joints: JointState | None = None
        self._odom_dog = StalenessWatchdog(cfg.state_timeout_s)
        self._joints_dog = StalenessWatchdog(cfg.state_timeout_s)
        self._joint_traj: JointTrajectory | None = None
        self._shell_traj: MultiDOFJointTrajectory | None = None
        self._trajectory: SampledTrajectory | None = None
        self._trajectory_start_ns = 0
        self._hold: HoldReference | None = None
        self._t0_ns: int | None = None       # node-clock time of the controller's t = 0
        self._last_tick_ns: int | None = None
        self._rate = RateMonitor(cfg.rate_hz)
        self._state_age = DurationWindow()     # command publication - state stamp
        self._receipt_age = DurationWindow()   # command publication - state arrival
        self._joints_ns = 0                    # node-clock arrival of the latest joint_states
        self._compute = DurationWindow()
        self._last_diag: ControllerDiagnostics | None = None
        self._last_tau = np.zeros(2)
        self._error = ''
        self._errors = 0
        self._stale = True
        self._trajectory_error = ''
        self._pairing = StatePairing()         # trigger_on_state: odom + joint_states pairs
        self._last_state_ns: int | None = None  # trigger_on_state: stamp of the last answered

        self._cmd_pub = self.create_publisher(Float64MultiArray, 'effort_cmd', COMMAND_QOS)
        self.create_subscription(Odometry, 'odom', self._on_odom, STATE_QOS)
        self.create_subscription(JointState, 'joint_states', self._on_joint_states, STATE_QOS)
        self.create_subscription(JointTrajectory, 'planned_trajectory', self._on_joint_traj,
                                 LATCHED_QOS)
        self.create_subscription(MultiDOFJointTrajectory, 'planned_shell_trajectory',
                                 self._on_shell_traj, LATCHED_QOS)
        if not cfg.trigger_on_state:
            self.create_timer(self._period_s, self._on_tick)
        else:
            # Event-triggered: no state, no tick. A slow timer still notices a stale state
            # (zero torque, ERROR diagnostic), as the periodic timer does.
            self.create_timer(cfg.state_timeout_s, self._on_watchdog)
        self._diagnostics = NodeDiagnostics(self, 'controller', self._status,
                                            rate_hz=cfg.diagnostics_rate_hz)
        self.get_logger().info(
            f'fat_controller: {"on every joint_states" if cfg.trigger_on_state else cfg.rate_hz}'
            f'{"" if cfg.trigger_on_state else " Hz"}, '
            f'FAT {"on" if self._law.value.adaptive else "off"}')

    # -- parameters ------------------------------------------------------------------
    def _on_config(self, cfg: FatControllerParams) -> None:
        self._odom_dog.timeout_s = cfg.state_timeout_s
        self._joints_dog.timeout_s = cfg.state_timeout_s

    @staticmethod
    def _make_controller(params: ControllerParams) -> FatTrackingController:
        controller = FatTrackingController(params)
        # One update at rest (dt = 0: no adaptation) loads the compiled kernels now rather
        # than stalling the first control tick.
        rest = SphereState.at_rest()
        controller.update(0.0, 0.0, rest.to_array(), HoldReference.at(rest))
        controller.reset()
        return controller

    def _on_law(self, params: ControllerParams) -> None:
        self._controller = self._make_controller(params)
        self.get_logger().info('controller parameters changed: FAT weights restart from zero')

    # -- inputs ----------------------------------------------------------------------
    def _on_odom(self, msg: Odometry) -> None:
        self._odom = msg
        self._odom_dog.feed(self.get_clock().now().nanoseconds)
        if self._cfg.value.trigger_on_state and self._pairing.odom(
                stamp_to_ns(msg.header.stamp)):
            self._on_tick()

    def _on_joint_states(self, msg: JointState) -> None:
        self._joints = msg
        self._joints_ns = self.get_clock().now().nanoseconds
        self._joints_dog.feed(self._joints_ns)
        if self._cfg.value.trigger_on_state and self._pairing.joints(
                stamp_to_ns(msg.header.stamp)):
            self._on_tick()

    def _on_watchdog(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        if self._odom_dog.is_stale(now_ns) or self._joints_dog.is_stale(now_ns):
            self._on_tick()

    def _on_joint_traj(self, msg: JointTrajectory) -> None:
        self._joint_traj = msg
        self._rebuild_trajectory()

    def _on_shell_traj(self, msg: MultiDOFJointTrajectory) -> None:
        self._shell_traj = msg
        self._rebuild_trajectory()

    def _rebuild_trajectory(self) -> None:
        """Adopt the planned trajectory once both halves of the same plan have arrived."""
        j, s = self._joint_traj, self._shell_traj
        if j is None or s is None or j.header.stamp != s.header.stamp:
            return
        if not j.points and not s.points:
            self._trajectory = None        # an empty plan cancels: hold where the robot is
            self._hold = None
            self.get_logger().info('empty planned trajectory: holding at rest')
            return
        try:
            self._trajectory, self._trajectory_start_ns = messages_to_trajectory(j, s)
        except SphereRobotError as exc:
            self._trajectory_error = str(exc)
            self.get_logger().error(f'planned trajectory rejected: {exc}; keeping the previous '
                                    'reference')
            return
        self._trajectory_error = ''
        self.get_logger().info(f'new planned trajectory: {len(j.points)} points, '
                               f'{self._trajectory.duration:.3g} s')

    # -- control -------------------------------------------------------------------------
    def _on_tick(self) -> None:
        start = time.perf_counter()
        now_ns = self._tick_time_ns()
        self._rate.tick(now_ns)
        if self._t0_ns is None or now_ns < self._t0_ns:
            self._t0_ns = now_ns
        stale = self._odom_dog.is_stale(now_ns) or self._joints_dog.is_stale(now_ns)
        dt = self._state_interval() if self._cfg.value.trigger_on_state and not stale \
            else self._hold_interval(now_ns)
        self._last_tick_ns = now_ns
        if stale != self._stale:
            self._stale = stale
            if stale:
                self._hold = None
                self.get_logger().error(f'state stale (no odom/joint_states within '
                                        f'{self._odom_dog.timeout_s:g} s): zero torque')
            else:
                self.get_logger().info('state received: controlling')
        tau = np.zeros(2)
        if not stale:
            tau = self._control(now_ns, dt)
        self._last_tau = tau
        self._cmd_pub.publish(effort_to_msg(tau))
        if not stale:
            sent_ns = self.get_clock().now().nanoseconds
            self._state_age.add((sent_ns - stamp_to_ns(self._joints.header.stamp)) / _NS)
            self._receipt_age.add((sent_ns - self._joints_ns) / _NS)
        self._compute.add(time.perf_counter() - start)

    def _tick_time_ns(self) -> int:
        """
        Return the time of this update on the node clock [ns].

        The node clock, except in state-triggered mode when the state's stamp is ahead of it
        by at most two periods: the torque cannot act before the state it answers was
        measured, and on simulated time ``/clock`` may reach us after the state it stamps (a
        lagging clock would make the update see a period of 0 or 10 ms instead of 5 ms, and
        sample the reference one step late).
        """
        now_ns = self.get_clock().now().nanoseconds
        if self._cfg.value.trigger_on_state and self._joints is not None:
            ahead = stamp_to_ns(self._joints.header.stamp) - now_ns
            if 0 < ahead <= 2 * self._period_s * _NS:
                return now_ns + ahead
        return now_ns

    def _state_interval(self) -> float:
        """
        Return the hold time [s] of a state-triggered update: from the last answered state.

        The torque holds until the next state, so the interval is that of the state stamps
        (exact on the plant's clock, whatever its rate), not of ``rate_hz``. The first update
        adapts nothing (dt = 0).
        """
        stamp = stamp_to_ns(self._joints.header.stamp)
        last, self._last_state_ns = self._last_state_ns, stamp
        return (stamp - last) / _NS if last is not None and stamp > last else 0.0

    def _hold_interval(self, now_ns: int) -> float:
        """
        Return the time [s] the torque of this tick is held: whole nominal periods.

        The measured tick period jitters by microseconds; rounding it to whole periods keeps the
        controller's discretised filters (recomputed when dt changes) cached, and still counts
        a missed tick as two periods. The first tick adapts nothing (dt = 0).
        """
        if self._last_tick_ns is None or now_ns <= self._last_tick_ns:
            return 0.0
        periods = max(1, round((now_ns - self._last_tick_ns) / _NS / self._period_s))
        return periods * self._period_s

    def _control(self, now_ns: int, dt: float) -> NDArray[np.float64]:
        """
        Return the torque for the latest state, or zero (and report) on a core error.

        The reference is sampled at ``now``, when the torque starts to act, not at the stamp of
        the (older) state: in the wall-clock stack on loaded cores, sampling at the stamp
        overshot a 0.5 m move by 1-3 m where sampling at ``now`` settled on it (with
        ``lockstep`` both are the same instant, see :meth:`_tick_time_ns`).
        """
        try:
            state = state_from_messages(self._odom, self._joints)
            if self._trajectory is not None:
                reference = self._trajectory.sample(
                    max(0.0, (now_ns - self._trajectory_start_ns) / _NS))
            else:
                if self._hold is None:
                    self._hold = HoldReference.at(state)
                reference = self._hold
            tau, self._last_diag = self._controller.update(
                (now_ns - self._t0_ns) / _NS, dt, state.to_array(), reference)
        except SphereRobotError as exc:
            self._errors += 1
            self._error = str(exc)
            self.get_logger().error(f'control step failed ({self._errors} so far): {exc}; '
                                    'zero torque', throttle_duration_sec=5.0)
            return np.zeros(2)
        self._error = ''
        return tau

    def _status(self) -> Status:
        values: dict[str, object] = {
            **self._rate.stats().as_values('control_'),
            **self._state_age.values('state_to_command'),
            **self._receipt_age.values('receipt_to_command'),
            **self._compute.values('compute'),
            'trigger': 'joint_states' if self._cfg.value.trigger_on_state else 'timer',
            'reference': ('trajectory' if self._trajectory is not None
                          else 'hold' if self._hold is not None else 'none'),
            'torque_nm': f'{self._last_tau[0]:.6g}, {self._last_tau[1]:.6g}',
            'control_errors': self._errors,
        }
        d = self._last_diag
        if d is not None:
            values.update({'position_error_m': d.position_error_norm,
                           'orientation_error_rad': d.orientation_error,
                           'fat_weight_norm': d.weight_norm,
                           'saturated': d.saturated})
        if self._stale:
            return Status(ERROR, f'state stale (> {self._odom_dog.timeout_s:g} s without odom '
                                 'and joint_states): zero torque', values)
        if self._error:
            return Status(ERROR, f'control step failed: {self._error}; zero torque', values)
        if self._trajectory_error:
            return Status(WARN, f'planned trajectory rejected: {self._trajectory_error}',
                          values)
        if self._trajectory is None:
            return Status(OK, 'holding at rest (no planned trajectory)', values)
        return Status(OK, 'tracking the planned trajectory', values)


def main(argv: list[str] | None = None) -> int:
    """Run the ``fat_controller`` executable."""
    return run_node(FatControllerNode, argv)


if __name__ == '__main__':
    raise SystemExit(main())
