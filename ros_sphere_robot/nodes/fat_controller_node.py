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
own callback: the update then runs at whichever of the two comes last.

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

Parameters: :class:`FatControllerParams` (no prefix), ``controller.*``
(``core.controller.ControllerParams``: gains, FAT settings, torque limit and the controller's
own model ``controller.model.*``), ``supervisor.*`` (``core.supervisor.SupervisorParams``) and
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

from ros_sphere_robot.adapters.plan_wire import (decode_joint_trajectory,
                                                 decode_shell_trajectory, JointTrajectoryArrays,
                                                 ShellTrajectoryArrays)
from ros_sphere_robot.adapters.state import EFFORT_LABEL, JOINT_NAMES
from ros_sphere_robot.adapters.trajectory import arrays_to_trajectory
from ros_sphere_robot.adapters.wire import (decode_joint_state, decode_odometry,
                                            decode_stamp_ns, encode_effort, state_array)
from ros_sphere_robot.core.braking import BrakeLimits, BrakeReference, plan_brake
from ros_sphere_robot.core.controller import (ControllerDiagnostics, ControllerParams,
                                              FatTrackingController)
from ros_sphere_robot.core.errors import SphereRobotError
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.reference import ReferenceSample, SampledTrajectory
from ros_sphere_robot.core.supervisor import (LoopSupervisor, stop_controller_params,
                                              SupervisorMode, SupervisorParams,
                                              tracking_sample)
from ros_sphere_robot.nodes.common import (COMMAND_QOS, DurationWindow, ERROR, LATCHED_QOS,
                                           MODE_QOS, NodeDiagnostics, OK, RateMonitor,
                                           report_fault, request_realtime, run_node,
                                           StalenessWatchdog, STATE_QOS, StatePairing, Status,
                                           WARN)
from ros_sphere_robot.nodes.parameters import DataclassParameters, ReportedParameters
from ros_sphere_robot.nodes.polling import PolledReader
from ros_sphere_robot.nodes.realtime import NOT_REQUESTED, realtime_priority_param

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

__all__ = ['FatControllerParams', 'HoldReference', 'FatControllerNode', 'main']

_NS = 1_000_000_000
_ODOM_POLL_S = 1e-4      # poll interval while a joint_states waits for its odom [s]
_ODOM_MISSES_TO_SWITCH = 3  # joint_states in a row before their odom: odom gets a callback
_REST_RAD_S = 0.05        # shell and gimbal rates below this: at rest (a late plan re-timed)
_RETIME_M = 0.01          # ... and this near the late plan's start [m]


@dataclass(frozen=True)
class FatControllerParams:
    """Rates and watchdog of the controller node (the control law is ``controller.*``)."""

    rate_hz: float = param(200.0, unit='Hz', low=1.0, high=2000.0, read_only=True,
                           description='Control rate of the timer mode (trigger_on_state '
                                       'false); with trigger_on_state the plant rate.')
    state_timeout_s: float = param(0.05, unit='s', low=1e-3, high=60.0,
                                   description='odom or joint_states older than this -> zero '
                                               'torque and an ERROR diagnostic.')
    trigger_on_state: bool = param(True, unit='-', read_only=True,
                                   description='Compute on every joint_states message (with '
                                               'its odom), dt from the stamps (default: '
                                               'lowest latency, the plant rate); false: on a '
                                               'timer at rate_hz.')
    diagnostics_rate_hz: float = param(1.0, unit='Hz', low=0.1, high=50.0, read_only=True,
                                       description='Rate of the diagnostics topic.')
    odom_wait_s: float = param(0.002, unit='s', low=0.0, high=0.02,
                               description='With trigger_on_state, how long a joint_states '
                                           'that came before its odom waits for it (then '
                                           'the next state answers; 3 in a row: odom gets '
                                           'its own callback).')
    max_plan_offset_m: float = param(0.1, unit='m', low=1e-3, high=100.0,
                                     description='A planned trajectory whose reference, when '
                                                 'first used, is farther than this from the '
                                                 'robot is refused (hold where it is).')
    realtime_priority: int = realtime_priority_param()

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


class FatControllerNode(ReportedParameters, Node):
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
        self._plan_stamp_ns = 0                # header stamp of the plan adopted last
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

    # -- inputs ----------------------------------------------------------------------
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

    def _on_stop(self, _request: Trigger.Request, response: Trigger.Response
                 ) -> Trigger.Response:
        self._supervisor.stop('stop requested (stop service)')
        self._external_stop = True
        response.success = True
        response.message = ('braking to rest' if self._odom is not None
                            else 'stop requested; no state yet')
        self.get_logger().warning('stop requested: braking to rest')
        return response

    def _rebuild_trajectory(self) -> None:
        """Adopt the planned trajectory once both halves of the same plan have arrived."""
        j, s = self._joint_traj, self._shell_traj
        if j is None or s is None or j.stamp_ns != s.stamp_ns:
            return
        if not j.t.size and not s.t.size:
            self._trajectory = None        # an empty plan cancels: hold where the robot is
            self._hold = None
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

    def _reference(self, now_ns: int, x: NDArray[np.float64]):
        if self._brake is not None:
            return self._brake.sample(max(0.0, (now_ns - self._brake_t0_ns) / _NS))
        if self._trajectory is not None and not self._trajectory_checked:
            self._check_trajectory(now_ns, x)
        if self._trajectory is not None:
            return self._trajectory.sample(max(0.0, (now_ns - self._trajectory_start_ns) / _NS))
        if self._hold is None:
            self._hold = HoldReference.at(SphereState.from_array(x))
        return self._hold

    def _control(self, now_ns: int, dt: float) -> NDArray[np.float64]:
        """
        Return the torque for the latest state, or zero (and report) on a core error.

        The reference is sampled at ``now``, when the torque starts to act, not at the stamp of
        the (older) state: in the wall-clock stack on loaded cores, sampling at the stamp
        overshot a 0.5 m move by 1-3 m where sampling at ``now`` settled on it (with
        ``lockstep`` both are the same instant, see :meth:`_tick_time_ns`).
        """
        try:
            odom = decode_odometry(self._odom)
            x = state_array(odom, decode_joint_state(self._joints), JOINT_NAMES)
            ahead_ns = round(self._controller.reference_time(0.0, dt) * _NS)
            tau, diag = self._controller.update((now_ns - self._t0_ns) / _NS, dt, x,
                                                self._reference(now_ns + ahead_ns, x))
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
