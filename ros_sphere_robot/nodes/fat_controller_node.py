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

Every state update (default ``trigger_on_state``: each ``joint_states`` message, once its
``odom`` of the same stamp is in, whichever of the two arrives second) samples the latest
planned trajectory on the node's clock (the trajectory's header stamp is its start time
``t = 0``), rebuilds the measured state, calls ``FatTrackingController.update`` once with the
interval of the state stamps and publishes the torques at once: the lowest state-to-command
latency, and on wall-clock time the same sampled-data loop as the in-process harness and as
lockstep (the plant applies each command over the step after the state it answers). With
``trigger_on_state: false`` a timer at ``rate_hz`` runs the update instead. Without a
trajectory the reference holds the robot at rest where it was when the state (re)appeared.

The 200 Hz messages are taken and sent as serialized CDR (raw subscriptions,
``adapters.wire``): message objects would cost more CPU than the control law itself. Only
joint_states has a callback; odom (published by the plant just before it) is taken from a
polled subscription when joint_states arrives (``nodes.polling``), waiting at most
``odom_wait_s`` for it (counted in the diagnostics as ``odom_waits`` / ``odom_misses``). A
source that sends odom after joint_states (three times in a row) makes the node give odom its
own callback: the update then runs at whichever of the two comes last. The state and plan
inputs are mixins of this node (``nodes.controller_inputs``: ``StateInput``, ``PlanInput``).

Supervision (``core.supervisor.LoopSupervisor``, parameters ``supervisor.*``): every update is
checked for timing faults (control rate below ``supervisor.min_rate_hz``, a stall, a stale
state, time running backwards) and tracking faults (position error, saturation, lean, pendulum
rate). A fault starts a **safe stop**: the plan is dropped and a planned brake
(``core.braking.plan_brake``, ``brake.*``) from the measured state is tracked without
adaptation until the robot is at rest with the pendulum hanging; the diagnostic is ERROR with
the cause, and ``control_mode`` says ``stopping: <cause>``, then ``stopped: <cause>``. When
the timing has been healthy again for ``supervisor.resume_after_s`` the controller holds where
the robot stopped and publishes ``resume``; the trajectory generator then plans the rest of
its path from there. The ``stop`` service (std_srvs/Trigger) brakes the same way and never
resumes by itself: the next planned trajectory releases it.

Stale work and discontinuities (docs/operation.md, "Goal lifecycle"): a planned trajectory is
checked on the first update that would use it (a restarted node reads the latched one before
its first state, and on simulated time before its clock): one that has already ended is
ignored, and one whose reference at that instant is more than ``max_plan_offset_m`` from the
measured position is refused; the robot is held where it is (WARN diagnostic). A plan from
rest first used after its start, with the robot still at rest at its start (it reached a
loaded controller late), is executed from its start at that first use
(``late_plans_retimed``) instead of chasing a reference that has moved on. Both are told
on ``control_mode``, as notices that change no mode: ``retimed: plan <stamp> started <ns>
ns late`` and ``refused: plan <stamp>: <why>`` (``<stamp>``: the plan's header stamp [ns]),
so the trajectory generator's schedule, and the end it reports, follow what runs. A state
discontinuity (a rebooted plant: clock or stamps back; a position jump; a frame change; the
supervisor's rules) drops the plan and brakes to a hold from the new state, reported as
``stopping: state discontinuity: <what>``; like a requested stop it never resumes by itself.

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
control_mode                std_msgs/String                             pub   MODE_QOS
diagnostics                 diagnostic_msgs/DiagnosticArray             pub   DIAGNOSTICS_QOS
stop                        std_srvs/Trigger                            srv   brake to rest
========================== =========================================== ===== ===============

Parameters: :class:`~ros_sphere_robot.params.fat_controller.FatControllerParams` (no prefix),
``controller.*`` (``core.controller.ControllerParams``: gains, FAT settings, torque limit and
the controller's own model ``controller.model.*``), ``supervisor.*``
(``core.supervisor.SupervisorParams``) and
``brake.*`` (``core.braking.BrakeLimits``); see ``docs/interfaces_plant_controller.md``.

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
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from ros_sphere_robot.adapters.plan_wire import JointTrajectoryArrays, ShellTrajectoryArrays
from ros_sphere_robot.adapters.qos import COMMAND_QOS, LATCHED_QOS, MODE_QOS, STATE_QOS
from ros_sphere_robot.adapters.state import EFFORT_LABEL, JOINT_NAMES
from ros_sphere_robot.adapters.wire import (decode_joint_state, decode_odometry, encode_effort,
                                            state_array)
from ros_sphere_robot.core.braking import BrakeLimits, BrakeReference, plan_brake
from ros_sphere_robot.core.controller import (ControllerDiagnostics, ControllerParams,
                                              FatTrackingController)
from ros_sphere_robot.core.errors import SphereRobotError
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.monitoring import (DurationWindow, RateMonitor, StalenessWatchdog,
                                              StatePairing, tracking_sample)
from ros_sphere_robot.core.reference import SampledTrajectory
from ros_sphere_robot.core.supervisor import (LoopSupervisor, stop_controller_params,
                                              SupervisorMode, SupervisorParams)
from ros_sphere_robot.nodes.controller_inputs import PlanInput, StateInput
from ros_sphere_robot.nodes.diagnostics import ERROR, NodeDiagnostics, OK, Status, WARN
from ros_sphere_robot.nodes.parameters import DataclassParameters, ReportedParameters
from ros_sphere_robot.nodes.polling import PolledReader
from ros_sphere_robot.nodes.realtime import NOT_REQUESTED
from ros_sphere_robot.nodes.runtime import report_fault, request_realtime, run_node
from ros_sphere_robot.params.fat_controller import FatControllerParams

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

__all__ = ['HoldReference', 'FatControllerNode', 'main']

_NS = 1_000_000_000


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


class FatControllerNode(StateInput, PlanInput, ReportedParameters, Node):
    """FAT adaptive backstepping tracking controller of the spherical robot (200 Hz)."""

    def __init__(self, **kwargs) -> None:
        super().__init__('fat_controller', **kwargs)
        self._init_reported_parameters()
        self._cfg = DataclassParameters(self, FatControllerParams, on_change=self._on_config)
        self._law = DataclassParameters(self, ControllerParams, prefix='controller.',
                                        on_change=self._on_law)
        self._sup_params = DataclassParameters(self, SupervisorParams, prefix='supervisor.',
                                               on_change=self._on_supervisor)
        self._brake_limits = DataclassParameters(self, BrakeLimits, prefix='brake.')
        self._done_declaring()
        cfg = self._cfg.value
        self._controller = self._make_controller(self._law.value)
        self._supervisor = LoopSupervisor(self._sup_params.value)
        self._period_s = 1.0 / cfg.rate_hz
        self._odom: bytes | None = None         # latest odom, serialized CDR
        self._odom_stamp_ns = 0
        self._joints: bytes | None = None       # latest joint_states, serialized CDR
        self._joints_stamp_ns = 0
        self._odom_dog = StalenessWatchdog(cfg.state_timeout_s)
        self._joints_dog = StalenessWatchdog(cfg.state_timeout_s)
        self._joint_traj: JointTrajectoryArrays | None = None
        self._shell_traj: ShellTrajectoryArrays | None = None
        self._trajectory: SampledTrajectory | None = None
        self._trajectory_start_ns = 0
        self._plan_stamp_ns = 0                # header stamp of the plan taken last
        self._trajectory_checked = True       # a new plan is checked on its first use
        self._late_plans = 0                  # plans from rest re-timed to their first use
        self._hold: HoldReference | None = None
        self._brake: BrakeReference | None = None
        self._brake_t0_ns = 0
        self._mode = SupervisorMode.NOMINAL
        self._mode_cause = ''
        self._external_stop = False
        self._stops = 0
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
        self._rejected = 0
        self._stale = True
        self._trajectory_error = ''
        self._pairing = StatePairing()         # trigger_on_state: odom + joint_states pairs

        self._cmd_pub = self.create_publisher(Float64MultiArray, 'effort_cmd', COMMAND_QOS)
        self._mode_pub = self.create_publisher(String, 'control_mode', MODE_QOS)
        # odom is taken when joint_states (published right after it) arrives, not dispatched:
        # one executor callback per state instead of two (nodes.polling).
        self._polled = PolledReader(self)
        self._odom_sub = self._polled.subscribe(Odometry, 'odom', STATE_QOS)
        self._odom_waits = 0                   # joint_states that arrived before their odom
        self._odom_misses = 0                  # ... whose odom did not come within the wait
        self._misses_in_row = 0
        self._clock_waiting = False            # use_sim_time, state in, no /clock yet
        self._retry_since = 0.0
        self._odom_callback = False            # odom has its own callback (_odom_late)
        self._odom_retry = self.create_timer(1e-3, self._on_odom_retry,
                                             clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._odom_retry.cancel()
        self._pending_joints: bytes | None = None   # a state that came before /clock
        self._to_supervise: tuple | None = None     # the update whose command just went out
        self._clock_retry = self.create_timer(1e-3, self._on_clock_retry,
                                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._clock_retry.cancel()
        self.create_subscription(JointState, 'joint_states', self._on_joint_states, STATE_QOS,
                                 raw=True)
        # Plans raw too: decoded straight into arrays (adapters.plan_wire) in ~30 ms instead of
        # rclpy's ~230 ms of message objects, a stall the supervisor would have to stop.
        self.create_subscription(JointTrajectory, 'planned_trajectory', self._on_joint_traj,
                                 LATCHED_QOS, raw=True)
        self.create_subscription(MultiDOFJointTrajectory, 'planned_shell_trajectory',
                                 self._on_shell_traj, LATCHED_QOS, raw=True)
        self.create_service(Trigger, 'stop', self._on_stop)
        if not cfg.trigger_on_state:
            self.create_timer(self._period_s, self._on_tick)
        else:
            # Event-triggered: no state, no tick. A slow timer still notices a stale state
            # (zero torque, ERROR diagnostic), as the periodic timer does.
            self.create_timer(cfg.state_timeout_s, self._on_watchdog)
        # A refused parameter (at start or at run time): one ERROR line, an ERROR diagnostic.
        self._diagnostics = NodeDiagnostics(self, 'controller',
                                            lambda: self.parameter_status(self._status()),
                                            rate_hz=cfg.diagnostics_rate_hz)
        self._publish_mode('nominal')
        self.get_logger().info(
            'fat_controller ready: '
            f'{"on every joint_states" if cfg.trigger_on_state else f"{cfg.rate_hz:g} Hz"}, '
            f'FAT {"on" if self._law.value.adaptive else "off"}')
        self._realtime = NOT_REQUESTED         # the executable asks (run_node)

    def request_realtime_scheduling(self) -> None:
        """Ask for ``realtime_priority`` when on the wall clock (the executable's ``main``)."""
        cfg = self._cfg.value
        self._realtime = request_realtime(
            self, cfg.realtime_priority,
            wall_clock=not self.get_parameter('use_sim_time').value)

    def destroy_node(self) -> None:
        """Destroy the node and the node of its polled subscriptions."""
        self._polled.destroy()
        super().destroy_node()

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
        if self._brake is not None:
            self.get_logger().info('controller parameters changed: used after the safe stop')
            return
        self._controller = self._make_controller(params)
        self.get_logger().info('controller parameters changed: FAT weights restart from zero')

    def _on_supervisor(self, params: SupervisorParams) -> None:
        if self._brake is None:
            self._supervisor = LoopSupervisor(params)

    # -- the stop service ------------------------------------------------------------
    def _on_stop(self, _request: Trigger.Request, response: Trigger.Response
                 ) -> Trigger.Response:
        self._supervisor.stop('stop requested (stop service)')
        self._external_stop = True
        response.success = True
        response.message = ('braking to rest' if self._odom is not None
                            else 'stop requested; no state yet')
        self.get_logger().warning('stop requested: braking to rest')
        return response

    # -- control -------------------------------------------------------------------------
    def _on_tick(self) -> None:
        start = time.perf_counter()
        if not self._cfg.value.trigger_on_state:
            self._take_odom(self.get_clock().now().nanoseconds)
        now_ns = self._tick_time_ns()
        self._rate.tick(now_ns)
        if self._t0_ns is None or now_ns < self._t0_ns:
            self._t0_ns = now_ns
        stale = self._odom_dog.is_stale(now_ns) or self._joints_dog.is_stale(now_ns)
        dt = (self._supervisor.interval(self._joints_stamp_ns)
              if self._cfg.value.trigger_on_state and not stale
              else self._hold_interval(now_ns))
        self._last_tick_ns = now_ns
        if stale != self._stale:
            self._stale = stale
            if stale:
                self._hold = None
                report_fault(self, f'state stale (no odom/joint_states within '
                                   f'{self._odom_dog.timeout_s:g} s): zero torque')
            else:
                self.get_logger().info('state received: controlling')
        tau = np.zeros(2)
        if not stale:
            tau = self._control(now_ns, dt)
        self._last_tau = tau
        self._cmd_pub.publish(encode_effort(tau, EFFORT_LABEL))
        if not stale:
            sent_ns = self.get_clock().now().nanoseconds
            self._state_age.add((sent_ns - self._joints_stamp_ns) / _NS)
            self._receipt_age.add((sent_ns - self._joints_ns) / _NS)
        self._supervise_update()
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
            ahead = self._joints_stamp_ns - now_ns
            if 0 < ahead <= 2 * self._period_s * _NS:
                return now_ns + ahead
        return now_ns

    def _hold_interval(self, now_ns: int) -> float:
        """
        Return the time [s] the torque of a timer tick is held: whole nominal periods.

        The measured tick period jitters by microseconds; rounding it to whole periods keeps the
        controller's discretised filters (recomputed when dt changes) cached, and still counts
        a missed tick as two periods. The first tick adapts nothing (dt = 0).
        """
        if self._last_tick_ns is None or now_ns <= self._last_tick_ns:
            return 0.0
        periods = max(1, round((now_ns - self._last_tick_ns) / _NS / self._period_s))
        return periods * self._period_s

    def _reference(self, now_ns: int, x: NDArray[np.float64], ahead_ns: int = 0):
        """
        Return the reference ``ahead_ns`` after the update at ``now_ns`` (the hold's midpoint).

        A plan is checked (and retimed) at ``now_ns`` itself: retimed at the reference instant,
        its start would absorb the look-ahead and the law would compare the state predicted
        to the hold's midpoint with the reference at its start (half a period of lag, which
        near the gimbal singularity, at gimbal rates of 100 rad/s, made the gimbal chatter).
        """
        at_ns = now_ns + ahead_ns
        if self._brake is not None:
            return self._brake.sample(max(0.0, (at_ns - self._brake_t0_ns) / _NS))
        if self._trajectory is not None and not self._trajectory_checked:
            self._check_trajectory(now_ns, x)
        if self._trajectory is not None:
            return self._trajectory.sample(max(0.0, (at_ns - self._trajectory_start_ns) / _NS))
        if self._hold is None:
            self._hold = HoldReference.at(SphereState.from_array(x))
        return self._hold

    def _control(self, now_ns: int, dt: float) -> NDArray[np.float64]:
        """
        Return the torque for the latest state, or zero (and report) on a core error.

        The reference is sampled relative to ``now``, when the torque starts to act, not to the
        stamp of the (older) state: in the wall-clock stack on loaded cores, sampling at the
        stamp overshot a 0.5 m move by 1-3 m where sampling at ``now`` settled on it (with
        ``lockstep`` both are the same instant, see :meth:`_tick_time_ns`); with
        ``controller.hold_midpoint`` at ``now + dt / 2``, the middle of the torque's hold.
        """
        try:
            odom = decode_odometry(self._odom)
            x = state_array(odom, decode_joint_state(self._joints), JOINT_NAMES)
            ahead_ns = round(self._controller.reference_time(0.0, dt) * _NS)
            tau, diag = self._controller.update((now_ns - self._t0_ns) / _NS, dt, x,
                                                self._reference(now_ns, x, ahead_ns))
            self._last_diag = diag
            # supervised right after the command is out (its decisions act from the next
            # update on): the supervision is not in the state->command latency
            self._to_supervise = (now_ns, x, diag, odom[1])
        except SphereRobotError as exc:
            self._errors += 1
            self._error = str(exc)
            self.get_logger().error(f'control step failed ({self._errors} so far): {exc}; '
                                    'zero torque', throttle_duration_sec=5.0)
            return np.zeros(2)
        self._error = ''
        return tau

    # -- supervision ---------------------------------------------------------------------
    def _supervise_update(self) -> None:
        """Supervise the update whose command was just published (if it computed one)."""
        pending, self._to_supervise = self._to_supervise, None
        if pending is None:
            return
        try:
            self._supervise(*pending)
        except SphereRobotError as exc:
            self._errors += 1
            self._error = str(exc)
            self.get_logger().error(f'supervision failed ({self._errors} so far): {exc}',
                                    throttle_duration_sec=5.0)

    def _supervise(self, now_ns: int, x: NDArray[np.float64],
                   diag: ControllerDiagnostics, frame_id: str) -> None:
        """Account the update with the supervisor; start, end or resume a safe stop."""
        radius = self._law.value.model.shell_radius
        d = self._supervisor.update(
            self._joints_stamp_ns, now_ns,
            tracking_sample(x, diag.position_error_norm, diag.saturated, radius), frame_id)
        if d.started_stop:
            self._start_stop(now_ns, x, d.cause, d.rate_hz)
            if d.discontinuity:
                # The plan is void for good (the generator ends its goal): only the next plan
                # releases the hold, as after a requested stop.
                self._external_stop = True
        elif d.mode is not self._mode:
            if d.mode is SupervisorMode.STOPPED:
                self.get_logger().warning(f'safe stop complete, holding at rest ({d.cause})')
                self._publish_mode(f'stopped: {d.cause}')
            elif d.mode is SupervisorMode.DEGRADED:
                self.get_logger().warning(f'control timing degraded: {d.cause}',
                                          throttle_duration_sec=5.0)
        self._mode, self._mode_cause = d.mode, d.cause if d.cause else self._mode_cause
        if d.may_resume:
            self._end_stop('timing healthy again')
            self._publish_mode('resume')

    def _start_stop(self, now_ns: int, x: NDArray[np.float64], cause: str,
                    rate_hz: float) -> None:
        self._stops += 1
        self._brake = plan_brake(x, self._law.value.model, self._brake_limits.value)
        self._brake_t0_ns = now_ns
        self._trajectory = None
        self._hold = None
        self._controller = self._make_controller(
            stop_controller_params(self._law.value, rate_hz if rate_hz > 0.0 else 1.0))
        self.get_logger().error(f'safe stop: {cause}; braking to rest '
                                f'({self._brake.stop_distance:.3f} m, '
                                f'{self._brake.duration:.2f} s planned)')
        self._publish_mode(f'stopping: {cause}')

    def _end_stop(self, why: str) -> None:
        """Leave a safe stop: hold where the robot is, the normal control law again."""
        self._supervisor.reset()
        self._external_stop = False
        self._brake = None
        self._hold = None
        self._mode = SupervisorMode.NOMINAL
        self._controller = self._make_controller(self._law.value)
        self.get_logger().info(f'safe stop ended ({why}): holding at rest, controlling')

    def _publish_mode(self, text: str) -> None:
        self._mode_pub.publish(String(data=text))

    def _status(self) -> Status:
        values: dict[str, object] = {
            **self._rate.stats().as_values('control_'),
            **self._state_age.values('state_to_command'),
            **self._receipt_age.values('receipt_to_command'),
            **self._compute.values('compute'),
            'trigger': 'joint_states' if self._cfg.value.trigger_on_state else 'timer',
            'reference': ('brake' if self._brake is not None
                          else 'trajectory' if self._trajectory is not None
                          else 'hold' if self._hold is not None else 'none'),
            'mode': self._mode.name.lower(),
            'safe_stops': self._stops,
            'late_plans_retimed': self._late_plans,
            'torque_nm': f'{self._last_tau[0]:.6g}, {self._last_tau[1]:.6g}',
            'control_errors': self._errors,
            'rejected_messages': self._rejected,
            'odom_waits': self._odom_waits,
            'odom_misses': self._odom_misses,
            'realtime_priority': self._realtime.priority,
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
        if self._mode is SupervisorMode.STOPPING:
            return Status(ERROR, f'safe stop: {self._mode_cause}; braking to rest', values)
        if self._mode is SupervisorMode.STOPPED:
            return Status(ERROR, f'safe stop: {self._mode_cause}; at rest, holding', values)
        if self._trajectory_error:
            return Status(WARN, f'planned trajectory rejected: {self._trajectory_error}',
                          values)
        if self._mode is SupervisorMode.DEGRADED:
            return Status(WARN, f'control timing degraded: {self._mode_cause}', values)
        if self._trajectory is None:
            return Status(OK, 'holding at rest (no planned trajectory)', values)
        return Status(OK, 'tracking the planned trajectory', values)


def main(argv: list[str] | None = None) -> int:
    """Run the ``fat_controller`` executable."""
    return run_node(FatControllerNode, argv)


if __name__ == '__main__':
    raise SystemExit(main())
