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
``plant_sim``: the simulated ball-pendulum robot (``core.simulation.SpherePlant``) as a node.

Every tick of a timer at ``publish_rate_hz`` integrates the clock time elapsed since the last
tick in fixed ``integration_step_s`` RK4 steps (1 kHz by default) with the last torque command
held (zero-order hold), then publishes the measured state. The simulated time is an integer
number of steps from the first tick, so the integration rate is exact and the run is
deterministic for a given command sequence; the state is stamped with its own simulated time.

With ``publish_clock`` the plant *is* the clock: a steady (wall) timer advances the simulated
time by one publication period per tick (scaled by ``real_time_factor``; on a starved machine
the simulation slows down rather than skipping) and publishes it on ``/clock`` right after
the state of that instant; the other nodes then run with ``use_sim_time:=true``. With
``lockstep`` the next step waits (up to ``lockstep_timeout_s`` of wall time) until an
``effort_cmd`` has arrived after the last published state: the closed loop is then the exact
sampled-data loop of the in-process harness, whatever the load of the machine. An expired wait
counts as ``lockstep_timeouts`` once commands have come (a step the loop lost); before the
first command (no controller yet, or one still discovering the plant) as
``lockstep_start_waits``: a step at rest with zero torque, no loop broken.

Commands: without ``publish_clock`` each tick takes the newest queued ``effort_cmd`` from a
polled subscription (``nodes.polling``: no executor callback per command) and holds it over
the step; with ``publish_clock`` a callback takes each command as it arrives (lockstep waits
for it). Either way the command of a tick is the newest that arrived before it.

Topics (relative names: one namespace per robot)
------------------------------------------------
============== ================================ ===== =================================
topic           type                             dir   notes
============== ================================ ===== =================================
effort_cmd      std_msgs/Float64MultiArray       sub   [tau1, tau2] N m, COMMAND_QOS
odom            nav_msgs/Odometry                pub   publish_rate_hz, STATE_QOS
joint_states    sensor_msgs/JointState           pub   publish_rate_hz, STATE_QOS
markers         visualization_msgs/MarkerArray   pub   markers_rate_hz, MARKERS_QOS
diagnostics     diagnostic_msgs/DiagnosticArray  pub   diagnostics_rate_hz
/clock          rosgraph_msgs/Clock              pub   only with publish_clock
reset           std_srvs/Trigger                 srv   back to the initial state
============== ================================ ===== =================================

Parameters (``params.plant_sim``): :class:`~ros_sphere_robot.params.plant_sim.PlantSimParams`
(no prefix), ``robot.*`` (``SphereParams``), ``initial.*``
(:class:`~ros_sphere_robot.params.plant_sim.InitialState`), ``perturbation.*``
(``Perturbations``), ``actuator.*``
(``ActuatorParams``: the motors' torque-speed line and rate governor, applied every integration
step), ``drive_stop.*`` (``core.drive_stop.DriveStopParams``); see
``docs/interfaces_plant_controller.md``. A malformed command (wrong length, NaN/Inf) is
rejected with a throttled log line and the last good command is kept. A refused parameter
(at start or at run time) is one ERROR line and an ERROR diagnostic.

Controller lost (docs/operation.md, "Faults"): a command older than ``command_timeout_s``
(of simulated time with ``publish_clock``, of the node clock otherwise) means the command
stream is lost. The plant, standing in for the motor drivers, then runs their safe stop
(``core.drive_stop.DriveSafeStop``, like SS1 of IEC 61800-5-2): a planned brake from the
measured state to rest with the pendulum hanging, then a hold at rest (or torque off,
``drive_stop.hold_at_rest``), reported as ERROR ``controller lost: drive safe stop: ...``
with one log line per transition. The first fresh command takes the motors back at once,
mid-brake too (the answering controller saw the gap and brakes itself; a restarted one holds
where the robot is). With ``drive_stop.enabled``
false the torque is zero (the robot coasts), a WARN. In lockstep a lost controller would stall
the simulated time (one step per ``lockstep_timeout_s``): once commands had come and one
lockstep wait timed out, the plant stops waiting and simulates on at ``real_time_factor``
until a command arrives, so the stop runs; the simulated-time watchdog never fires while
lockstep waits for an answering controller, however loaded the machine. The effort in
``joint_states`` and ``applied_torque_nm`` in the diagnostics are the torque the motors
applied (after the actuator's limits); ``actuator_limited`` says whether they limited the
command in the last tick, ``actuator_limited_ticks`` in how many ticks so far.
"""

from __future__ import annotations

import time

from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from ros_sphere_robot.adapters.marker_wire import MarkersEncoder
from ros_sphere_robot.adapters.paths import ns_to_stamp
from ros_sphere_robot.adapters.qos import CLOCK_QOS, COMMAND_QOS, MARKERS_QOS, STATE_QOS
from ros_sphere_robot.adapters.state import JOINT_NAMES, pose_covariance, twist_covariance
from ros_sphere_robot.adapters.wire import decode_effort, JointStateEncoder, OdometryEncoder
from ros_sphere_robot.core.actuator import ActuatorParams
from ros_sphere_robot.core.drive_stop import DriveSafeStop, DriveStopParams, DriveStopPhase
from ros_sphere_robot.core.errors import InvalidInputError, SimulationError, SphereRobotError
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.monitoring import DurationWindow, RateMonitor, StalenessWatchdog
from ros_sphere_robot.core.perturbations import Perturbations
from ros_sphere_robot.core.simulation import SpherePlant
from ros_sphere_robot.nodes.diagnostics import ERROR, NodeDiagnostics, OK, Status, WARN
from ros_sphere_robot.nodes.parameters import DataclassParameters, ReportedParameters
from ros_sphere_robot.nodes.polling import PolledReader
from ros_sphere_robot.nodes.realtime import NOT_REQUESTED
from ros_sphere_robot.nodes.runtime import report_fault, request_realtime, run_node
from ros_sphere_robot.params.plant_sim import InitialState, PlantSimParams

from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

__all__ = ['PlantSimNode', 'main']

_NS = 1_000_000_000


class PlantSimNode(ReportedParameters, Node):
    """Simulated pendulum-driven spherical robot: integrates at 1 kHz, publishes its state."""

    def __init__(self, **kwargs) -> None:
        super().__init__('plant_sim', **kwargs)
        self._init_reported_parameters()
        self._cfg = DataclassParameters(self, PlantSimParams, on_change=self._on_config)
        self._robot = DataclassParameters(self, SphereParams, prefix='robot.',
                                          on_change=self._on_model)
        self._initial = DataclassParameters(self, InitialState, prefix='initial.')
        self._perturb = DataclassParameters(self, Perturbations, prefix='perturbation.',
                                            on_change=self._on_model)
        self._actuator = DataclassParameters(self, ActuatorParams, prefix='actuator.',
                                             on_change=self._on_model)
        self._drive_params = DataclassParameters(self, DriveStopParams, prefix='drive_stop.',
                                                 on_change=self._on_model)
        self._done_declaring()
        cfg = self._cfg.value
        self._step_ns = int(round(cfg.integration_step_s * _NS))
        self._period_ns = int(round(_NS / cfg.publish_rate_hz))
        self._plant = self._make_plant(self._initial.value.to_state())
        self._measured = self._plant.state    # the last published (measured) state
        self._drive = self._make_drive_stop()
        self._drive_rebuild = False           # parameters changed during a stop
        self._drive_phase = DriveStopPhase.OFF
        self._free_run = False                # lockstep suspended: the controller is lost
        self._t_ns: int | None = None        # node-clock time of the plant state
        self._t0_ns = 0                       # node-clock time of the core's t = 0
        self._command = np.zeros(2)           # last good effort_cmd [N m]
        self._applied = np.zeros(2)           # torque the motors applied last [N m]
        self._limited = False                 # the actuator limited the command last tick
        self._limited_ticks = 0
        self._watchdog = StalenessWatchdog(cfg.command_timeout_s)
        self._rate = RateMonitor(cfg.publish_rate_hz)
        self._compute = DurationWindow()
        self._rejected = 0
        self._rejected_reported = 0
        self._last_rejection = ''
        self._skipped_ns = 0
        self._clock_jumps = 0
        self._failure = ''

        self._odom_pub = self.create_publisher(Odometry, 'odom', STATE_QOS)
        self._joints_pub = self.create_publisher(JointState, 'joint_states', STATE_QOS)
        self._clock_pub = (self.create_publisher(ClockMsg, '/clock', CLOCK_QOS)
                           if cfg.publish_clock else None)
        self._markers_pub = self.create_publisher(MarkerArray, 'markers', MARKERS_QOS)
        # On wall clock the tick takes the newest effort_cmd (nodes.polling): one executor
        # callback fewer per period. Lockstep steps when the command arrives: a callback.
        self._polled = None if cfg.publish_clock else PolledReader(self)
        self._effort_sub = None
        if self._polled is None:
            self.create_subscription(Float64MultiArray, 'effort_cmd', self._on_effort_cmd,
                                     COMMAND_QOS, raw=True)
        else:
            self._effort_sub = self._polled.subscribe(Float64MultiArray, 'effort_cmd',
                                                      COMMAND_QOS)
        self._joints_encoder = JointStateEncoder(JOINT_NAMES)
        self._odom_encoder: OdometryEncoder | None = None
        self._odom_encoder_key: tuple | None = None
        self._markers_encoder: MarkersEncoder | None = None
        self._markers_robot: SphereParams | None = None
        self.create_service(Trigger, 'reset', self._on_reset)
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._sent_wall_ns: int | None = None  # lockstep: wall time of the last publication
        self._replied = False                  # lockstep: an effort_cmd arrived since then
        self._lockstep_timeouts = 0            # waits that expired once commands had come
        self._lockstep_start_waits = 0         # ... and before any controller answered
        if cfg.publish_clock:
            self._t_ns = 0
            self.create_timer(1.0 / (cfg.publish_rate_hz * cfg.real_time_factor),
                              self._on_clock_tick, clock=self._wall)
        else:
            self.create_timer(1.0 / cfg.publish_rate_hz, self._on_tick)
        if cfg.markers_rate_hz > 0.0:
            self.create_timer(1.0 / cfg.markers_rate_hz, self._on_markers)
        self._diagnostics = NodeDiagnostics(self, 'plant', self._status,
                                            rate_hz=cfg.diagnostics_rate_hz)
        self.get_logger().info(
            f'plant_sim ready: {cfg.publish_rate_hz:g} Hz publication, '
            f'{1.0 / cfg.integration_step_s:g} Hz RK4 integration'
            + (', publishing /clock' if cfg.publish_clock else ''))
        self._realtime = NOT_REQUESTED         # the executable asks (run_node)

    def request_realtime_scheduling(self) -> None:
        """Ask for ``realtime_priority`` when on the wall clock (the executable's ``main``)."""
        cfg = self._cfg.value
        self._realtime = request_realtime(
            self, cfg.realtime_priority,
            wall_clock=not (cfg.publish_clock or self.get_parameter('use_sim_time').value))

    def destroy_node(self) -> None:
        """Destroy the node and the node of its polled subscription."""
        if self._polled is not None:
            self._polled.destroy()
        super().destroy_node()

    # -- construction and parameter changes --------------------------------------------
    def _make_plant(self, state: SphereState | np.ndarray, t: float = 0.0) -> SpherePlant:
        cfg = self._cfg.value
        plant = SpherePlant(self._robot.value, self._perturb.value, dt=cfg.integration_step_s,
                            method=cfg.method, seed=cfg.seed, actuator=self._actuator.value)
        plant.step(0.0, cfg.integration_step_s, np.zeros(2))  # load the compiled kernel now,
        plant.reset(state, t=t)                                # not in the first tick
        return plant

    def _make_drive_stop(self) -> DriveSafeStop:
        return DriveSafeStop(self._robot.value, self._drive_params.value)

    def _on_config(self, cfg: PlantSimParams) -> None:
        self._watchdog.timeout_s = cfg.command_timeout_s

    def _on_model(self, _value: object) -> None:
        # A changed robot, perturbation or actuator continues from the current state; the
        # drive stop takes a new model or limits when it is not braking.
        self._plant = self._make_plant(self._plant.state, self._plant.time)
        if self._drive.active:
            self._drive_rebuild = True
        else:
            self._drive = self._make_drive_stop()

    def _command_clock_ns(self) -> int:
        """Return the time the command watchdog runs on [ns]: simulated with publish_clock."""
        if self._clock_pub is not None:
            return self._t_ns
        return self.get_clock().now().nanoseconds

    # -- callbacks -------------------------------------------------------------------
    def _on_effort_cmd(self, data: bytes) -> None:
        try:
            self._command = decode_effort(data)
        except InvalidInputError as exc:
            self._rejected += 1
            self._last_rejection = str(exc)
            self.get_logger().warning(f'rejected effort_cmd ({self._rejected} so far): {exc}; '
                                      'keeping the last good command',
                                      throttle_duration_sec=5.0)
            return
        self._watchdog.feed(self._command_clock_ns())
        self._replied = True
        if self._free_run:
            self._free_run = False
            self.get_logger().info('effort_cmd back: lockstep again')

    def _on_tick(self) -> None:
        start = time.perf_counter()
        if self._effort_sub is not None:
            got = PolledReader.take_newest(self._effort_sub)
            if got is not None:
                self._on_effort_cmd(got.data)
        now_ns = self.get_clock().now().nanoseconds
        self._rate.tick(now_ns)
        if self._t_ns is None or now_ns < self._t_ns:
            if self._t_ns is not None:
                self._clock_jumps += 1
                self.get_logger().warning('clock jumped backwards: re-anchoring the simulation '
                                          'time (state kept)')
            self._t_ns = now_ns
            self._t0_ns = now_ns - int(round(self._plant.time * _NS))
        elif not self._advance(now_ns):
            return
        self._publish_state()
        self._compute.add(time.perf_counter() - start)

    def _on_clock_tick(self) -> None:
        start = time.perf_counter()
        wall_ns = self._wall.now().nanoseconds
        cfg = self._cfg.value
        if (cfg.lockstep and self._sent_wall_ns is not None and not self._replied
                and not self._free_run):
            if wall_ns - self._sent_wall_ns < cfg.lockstep_timeout_s * _NS:
                return                                   # wait for the controller
            if not self._watchdog.ever_fed():
                # No controller yet (it is starting, or discovery is slow): a step at rest
                # with zero torque; no loop is broken, so it is not a lockstep timeout.
                self._lockstep_start_waits += 1
            else:
                self._lockstep_timeouts += 1
                # Commands had come: the controller is lost. Waiting would run the drive
                # stop at one step per timeout; simulate on until a command arrives.
                self._free_run = True
                self.get_logger().warning(
                    f'lockstep: no effort_cmd for {cfg.lockstep_timeout_s:g} s of wall time: '
                    'simulating on without waiting until commands return')
        self._rate.tick(wall_ns)
        self._advance(self._t_ns + self._period_ns)
        # State first, then the clock: a controller whose timer the new time triggers then
        # already holds the state of that instant (sample and compute at the same t, as the
        # in-process harness does), instead of the one a period older.
        self._publish_state()
        self._clock_pub.publish(ClockMsg(clock=ns_to_stamp(self._t_ns)))
        self._sent_wall_ns, self._replied = wall_ns, False
        self._compute.add(time.perf_counter() - start)

    def _advance(self, target_ns: int) -> bool:
        """
        Integrate whole steps from the plant time up to ``target_ns`` with the held torque.

        Returns whether the plant time advanced (a tick less than one step after the last
        one has nothing new to publish). After a simulation failure the time still advances
        with the state frozen, so the stamps stay current.
        """
        steps = (target_ns - self._t_ns) // self._step_ns
        limit = max(1, int(self._cfg.value.max_catch_up_s * _NS) // self._step_ns)
        if steps > limit:
            self._skipped_ns += (steps - limit) * self._step_ns
            self._t_ns += (steps - limit) * self._step_ns
            steps = limit
        if steps <= 0:
            return False
        if self._failure:
            self._t_ns += steps * self._step_ns
            return True
        stale, changed = self._watchdog.check(self._command_clock_ns())
        # The controller's command is held over the whole span (it cannot change faster than
        # it arrives); the drive's own stop is a fast loop in the drive: after a stall of the
        # process (up to max_catch_up_s) it brakes in publication periods from the state it
        # reaches, never with one torque held for the whole catch-up (which diverged).
        # A span longer than a period is a stall being caught up: it is integrated in
        # periods, and the drive's command watchdog is checked at each of them, as the drive
        # would have seen it during the stall (a command older than command_timeout_s at that
        # moment engages the drive stop mid-span instead of being held for all of it).
        period_steps = max(1, self._period_ns // self._step_ns)
        catching_up = steps > period_steps
        chunk = period_steps if (catching_up or self._drive.active
                                 or (stale and self._watchdog.ever_fed())) else steps
        done = 0
        while done < steps and not self._failure:
            n = min(chunk, steps - done)
            dt = n * self._step_ns / _NS
            if catching_up and done > 0 and not stale:
                stale = self._watchdog.stale_at(self._t_ns)
                changed = changed or stale
            command = self._motor_command(stale, changed, dt)
            changed = False
            try:
                self._plant.step((self._t_ns - self._t0_ns) / _NS, dt, command)
                self._applied = self._plant.applied_torque
                self._limited = self._plant.limited_substeps > 0
                self._limited_ticks += int(self._limited)
            except SimulationError as exc:
                self._failure = str(exc)
                self.get_logger().error(f'simulation stopped: {exc}; call the reset service')
            self._t_ns += n * self._step_ns
            done += n
            if chunk < steps and done < steps:
                self._measured = self._plant.state   # the drive measures as it brakes
        self._t_ns += (steps - done) * self._step_ns
        return True

    def _motor_command(self, stale: bool, changed: bool, dt: float) -> np.ndarray:
        """
        Return the torque of this tick: the controller's command, or the drive's safe stop.

        The stop starts when the stream of a controller that had sent commands goes stale,
        brakes from the last published (measured) state, and gives the motors back at the
        first fresh command once the robot is at rest.
        """
        drive = self._drive
        lost = stale and self._watchdog.ever_fed()
        timeout = self._watchdog.timeout_s
        if drive.active and not stale:
            # A controller that answers again has its own supervisor (it saw the gap: a stall
            # stop, braking from the measured state): it gets the motors back at once. Keeping
            # them until the drive's rest left the robot stuck in a drive brake the controller
            # fought (run_stack --wall-clock under load, 2026-12-17).
            self._end_drive_stop()
            return self._command
        elif lost and not drive.active:
            if not self._drive_params.value.enabled:
                if changed:
                    self.get_logger().warning(f'no effort_cmd for {timeout:g} s: applying '
                                              'zero torque (drive_stop.enabled is false)')
                return np.zeros(2)
            try:
                brake = drive.start(self._plant.time, self._measured)
            except SphereRobotError as exc:
                if changed:
                    report_fault(self, f'controller lost: no effort_cmd for {timeout:g} s; '
                                       f'drive safe stop impossible ({exc}): zero torque')
                return np.zeros(2)
            self._drive_phase = drive.phase
            report_fault(
                self, f'controller lost: no effort_cmd for {timeout:g} s: drive safe stop, '
                      f'braking to rest from {drive.last_speed_mps:.3g} m/s '
                      f'({brake.stop_distance:.3f} m, {brake.duration:.2f} s planned)')
        if not drive.active:
            return np.zeros(2) if stale else self._command
        try:
            tau = drive.update(self._plant.time, dt, self._measured)
        except SphereRobotError as exc:
            self.get_logger().error(f'drive safe stop failed: {exc}; zero torque',
                                    throttle_duration_sec=5.0)
            return np.zeros(2)
        if drive.phase is not self._drive_phase:
            self._drive_phase = drive.phase
            self.get_logger().warning(f'drive safe stop complete: at rest, '
                                      f'{self._drive_hold_text()}')
        return tau

    def _drive_hold_text(self) -> str:
        return ('torque off' if self._drive.phase is DriveStopPhase.TORQUE_OFF
                else 'holding')

    def _end_drive_stop(self) -> None:
        self._drive.release()
        self._drive_phase = DriveStopPhase.OFF
        if self._drive_rebuild:
            self._drive, self._drive_rebuild = self._make_drive_stop(), False
        self.get_logger().info('effort_cmd back: drive safe stop ended, the controller has '
                               'the motors')

    def _encoder(self) -> OdometryEncoder:
        """Return the odom encoder of the current radius and noise (rebuilt on a change)."""
        radius, noise = self._robot.value.shell_radius, self._perturb.value.noise
        key = (radius, noise)
        if self._odom_encoder is None or key != self._odom_encoder_key:
            cfg = self._cfg.value
            self._odom_encoder = OdometryEncoder(radius, cfg.frame_id, cfg.child_frame_id,
                                                 pose_covariance(noise))
            self._odom_encoder_key = key
        return self._odom_encoder

    def _publish_state(self) -> None:
        # Serialized CDR straight from the state array (adapters.wire): the message objects
        # of adapters.state cost more CPU than the 5 RK4 steps of a tick.
        x = self._plant.measure()
        self._measured = x
        noise = self._perturb.value.noise
        cov = (twist_covariance(noise, x[2:6], self._robot.value.shell_radius)
               if noise is not None and noise.omega > 0.0 else None)
        self._odom_pub.publish(self._encoder().encode(x, self._t_ns, cov))
        self._joints_pub.publish(self._joints_encoder.encode(x[9:11], x[11:13], self._applied,
                                                             self._t_ns))

    def _on_markers(self) -> None:
        if self._t_ns is None:
            return
        # Serialized into a fixed template (adapters.marker_wire): 23 us instead of 1.6 ms
        # for the message objects and rclpy's serialization.
        robot = self._robot.value
        if self._markers_encoder is None or self._markers_robot is not robot:
            self._markers_encoder = MarkersEncoder(robot, self._cfg.value.frame_id)
            self._markers_robot = robot
        x = self._plant.state
        self._markers_pub.publish(self._markers_encoder.encode(x[0:2], x[2:6], x[9:11],
                                                               self._t_ns))

    def _on_reset(self, _request: Trigger.Request,
                  response: Trigger.Response) -> Trigger.Response:
        self._plant = self._make_plant(self._initial.value.to_state())
        if self._t_ns is not None:
            self._t0_ns = self._t_ns
        self._failure = ''
        self._command = np.zeros(2)
        self._measured = self._plant.state
        if self._drive.active:
            self._end_drive_stop()
        response.success = True
        response.message = 'plant reset to the initial state'
        self.get_logger().info(response.message)
        return response

    def _status(self) -> Status:
        return self.parameter_status(self._plant_status())

    def _plant_status(self) -> Status:
        now_ns = self._command_clock_ns()
        age = self._watchdog.age_s(now_ns)
        ticks = self._rate.stats()
        values = {
            'sim_time_s': self._plant.time,
            'integration_rate_hz': 1.0 / self._cfg.value.integration_step_s,
            **ticks.as_values('tick_'),
            **self._compute.values('tick_compute'),
            'command_age_s': age if age is not None else float('nan'),
            'commands_received': self._watchdog.count,
            'commands_rejected': self._rejected,
            'applied_torque_nm': f'{self._applied[0]:.6g}, {self._applied[1]:.6g}',
            'actuator_limited': self._limited,
            'actuator_limited_ticks': self._limited_ticks,
            'skipped_time_s': self._skipped_ns / _NS,
            'clock_jumps': self._clock_jumps,
            'drive_stop': self._drive.phase.value,
            'drive_stops': self._drive.stops,
            'realtime_priority': self._realtime.priority,
        }
        if self._clock_pub is not None:
            values['real_time_factor_achieved'] = ticks.rate_hz / self._cfg.value.publish_rate_hz
            values['lockstep_timeouts'] = self._lockstep_timeouts
            values['lockstep_start_waits'] = self._lockstep_start_waits
            values['lockstep_suspended'] = self._free_run
        rejected_now = self._rejected > self._rejected_reported
        self._rejected_reported = self._rejected
        if self._failure:
            return Status(ERROR, f'simulation stopped: {self._failure}', values)
        drive = self._drive
        if drive.active:
            what = (f'at rest, {self._drive_hold_text()}' if drive.at_rest
                    else 'braking to rest')
            return Status(ERROR, f'controller lost: drive safe stop: {what} (no effort_cmd for '
                                 f'{self._watchdog.timeout_s:g} s)', values)
        if not self._watchdog.ever_fed():
            return Status(OK, 'simulating; no effort_cmd received yet (zero torque)', values)
        if self._watchdog.is_stale(now_ns):
            return Status(WARN, f'effort_cmd stale (> {self._watchdog.timeout_s:g} s): '
                                'zero torque', values)
        if rejected_now:
            return Status(WARN, f'rejected effort_cmd: {self._last_rejection}', values)
        return Status(OK, 'simulating', values)


def main(argv: list[str] | None = None) -> int:
    """Run the ``plant_sim`` executable."""
    return run_node(PlantSimNode, argv)


if __name__ == '__main__':
    raise SystemExit(main())
