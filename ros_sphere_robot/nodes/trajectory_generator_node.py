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
trajectory_generator: contact paths -> full 3-D references (geometric-phase swings).

Subscribed (relative names, one namespace per robot)
    ``contact_path`` (nav_msgs/Path, latched): pose 0 is where the path starts, the robot
    rolls through poses 1..M-1 and stops at each (``mode: polyline``), or rolls a smoothed
    curve through them without stopping (``mode: continuous``, ``continuous.*``).
    ``odom`` (nav_msgs/Odometry) and ``joint_states`` (sensor_msgs/JointState), ``STATE_QOS``:
    the robot's current state, subscribed only while a plan waits for it
    (``nodes.state_request.StateRequest``: no 200 Hz traffic through this node between
    plans).
    ``control_mode`` (std_msgs/String, latched, from fat_controller): ``stopping: <cause>``
    drops the running plan (an empty plan is published, so no node executes it again) and
    keeps the vertices still ahead; ``resume`` plans those from the robot's measured state.
    A stop requested by the ``stop`` service cancels the goal, a ``state discontinuity``
    aborts it (neither resumes). The notices ``retimed: plan <stamp> started <ns> ns late``
    (a plan from rest that reached the controller late runs from its first use: the
    schedule, and the goal's end, move by as much) and ``refused: plan <stamp>: <why>``
    (not executed: the goal is ABORTED) concern the plan published last only.
    ``goal_status`` (action_msgs/GoalStatusArray, latched, from path_input): a contact path
    is planned only while the goal its header stamp names (``GoalInfo.stamp``) is
    ``ACCEPTED``; a contact path whose goal is executing or has ended (a latched one, read
    again after a restart) is never planned again, and one whose goal is not listed yet waits
    for it.
Published (all latched: reliable + transient_local, depth 1, stamp = the plan's t = 0)
    ``planned_trajectory`` (trajectory_msgs/JointTrajectory): pendulum q, q_dot, q_ddot and
    the feedforward torques at ``sample_rate_hz``.
    ``planned_shell_trajectory`` (trajectory_msgs/MultiDOFJointTrajectory): shell centre,
    orientation, velocities (floor axes) at the same times.
    ``planned_path`` (nav_msgs/Path): the planned shell centre at ``path_rate_hz``.
    ``markers`` (visualization_msgs/MarkerArray, namespace ``planned_path``): the path as a
    LINE_STRIP. ``diagnostics``: status at ``diagnostics_rate_hz``.
    ``goal_events`` (std_msgs/String, ``adapters.qos.GOAL_EVENTS_QOS``): ``executing`` (the
    contact path became a plan), ``succeeded`` (the plan ran to its end), ``aborted: <cause>``
    (refused, a state discontinuity), ``canceled: stop requested``.
ROS parameters
    :class:`~ros_sphere_robot.params.trajectory_generator.GeneratorParams` (no prefix),
    :class:`~ros_sphere_robot.core.planner.PlanLimits` (``limits.``),
    :class:`~ros_sphere_robot.core.reference.ReferenceOptions` (``reference.``: gimbal margin,
    dwell at the vertices, tacking around segments that would pass the gimbal singularity,
    swing shape), :class:`~ros_sphere_robot.core.paths.PathLimits`
    (``path.``: the contact paths accepted; keep it as wide as path_input's ``limits.``),
    :class:`~ros_sphere_robot.core.model.SphereParams` (``robot.``),
    :class:`~ros_sphere_robot.core.reference.ContinuousOptions` (``continuous.``: the
    continuous mode's speed, acceleration, curvature and smoothing).

Replanning policy (docs/operation.md): a contact path received while the robot is idle is
planned at once from the robot's measured pose at rest and starts ``start_delay_s`` later. A
contact path received while a plan runs never interrupts a swing: the current plan is kept up
to its next rest point (the end of the swing under way, at least ``replan_margin_s`` ahead),
and the new path is planned from that rest point; the published trajectory is the old one up
to that point followed by the new plan, so the controller can switch to it at any time. In
``mode: continuous`` a contact path received while a continuous plan runs takes over at
``replan_margin_s`` ahead, wherever the robot then is
(:func:`~ros_sphere_robot.core.reference.replan.replan_continuous`): spliced on without a
stop when the new path can be joined from the motion under way, else after a stop on the
current curve (or from the plan's end, when it stops sooner), then from rest; a polyline
plan running (the mode was changed) is followed to its next rest point, and a continuous
plan running in ``mode: polyline`` to its end (a continuous plan rests only there). A
path that cannot be planned (or is malformed) is refused with one log line and an ERROR
diagnostic; the last good plan keeps running. After a safe stop of the controller the rest of
the path is planned again from where the robot stopped, once the controller says ``resume``.

Bounded work and preemption (docs/operation.md, "Preemption"): planning runs in the executor
callback within ``planning_budget_s`` of compute time per try (a path that needs more is
refused with the reason, the goal aborted; ``max_points`` is checked before sampling), so
inputs, timers and diagnostics keep flowing. A new contact path takes over at the first rest
point at least ``replan_margin_s`` ahead; every swing lasts at most ``limits.max_duration_s``
(4 s in ``config/trajectory_generator.yaml``), so it takes over within ``replan_margin_s +
limits.max_duration_s`` of the plan being made.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from typing import Any

from action_msgs.msg import GoalStatusArray
from nav_msgs.msg import Odometry, Path
import numpy as np
from numpy.typing import NDArray
from rclpy.node import Node

from ros_sphere_robot.adapters.goal_status import status_array_to_records
from ros_sphere_robot.adapters.paths import ns_to_stamp, path_to_poses, stamp_to_ns
from ros_sphere_robot.adapters.qos import (GOAL_EVENTS_QOS, GOAL_STATUS_QOS, LATCHED_QOS,
                                           MARKERS_QOS, MODE_QOS)
from ros_sphere_robot.adapters.state import state_from_messages
from ros_sphere_robot.adapters.trajectory import (path_marker,
                                                  trajectory_to_joint_trajectory,
                                                  trajectory_to_path,
                                                  trajectory_to_shell_trajectory)
from ros_sphere_robot.core.budget import WorkBudget
from ros_sphere_robot.core.errors import PathError, SphereRobotError
from ros_sphere_robot.core.goals import (format_event, format_goal_id, GoalEvent, GoalRecord,
                                         STATUS_NAMES)
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.paths import contact_path, PathLimits, validate_path
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import (ContinuousOptions, ContinuousTrajectory,
                                             plan_continuous, plan_polyline, ReferenceArrays,
                                             ReferenceOptions, Trajectory, warm_up)
from ros_sphere_robot.core.reference.replan import replan_continuous
from ros_sphere_robot.core.schedule import sample_times, TrajectorySchedule
from ros_sphere_robot.nodes.diagnostics import ERROR, NodeDiagnostics, OK, Status, WARN
from ros_sphere_robot.nodes.parameters import DataclassParameters, ReportedParameters
from ros_sphere_robot.nodes.runtime import run_node
from ros_sphere_robot.nodes.state_request import StateRequest
from ros_sphere_robot.params.trajectory_generator import GeneratorParams

from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

__all__ = ['TrajectoryGeneratorNode', 'main']

_NS = 1_000_000_000
# Rest points tried when planning outlasts the time to the chosen one.
_MAX_CUT_TRIES = 3
_ACCEPTED = 1         # action_msgs/GoalStatus.STATUS_ACCEPTED
# How often a running plan's end is checked for the goal's success [s of the node clock].
_END_CHECK_S = 0.1
# fat_controller's notices on control_mode about the plan it adopted (its header stamp)
_PLAN_NOTICE = re.compile(r'(?:retimed|refused): plan (?P<stamp>\d+)'
                          r'(?: started (?P<late>\d+) ns late$|: (?P<why>.*))', re.DOTALL)
# Compute time of the planner: it blocks this node's executor in wall time, and the ROS clock
# (simulated time) does not advance inside a callback. A name tests can replace.
_wall_s = time.monotonic


class TrajectoryGeneratorNode(ReportedParameters, Node):
    """Plan geometric-phase references along contact paths from the robot's current state."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('trajectory_generator', **kwargs)
        self._init_reported_parameters()
        self._cfg = DataclassParameters(self, GeneratorParams)
        self._limits = DataclassParameters(self, PlanLimits, prefix='limits.')
        self._options = DataclassParameters(self, ReferenceOptions, prefix='reference.')
        self._path_limits = DataclassParameters(self, PathLimits, prefix='path.')
        self._robot = DataclassParameters(self, SphereParams, prefix='robot.')
        self._continuous = DataclassParameters(self, ContinuousOptions, prefix='continuous.')
        self._done_declaring()
        cfg = self._cfg.value
        self._state = StateRequest(self, {'odom': Odometry, 'joint_states': JointState},
                                   self._on_state)
        self._last_state: tuple[Odometry, JointState] | None = None
        # A contact path, or (after a safe stop) the vertices still to visit (M, 2).
        self._pending: Path | NDArray[np.float64] | None = None
        self._remaining: NDArray[np.float64] | None = None   # ahead at a safe stop
        self._controller_mode = 'nominal'
        self._external_stop = False
        self._schedule = TrajectorySchedule()
        self._status = Status(OK, 'waiting for a contact path', {})
        self._counts = {'contact_paths': 0, 'plans': 0, 'rejected': 0, 'replans': 0,
                        'safe_stops': 0, 'resumed': 0, 'stale_contact_paths': 0,
                        'plans_retimed': 0}
        self._published_ns: int | None = None    # header stamp of the plan published last
        # Goals by acceptance stamp (goal_status), the goal served, a path waiting for its goal.
        self._goal_table: dict[int, GoalRecord] = {}
        self._goal: GoalRecord | None = None
        self._awaiting: Path | None = None
        self._last_error = ''
        self._last_plan_ms = math.nan
        self._marker: MarkerArray | None = None
        self._pub_joints = self.create_publisher(JointTrajectory, 'planned_trajectory',
                                                 LATCHED_QOS)
        self._pub_shell = self.create_publisher(MultiDOFJointTrajectory,
                                                'planned_shell_trajectory', LATCHED_QOS)
        self._pub_path = self.create_publisher(Path, 'planned_path', LATCHED_QOS)
        self._pub_markers = self.create_publisher(MarkerArray, 'markers', MARKERS_QOS)
        self.create_subscription(Path, 'contact_path', self._on_contact_path, LATCHED_QOS)
        self.create_subscription(String, 'control_mode', self._on_control_mode, MODE_QOS)
        self._events_pub = self.create_publisher(String, 'goal_events', GOAL_EVENTS_QOS)
        self.create_subscription(GoalStatusArray, 'goal_status', self._on_goal_status,
                                 GOAL_STATUS_QOS)
        self.create_timer(_END_CHECK_S, self._on_end_check)
        self._diag = NodeDiagnostics(self, 'trajectory generator', self._collect,
                                     cfg.diagnostics_rate_hz)
        warm_up(self._robot.value, self._limits.value, self._options.value)
        self.get_logger().info('trajectory_generator ready: plans contact_path')

    # --- callbacks -------------------------------------------------------------------------

    def _on_state(self, msgs: dict[str, Any]) -> None:
        self._last_state = (msgs['odom'], msgs['joint_states'])
        self._serve_pending()

    def _on_goal_status(self, msg: GoalStatusArray) -> None:
        self._goal_table = {r.stamp_ns: r for r in status_array_to_records(msg)}
        if self._awaiting is not None \
                and stamp_to_ns(self._awaiting.header.stamp) in self._goal_table:
            waiting, self._awaiting = self._awaiting, None
            self._take_contact_path(waiting)

    def _on_contact_path(self, msg: Path) -> None:
        self._counts['contact_paths'] += 1
        if stamp_to_ns(msg.header.stamp) not in self._goal_table:
            # path_input publishes the path and then its status: the order of two topics is
            # not kept, and a restarted node reads both latched. Decide when the status comes.
            self._awaiting = msg
            return
        self._take_contact_path(msg)

    def _take_contact_path(self, msg: Path) -> None:
        """Plan a contact path whose goal is listed, if that goal is still only accepted."""
        goal = self._goal_table[stamp_to_ns(msg.header.stamp)]
        if goal.status != _ACCEPTED or (self._goal is not None
                                        and self._goal.goal_id == goal.goal_id):
            # Executing, ended, or taken already: latched work is never executed again.
            self._counts['stale_contact_paths'] += 1
            self.get_logger().info(f'contact path of goal {format_goal_id(goal.goal_id)} not '
                                   f'planned: the goal is {STATUS_NAMES[goal.status]}')
            return
        self._goal = goal
        if self._controller_mode.startswith('stopping') or (
                self._controller_mode.startswith('stopped') and not self._external_stop):
            # The controller refuses plans during a safe stop: keep the goal for 'resume'.
            try:
                self._remaining = self._path_points(msg)[1:]
            except (SphereRobotError, ValueError) as exc:
                self._refuse(exc)
                return
            text = ('contact path kept: the controller is in a safe stop; it is planned '
                    'when the controller resumes')
            self.get_logger().warning(text)
            self._status = Status(WARN, text, {})
            return
        self._pending = msg
        self._remaining = None              # a new goal supersedes what a stop left
        self._serve_pending(fresh_state=False)

    def _on_control_mode(self, msg: String) -> None:
        if msg.data.startswith(('retimed: ', 'refused: ')):
            self._on_plan_notice(msg.data)   # a notice of the controller's, not a mode
            return
        was = self._controller_mode
        mode = self._controller_mode = msg.data
        now = self._now_ns()
        in_stop = was.startswith(('stopping', 'stopped'))
        if mode.startswith(('stopping', 'stopped')) and not in_stop:
            # 'stopped' without 'stopping': a transition missed (history) counts the same.
            self._external_stop = ': stop requested' in mode
            # A requested stop ends the goal; a fault's stop resumes the rest of it. The goal
            # itself stays even when the plan's time is up: the brake may have left the robot
            # short of it (a plan that has ended is not a robot that has arrived).
            ends = self._external_stop or ': state discontinuity' in mode
            if ends:
                self._external_stop = True
                self._remaining = None
                self._end_goal(GoalEvent.CANCELED if ': stop requested' in mode
                               else GoalEvent.ABORTED, mode.split(': ', 1)[-1])
            elif self._pending is not None:
                # A goal still waiting for the robot's state (only when idle): keep it whole.
                self._remaining = self._targets(self._pending)
            elif self._schedule:
                ahead = self._schedule.remaining_vertices(now)
                self._remaining = ahead if len(ahead) else self._schedule.final_vertex()[None]
            else:
                self._remaining = None
            self._schedule = TrajectorySchedule()
            self._pending = None
            self._state.cancel()
            self._counts['safe_stops'] += 1
            self._publish_empty(now)
            left = 0 if self._remaining is None else len(self._remaining)
            text = (f'controller safe stop ({mode.split(": ", 1)[-1]}): plan dropped, '
                    f'{left} vertices left to plan on resume')
            self.get_logger().warning(text)
            self._status = Status(WARN, text, {})
        elif mode == 'resume' and self._remaining is not None and len(self._remaining):
            targets, self._remaining = self._remaining, None
            self._counts['resumed'] += 1
            self.get_logger().info('controller resumed: planning the rest of the path from '
                                   'where the robot stopped')
            self._pending = targets          # vertices to visit: planned from the state
            self._serve_pending(fresh_state=False)

    def _on_plan_notice(self, text: str) -> None:
        """
        Follow what the controller made of the plan published last.

        ``retimed: plan <stamp> started <ns> ns late``: a plan from rest that reached the
        controller after its start is executed from its first use; the schedule moves by as
        much, so the goal's end (SUCCEEDED) and the rest points of a replan are those of the
        robot, not of the plan as published. ``refused: plan <stamp>: <why>``: it is not
        executed at all; the goal ends ABORTED. A notice of another plan (an earlier one, in
        the latched history a restarted node reads) changes nothing.
        """
        m = _PLAN_NOTICE.match(text)
        if m is None:
            self.get_logger().warning(f'control_mode: unreadable notice {text!r}',
                                      throttle_duration_sec=5.0)
            return
        if int(m['stamp']) != self._published_ns or not self._schedule:
            return
        if m['late'] is not None:
            late_ns = int(m['late'])
            self._schedule = self._schedule.delayed(late_ns)
            self._counts['plans_retimed'] += 1
            self.get_logger().info(f'the controller started the plan {late_ns / _NS:.3g} s '
                                   'late: its end follows')
            return
        self._schedule = TrajectorySchedule()
        text = f"the controller did not execute the plan: {m['why']}"
        self._end_goal(GoalEvent.ABORTED, text)
        self.get_logger().warning(text)
        self._status = Status(WARN, text, {})

    # --- planning --------------------------------------------------------------------------

    def _targets(self, pending: Path | NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Return the vertices a pending goal asks to visit (None if it is malformed)."""
        if isinstance(pending, np.ndarray):
            return pending
        try:
            return self._path_points(pending)[1:]
        except (SphereRobotError, ValueError):
            return None

    def _serve_pending(self, fresh_state: bool = True) -> None:
        """Plan the pending contact path: at once while moving, else from a fresh state."""
        if self._pending is None:
            return
        now = self._now_ns()
        moving = bool(self._schedule) and self._schedule.end_ns > now
        if not moving and not (fresh_state and self._last_state is not None):
            self._state.request(now)
            return
        msg, self._pending = self._pending, None
        state, self._last_state = self._last_state, None
        try:
            self._plan(msg, now, state)
        except (SphereRobotError, ValueError) as exc:
            self._refuse(exc)

    def _end_goal(self, event: GoalEvent, reason: str = '') -> None:
        """Report how the goal served ended and forget it."""
        if self._goal is not None:
            self._event(self._goal, event, reason)
        self._goal = None

    def _event(self, goal: GoalRecord, event: GoalEvent, reason: str = '') -> None:
        self._events_pub.publish(String(data=format_event(goal.goal_id, event, reason)))

    def _on_end_check(self) -> None:
        """Report the goal succeeded when its plan has run to its end without a stop."""
        if self._goal is None or not self._schedule or self._pending is not None \
                or self._controller_mode.startswith(('stopping', 'stopped')):
            return
        if self._now_ns() >= self._schedule.end_ns:
            self._end_goal(GoalEvent.SUCCEEDED, 'the plan ran to its end')

    def _refuse(self, exc: Exception) -> None:
        self._counts['rejected'] += 1
        self._end_goal(GoalEvent.ABORTED, f'contact path rejected: {exc}')
        self._last_error = f'contact path rejected: {exc}'
        self.get_logger().error(f'{self._last_error}; keeping the last good plan')
        self._status = Status(ERROR, self._last_error, {})
        self._diag.publish()

    def _path_points(self, msg: Path) -> NDArray[np.float64]:
        poses = path_to_poses(msg)
        want = self._cfg.value.frame_id
        if poses.frame_id != want:
            raise PathError(f"contact_path frame_id '{poses.frame_id}' is not the floor frame "
                            f"'{want}'")
        points, _ = validate_path(poses.positions, self._path_limits.value)
        return points

    def _plan(self, msg: Path | NDArray[np.float64], now_ns: int,
              state_msgs: tuple[Odometry, JointState] | None) -> None:
        cfg = self._cfg.value
        # Pose 0 of a contact path is where it was made; the robot rolls from `start`.
        targets = msg if isinstance(msg, np.ndarray) else self._path_points(msg)[1:]
        moving = bool(self._schedule) and self._schedule.end_ns > now_ns
        earliest = now_ns + int(round(cfg.replan_margin_s * _NS))
        for _ in range(_MAX_CUT_TRIES):
            splice = moving and self._splice_piece(earliest)
            if splice:
                # A continuous plan is spliced on at once, wherever the robot then is.
                cut_ns = earliest
                ref = self._schedule.sample_at(cut_ns)
                start = SphereState.at_rest(float(ref.position[0]), float(ref.position[1]),
                                            ref.quaternion)
            elif moving:
                # Keep the current plan up to its next rest point; plan on from there.
                cut_ns = self._schedule.cut_time_ns(earliest)
                ref = self._schedule.sample_at(cut_ns)
                # At rest there, with the running plan's gimbal angles: they pick the branch
                # and the multiple of 2 pi the new plan starts with (SphereState.at_rest would
                # put q1 in [-pi, pi], and the spliced reference would jump by 2 pi there).
                start = dataclasses.replace(
                    SphereState.at_rest(float(ref.position[0]), float(ref.position[1]),
                                        ref.quaternion), q=np.array(ref.q, dtype=float))
            else:
                if state_msgs is None:
                    raise PathError('no robot state to plan from')
                state = state_from_messages(*state_msgs)
                start = dataclasses.replace(
                    SphereState.at_rest(float(state.position[0]), float(state.position[1]),
                                        state.quaternion), q=np.array(state.q, dtype=float))
            # Pose 0 of a contact path is where it was made; the robot rolls from `start`.
            vertices, _ = contact_path(start.position, targets, self._path_limits.value)
            if len(vertices) < 2:
                self.get_logger().info('the contact path ends where the robot will be at '
                                       'rest: nothing to plan')
                self._status = Status(OK, 'already at the goal of the contact path', {})
                if not moving:
                    self._end_goal(GoalEvent.SUCCEEDED, 'already at the goal')
                return
            wall0 = time.perf_counter()
            end_s = _wall_s() + cfg.planning_budget_s
            budget = WorkBudget(deadline=lambda: _wall_s() > end_s,
                                what=f'planning_budget_s = {cfg.planning_budget_s:g} s')
            try:
                if splice:
                    piece_ns, piece = self._schedule.piece_at(cut_ns)
                    replan = replan_continuous(piece, (cut_ns - piece_ns) / _NS, vertices[1:],
                                               self._robot.value, self._limits.value,
                                               self._continuous.value, self._options.value)
                    budget.check()
                    pieces = [(cut_ns + int(round(offset * _NS)), plan)
                              for offset, plan in replan.pieces]
                    traj = pieces[-1][1]
                else:
                    traj = self._plan_vertices(start, vertices, budget)
                    pieces = []
            finally:
                self._last_plan_ms = (time.perf_counter() - wall0) * 1e3
            from_ns = self._now_ns()
            if not moving:
                if state_msgs is not None:
                    # The state is stamped on the plant's clock: a node clock behind it (on
                    # simulated time its /clock can lag the state, e.g. while discovery
                    # completes at start) would date the plan in the robot's past, and the
                    # controller would find its reference far ahead of the robot at rest.
                    from_ns = max(from_ns, stamp_to_ns(state_msgs[0].header.stamp))
                cut_ns = start_ns = from_ns + int(round(cfg.start_delay_s * _NS))
                break
            start_ns = cut_ns
            if cut_ns >= from_ns or cut_ns >= self._schedule.end_ns:
                break
            # Planning outlasted the margin and the rest point has passed: use the next one.
            earliest = from_ns + int(round(cfg.replan_margin_s * _NS))
        else:
            raise PathError(f'planning outlasted replan_margin_s = {cfg.replan_margin_s:g} s '
                            f'at {_MAX_CUT_TRIES} rest points in a row; the current plan '
                            'continues (raise replan_margin_s)')
        candidate = self._schedule.copy() if moving else TrajectorySchedule()
        if splice:
            for piece_ns, plan in pieces:
                candidate.replace_after(piece_ns, piece_ns, plan)
        else:
            candidate.replace_after(cut_ns, max(start_ns, from_ns), traj)
        # Counted before sampling: sampling a plan far beyond max_points costs seconds.
        n_samples = len(sample_times((candidate.end_ns - from_ns) / _NS, cfg.sample_rate_hz))
        if n_samples > cfg.max_points:
            raise PathError(f'the plan would have {n_samples} samples, more than '
                            f'max_points = {cfg.max_points}: lower sample_rate_hz or send a '
                            'shorter path')
        samples = candidate.sample(from_ns, cfg.sample_rate_hz)
        self._schedule = candidate
        self._publish(samples, from_ns)
        self._published_ns = from_ns
        self._counts['plans'] += 1
        if moving:
            self._counts['replans'] += 1
        when = ('at the end of the current segment' if moving else 'from rest')
        if splice:
            when = {'spliced': 'spliced on while moving, without a stop',
                    'braked': 'after a stop on the current curve (it could not be joined '
                              f'while moving: {replan.why})',
                    'after_end': 'from the end of the current plan (it could not be joined '
                                 f'while moving: {replan.why})'}[replan.how]
        text = (f'planned {len(vertices) - 1} segment(s), {traj.duration:.2f} s, starting '
                f'{when} (planning {self._last_plan_ms:.0f} ms)')
        if isinstance(traj, ContinuousTrajectory):
            info = traj.info
            text += (f'; continuous: {info.length_m:.2f} m without a stop, lean up to '
                     f'{info.max_lean_rad:.3f} rad, |cos q2| >= {info.min_gimbal_cos:.2f}, '
                     f'path within {info.deviation_m * 1e3:.1f} mm, residual '
                     f'{info.max_residual_nm:.1e} N m, {info.slowdowns} slow-down(s)')
        self.get_logger().info(text)
        self._status = Status(OK, text, {})
        if self._goal is not None:
            self._event(self._goal, GoalEvent.EXECUTING, text)
        self._diag.publish()

    def _splice_piece(self, earliest_ns: int) -> bool:
        """Return whether a new plan is spliced on a moving continuous plan at a time."""
        if self._cfg.value.mode != 'continuous' or earliest_ns >= self._schedule.end_ns:
            return False
        start_ns, piece = self._schedule.piece_at(earliest_ns)
        return isinstance(piece, ContinuousTrajectory) and earliest_ns >= start_ns

    def _plan_vertices(self, start: SphereState, vertices: NDArray[np.float64],
                       budget: WorkBudget) -> Trajectory | ContinuousTrajectory:
        """Plan a contact path from rest at ``start`` in the node's mode."""
        if self._cfg.value.mode == 'continuous':
            traj = plan_continuous(start, vertices[1:], self._robot.value, self._limits.value,
                                   self._continuous.value, self._options.value)
            budget.check()
            return traj
        return plan_polyline(start, vertices, self._robot.value, self._limits.value,
                             self._options.value, budget=budget)

    def _publish(self, samples: ReferenceArrays, start_ns: int) -> None:
        cfg = self._cfg.value
        radius = self._robot.value.shell_radius
        self._pub_joints.publish(trajectory_to_joint_trajectory(samples, start_ns,
                                                                cfg.frame_id))
        self._pub_shell.publish(trajectory_to_shell_trajectory(samples, start_ns, radius,
                                                               cfg.frame_id))
        coarse = self._schedule.sample(start_ns, cfg.path_rate_hz)
        self._pub_path.publish(trajectory_to_path(coarse, start_ns, radius, cfg.frame_id))
        self._marker = path_marker(coarse.position, start_ns, cfg.frame_id, z=0.0)
        self._pub_markers.publish(self._marker)

    def _publish_empty(self, stamp_ns: int) -> None:
        """Publish an empty plan: latched, it tells every (re)starting node there is none."""
        cfg = self._cfg.value
        empty = JointTrajectory()
        empty.header.stamp = ns_to_stamp(stamp_ns)
        empty.header.frame_id = cfg.frame_id
        shell = MultiDOFJointTrajectory()
        shell.header = empty.header
        self._pub_joints.publish(empty)
        self._pub_shell.publish(shell)

    # --- diagnostics -----------------------------------------------------------------------

    def _collect(self) -> Status:
        status = self._status
        now = self._now_ns()
        values: dict[str, Any] = dict(self._counts)
        moving = bool(self._schedule) and self._schedule.end_ns > now
        values['state'] = 'following a plan' if moving else 'idle'
        values['plan_remaining_s'] = (max(0.0, (self._schedule.end_ns - now) / _NS)
                                      if self._schedule else 0.0)
        values['last_planning_ms'] = self._last_plan_ms
        values['last_error'] = self._last_error
        values['goal'] = format_goal_id(self._goal.goal_id) if self._goal else ''
        values['state_requests'] = self._state.requests
        waited = self._state.waited_s(now)
        values['state_wait_s'] = waited
        if self._state.waiting and waited > self._cfg.value.state_timeout_s:
            status = Status(WARN, f'contact path waiting {waited:.1f} s for odom and '
                                  'joint_states', {})
        if self._marker is not None:
            self._pub_markers.publish(self._marker)
        return self.parameter_status(Status(status.level, status.message, values))

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds


def main(argv: list[str] | None = None) -> int:
    """Run the trajectory_generator node (``ros2 run ros_sphere_robot trajectory_generator``)."""
    return run_node(TrajectoryGeneratorNode, argv)


if __name__ == '__main__':
    raise SystemExit(main())
