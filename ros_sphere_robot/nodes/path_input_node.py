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
path_input: goal paths and goal poses -> the contact path the robot rolls.

Subscribed (relative names, one namespace per robot)
    ``goal_path`` (nav_msgs/Path): waypoints in the floor frame; z and the orientations are
    ignored.
    ``goal_pose`` (geometry_msgs/PoseStamped): a position and a shell orientation to reach;
    an all-zero quaternion asks for the position only.
    Both with ``adapters.qos.GOAL_QOS`` (reliable, volatile, depth 10), which every reliable
    publisher matches, volatile or latched: RViz's goal tool, Nav2, ``ros2 topic pub``. A
    transient_local subscription would take a latched publisher's goal written before
    discovery matched it, but every volatile publisher (RViz's, ``ros2 topic pub``'s default)
    would then warn about an incompatible subscription. A sender that cannot know when it is
    matched repeats its goal (``ros2 topic pub --times 5``): the same goal message delivered
    again within 10 s (``DUPLICATE_WINDOW_NS``) is acted on once
    (``core.goals.DuplicateDeliveries``; stamped goals, ``stamp: now``, are never equal).
    ``odom`` (nav_msgs/Odometry, ``STATE_QOS``): the robot's position and orientation,
    subscribed only while a goal waits for it (``nodes.state_request.StateRequest``: no 200 Hz
    traffic through this node between goals).
    ``goal_events`` (std_msgs/String, ``adapters.qos.GOAL_EVENTS_QOS``): the transitions other
    nodes know (the trajectory generator: executing, succeeded, aborted, canceled), folded
    into ``goal_status``.
Published
    ``contact_path`` (nav_msgs/Path, latched: reliable + transient_local, depth 1): polyline
    from the robot's position (pose 0) to the goal, z = 0, identity orientations; the robot
    stops at every pose in ``mode: polyline``, and rolls a smoothed curve through every
    (unsimplified) pose in ``mode: continuous``. Its header stamp is the goal's acceptance
    stamp (``GoalInfo.stamp``).
    ``goal_status`` (action_msgs/GoalStatusArray, latched, depth 1): every goal gets an id (a
    UUID) and its acceptance stamp; the status of the last ``nodes.goals.GOAL_HISTORY`` goals,
    newest last. This node is the only writer (docs/operation.md, "Goal lifecycle").
    ``received_goal_path``, ``received_goal_pose`` (the goal types, ``RECEIVED_GOALS_QOS``:
    latched, depth 10): every goal this node acted on (accepted or rejected), as received,
    so that a recorder records it even when its publisher lived a fraction of a second.
    ``goal_events`` (std_msgs/String): the transitions this node knows, with their reasons:
    ``accepted``, ``rejected: <reason>``, ``superseded: by <uuid>``.
    ``diagnostics`` (diagnostic_msgs/DiagnosticArray): status at ``diagnostics_rate_hz`` and
    immediately after every input.
ROS parameters
    :class:`~ros_sphere_robot.params.path_input.PathInputParams` (no prefix),
    :class:`~ros_sphere_robot.core.paths.PathLimits` (``limits.``),
    :class:`~ros_sphere_robot.core.orientation.PoseGoalOptions` and
    :class:`~ros_sphere_robot.params.path_input.PoseCorrectionParams` (``pose_goal.``),
    :class:`~ros_sphere_robot.core.planner.PlanLimits` (``plan.``) and
    :class:`~ros_sphere_robot.core.reference.ReferenceOptions` (``reference.``; keep both
    equal to the trajectory generator's ``limits.`` and ``reference.``: a goal pose's
    polyline is chosen so that its reference stays clear of the gimbal singularity and
    within the gimbal rate limit, and the generator rolls it untacked only then),
    :class:`~ros_sphere_robot.core.model.SphereParams` (``robot.``).

Bad input (empty path, one pose, NaN/Inf, absurd coordinates, too many poses, wrong frame_id,
an orientation that cannot be reached) is refused with one log line and an ERROR diagnostic;
the last good contact path stays published (latched). Duplicate poses and zero-length segments
are removed with one warning and the cleaned path is used.

Bounded work: solving a goal pose runs in the executor callback, within a budget of
``pose_goal.max_evaluations`` residual evaluations (deterministic) and ``pose_solve_budget_s``
of compute time (a backstop on a starved machine); a goal that needs more is rejected with the
reason, and goals sent meanwhile are served right after it. A goal pose farther than
``pose_goal.max_length_m`` is rejected before any work.

Closed-loop pose goals (docs/operation.md, "Pose goals"): the polyline of a goal pose turns the
shell 1/R rad per metre rolled, so a few centimetres of tracking deviation (or a goal pose sent
while moving, solved from a state the robot only passes through) end as a visible attitude
error, which no controller corrects at rest. When the trajectory generator reports a pose
goal's plan ``succeeded``, this node does not end the goal: it reads the robot's state and
compares the measured attitude with the goal. Above ``pose_goal.orientation_tolerance_rad`` it
solves a corrective polyline from the measured rest state (the same solver and budget as the
goal itself) and publishes it as a new contact path of the same goal, at most
``pose_goal.max_corrections`` times. The goal ends SUCCEEDED once within tolerance; ABORTED
with ``orientation tolerance not reached: X rad after N corrections`` (a WARN) when the
attempts are used up or the corrections diverge (an error over twice the first check's), so
an unreachable tolerance cannot loop. A correction that ends a little worse is tried again:
near the tolerance each attempt's outcome is tracking noise (about 0.02-0.05 rad over a few
decimetres, 1/R rad per metre of deviation), and one unlucky draw is not divergence.
It lives here, not in the generator, because this node owns the goals (their status and
ids), the goal's pose and the pose solver; the generator plans any contact path of an
ACCEPTED goal without knowing what the goal was. Every attempt and the final errors are in the
diagnostics (``pose_corrections``, ``pose_attitude_errors_rad``, ``pose_position_errors_m``,
``pose_check``). The check and the corrections are ``nodes.pose_correction.PoseCorrection``,
a mixin of this node.

How ``goal_status`` shows it: a correction is a contact path stamped with its own stamp, and
the goal is listed once more under that stamp (same id), ``ACCEPTED`` until the generator
takes it (the generator plans only contact paths whose stamp names an ACCEPTED entry), then
with the goal's status. The entry under the goal's acceptance stamp stays ``EXECUTING`` until
the final check.

"""

from __future__ import annotations

from dataclasses import replace
import math
import time
from typing import Any, Callable

from action_msgs.msg import GoalStatusArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.node import Node

from ros_sphere_robot.adapters.goal_status import records_to_status_array
from ros_sphere_robot.adapters.paths import (odometry_to_poses, path_to_poses,
                                             pose_stamped_to_poses, StampedPoses, xy_to_path)
from ros_sphere_robot.adapters.qos import (GOAL_EVENTS_QOS, GOAL_QOS, GOAL_STATUS_QOS,
                                           LATCHED_QOS, RECEIVED_GOALS_QOS)
from ros_sphere_robot.core.budget import WorkBudget
from ros_sphere_robot.core.errors import PathError, SphereRobotError
from ros_sphere_robot.core.goals import (DuplicateDeliveries, format_event, format_goal_id,
                                         GoalBook, GoalEvent, GoalRecord, parse_event,
                                         STATUS_NAMES)
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.orientation import plan_to_pose, PoseGoalOptions
from ros_sphere_robot.core.paths import (contact_path, path_length, PathLimits, prepare_path,
                                         validate_goal_position)
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import ReferenceOptions, warm_up
from ros_sphere_robot.nodes.diagnostics import ERROR, NodeDiagnostics, OK, Status, WARN
from ros_sphere_robot.nodes.goals import GOAL_HISTORY
from ros_sphere_robot.nodes.parameters import DataclassParameters, ReportedParameters
from ros_sphere_robot.nodes.pose_correction import PoseCorrection, PoseTrack
from ros_sphere_robot.nodes.runtime import run_node
from ros_sphere_robot.nodes.state_request import StateRequest
from ros_sphere_robot.params.path_input import PathInputParams, PoseCorrectionParams

from std_msgs.msg import String

__all__ = ['PathInputNode', 'main']

# The same goal message delivered again within this is the same goal (core.goals
# .DuplicateDeliveries): a sender's repeats until it is surely received (the README's
# ros2 topic pub --times 5: 4 s), a reliable redelivery after discovery lost and found.
DUPLICATE_WINDOW_NS = 10_000_000_000


def _goal_key(source: str, poses: StampedPoses) -> tuple[Any, ...]:
    """
    Return what makes two goal messages the same goal: topic, header and every pose.

    Not the serialized message: measured here, ``rclpy.serialization.serialize_message``
    returned three different byte strings for the first three deliveries of one message.
    """
    return (source, poses.frame_id, poses.stamp_ns, poses.positions.tobytes(),
            poses.quaternions.tobytes())


# What a goal becomes: the contact path's vertices (M, 2) and a note on removed poses.
_Made = tuple[np.ndarray, str]

#: A goal pose read at a speed above this [m/s] (the generator's rest_speed_mps) is rolled to
#: its position first; its attitude is corrected from rest.
_MOVING_MPS = 0.01

# action_msgs/GoalStatus.STATUS_ACCEPTED: what a corrective contact path waits for
_ACCEPTED = 1

# Compute time of the pose solver: it blocks this node's executor in wall time, and the ROS
# clock (simulated time) does not advance inside a callback. A name tests can replace.
_wall_s = time.monotonic


class PathInputNode(PoseCorrection, ReportedParameters, Node):
    """Turn goal paths and goal poses into the contact path the trajectory generator plans."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('path_input', **kwargs)
        self._init_reported_parameters()
        self._cfg = DataclassParameters(self, PathInputParams)
        self._limits = DataclassParameters(self, PathLimits, prefix='limits.')
        self._pose_opts = DataclassParameters(self, PoseGoalOptions, prefix='pose_goal.')
        self._correction = DataclassParameters(self, PoseCorrectionParams, prefix='pose_goal.')
        self._plan_limits = DataclassParameters(self, PlanLimits, prefix='plan.')
        self._reference = DataclassParameters(self, ReferenceOptions, prefix='reference.')
        self._robot = DataclassParameters(self, SphereParams, prefix='robot.')
        self._done_declaring()
        self._odom: StampedPoses | None = None
        self._odom_speed = 0.0                # [m/s] of the state in self._odom
        self._state = StateRequest(self, {'odom': Odometry}, self._on_state)
        # A pose goal's end is checked at rest: a state still moving is asked for again.
        self._settle_timer = self.create_timer(0.05, self._on_settle_timer)
        self._settle_timer.cancel()
        self._pending: tuple[str, Callable[[StampedPoses], _Made]] | None = None
        self._status = Status(OK, 'waiting for a goal', {})
        self._counts = {'goal_paths': 0, 'goal_poses': 0, 'rejected': 0, 'published': 0,
                        'corrections_published': 0, 'duplicate_deliveries': 0}
        self._last_vertices: np.ndarray | None = None
        self._last_error = ''
        self._last_solve = 0                 # residual evaluations of the last goal pose
        self._goals = GoalBook(GOAL_HISTORY)
        self._last_goal: GoalRecord | None = None
        self._track: PoseTrack | None = None       # the pose goal in progress
        self._checked: PoseTrack | None = None     # the last one (diagnostics)
        self._attempts: dict[bytes, list[int]] = {}  # goal id -> corrective stamps [ns]
        self._pose_goal: tuple[np.ndarray, np.ndarray] | None = None  # of the goal made
        self._pub = self.create_publisher(Path, 'contact_path', LATCHED_QOS)
        self._status_pub = self.create_publisher(GoalStatusArray, 'goal_status',
                                                 GOAL_STATUS_QOS)
        self._events_pub = self.create_publisher(String, 'goal_events', GOAL_EVENTS_QOS)
        self.create_subscription(String, 'goal_events', self._on_goal_event, GOAL_EVENTS_QOS)
        self._repeats = DuplicateDeliveries(DUPLICATE_WINDOW_NS)
        self._received_pubs = {
            'goal_path': self.create_publisher(Path, 'received_goal_path', RECEIVED_GOALS_QOS),
            'goal_pose': self.create_publisher(PoseStamped, 'received_goal_pose',
                                               RECEIVED_GOALS_QOS)}
        self.create_subscription(Path, 'goal_path', self._on_goal_path, GOAL_QOS)
        self.create_subscription(PoseStamped, 'goal_pose', self._on_goal_pose, GOAL_QOS)
        self._diag = NodeDiagnostics(self, 'path input', self._collect,
                                     self._cfg.value.diagnostics_rate_hz)
        warm_up(self._robot.value, self._plan_limits.value)
        self.get_logger().info('path_input ready: goals on goal_path and goal_pose')

    # --- callbacks -------------------------------------------------------------------------

    def _on_state(self, msgs: dict[str, Any]) -> None:
        self._odom = odometry_to_poses(msgs['odom'])
        v = msgs['odom'].twist.twist.linear
        self._odom_speed = math.hypot(v.x, v.y, v.z)
        track = self._track
        if self._pending is None and track is not None and track.checking:
            odom, self._odom = self._odom, None
            v = msgs['odom'].twist.twist.linear
            cfg = self._correction.value
            waited_s = (self._now_ns() - track.check_since_ns) / 1e9
            if math.hypot(v.x, v.y, v.z) > cfg.settle_speed_mps \
                    and waited_s < cfg.settle_timeout_s:
                self._settle_timer.reset()           # not settled yet: look again soon
                return
            track.checking = False
            self._check_pose(track, odom)
            return
        if self._pending is not None:
            source, make = self._pending
            self._pending = None
            self._process(source, make)

    def _on_goal_event(self, msg: String) -> None:
        try:
            goal_id, event, reason = parse_event(msg.data)
        except SphereRobotError as exc:
            self.get_logger().warning(f'goal_events: {exc}', throttle_duration_sec=5.0)
            return
        track = self._track
        if track is not None and track.goal_id == goal_id:
            if event is GoalEvent.EXECUTING and not track.taken:
                track.taken = True                # the correction's entry follows the goal
                self._publish_goal_status()
            elif event is GoalEvent.SUCCEEDED:
                # The plan has ended; whether the goal has is decided by the attitude check.
                if not track.checking:
                    track.checking = True
                    track.check_since_ns = self._now_ns()
                    self._state.request(self._now_ns())
                return
            elif event in (GoalEvent.ABORTED, GoalEvent.CANCELED, GoalEvent.SUPERSEDED):
                self._end_track(f'{event.value}: {reason}')
        # Events of ended goals, repeated events and this node's own change nothing.
        record = self._goals.apply(goal_id, event, reason)
        if record is not None:
            self._last_goal = record
            self._publish_goal_status()

    def _on_goal_path(self, msg: Path) -> None:
        poses = path_to_poses(msg)
        if self._take_goal('goal_path', msg, poses):
            self._counts['goal_paths'] += 1
            self._process('goal_path', self._path_vertices(poses))

    def _on_goal_pose(self, msg: PoseStamped) -> None:
        poses = pose_stamped_to_poses(msg)
        if self._take_goal('goal_pose', msg, poses):
            self._counts['goal_poses'] += 1
            self._process('goal_pose', self._pose_vertices(poses))

    def _take_goal(self, source: str, msg: Path | PoseStamped, poses: StampedPoses) -> bool:
        """Return whether to act on a delivered goal (not a repeat); republish it if so."""
        if not self._repeats.first(_goal_key(source, poses), time.monotonic_ns()):
            self._counts['duplicate_deliveries'] += 1
            return False
        self._received_pubs[source].publish(msg)
        return True

    # --- one goal -> one contact path ------------------------------------------------------

    def _check_frame(self, source: str, poses: StampedPoses) -> None:
        want = self._cfg.value.frame_id
        if poses.frame_id != want:
            raise PathError(f"{source} frame_id '{poses.frame_id}' is not the floor frame "
                            f"'{want}' (no transforms are applied)")

    def _path_vertices(self, poses: StampedPoses) -> Callable[[StampedPoses], _Made]:
        def make(odom: StampedPoses) -> _Made:
            self._check_frame('goal_path', poses)
            limits = self._limits.value
            if self._cfg.value.mode == 'continuous':
                # every pose is kept: the generator smooths them into one curve
                limits = replace(limits, simplify_tolerance_m=0.0)
            prepared = prepare_path(odom.xy[0], poses.positions, limits)
            info = prepared.info
            # Dropping the robot's own position and merging collinear poses is routine;
            # duplicates / zero-length segments point at a sender's bug: worth a warning.
            return prepared.vertices, info.summary() if info.n_duplicates else ''
        return make

    def _pose_vertices(self, poses: StampedPoses) -> Callable[[StampedPoses], _Made]:
        def make(odom: StampedPoses) -> _Made:
            self._check_frame('goal_pose', poses)
            limits = self._limits.value
            goal = validate_goal_position(poses.positions[0], limits)
            if not np.all(np.isfinite(poses.quaternions)):
                raise PathError(f'goal_pose orientation is not finite (NaN or Inf): '
                                f'{poses.quaternions[0].tolist()}')
            if not np.any(poses.quaternions[0]):
                # No orientation asked for: roll straight to the position.
                return contact_path(odom.xy[0], goal[None, :], limits)[0], ''
            if self._cfg.value.mode == 'continuous':
                raise PathError("a goal_pose with an orientation needs mode 'polyline': its "
                                'polyline is solved for the attitude it leaves, which the '
                                'continuous mode does not keep (send an all-zero quaternion '
                                'for the position only)')
            self._pose_goal = (goal.copy(), poses.quaternions[0].copy())
            if self._odom_speed > _MOVING_MPS:
                # Rolling: the generator plans on from the end of the current segment, not
                # from this passing state, so a polyline solved here would turn the shell
                # by the wrong holonomy (0.96 rad off in a test). Roll to the position;
                # the attitude is then corrected from rest (the end check below).
                self.get_logger().info(
                    f'goal_pose while moving ({self._odom_speed:.2f} m/s): rolling to its '
                    'position first; the attitude is corrected from rest')
                return contact_path(odom.xy[0], goal[None, :], limits)[0], ''
            # The shortest polyline whose reference stays clear of the gimbal singularity
            # (plan_to_pose tries the solver's candidates in order; the trajectory generator
            # plans the same polyline again from the same rest state).
            start = SphereState.at_rest(float(odom.xy[0, 0]), float(odom.xy[0, 1]),
                                        odom.quaternions[0])
            vertices = self._solve_pose(start, goal, poses.quaternions[0])
            return vertices, ''
        return make

    def _solve_pose(self, start: SphereState, goal_xy: np.ndarray,
                    goal_quaternion: np.ndarray) -> np.ndarray:
        """Return the polyline to a goal pose from a rest state, within the work budget."""
        opts = self._pose_opts.value
        end_s = _wall_s() + self._cfg.value.pose_solve_budget_s
        budget = WorkBudget(opts.max_evaluations, lambda: _wall_s() > end_s, 'pose goal')
        try:
            traj = plan_to_pose(start, goal_xy, goal_quaternion, self._robot.value,
                                self._plan_limits.value, opts, self._reference.value,
                                budget=budget)
        finally:
            self._last_solve = budget.used
        return traj.vertices

    def _process(self, source: str, make: Callable[[StampedPoses], _Made]) -> None:
        now = self._now_ns()
        if self._odom is None:
            # The robot's current position, asked for now (a later goal replaces this one).
            self.get_logger().info(f"{source} received: reading the robot's position")
            if self._pending is not None:
                # Not silently lost: it gets an id and an answer.
                self._open(GoalEvent.REJECTED, now, f'{self._pending[0]} superseded by a '
                                                    "newer goal before the robot's position "
                                                    'was read')
            self._pending = (source, make)
            self._state.request(now)
            return
        odom, self._odom = self._odom, None
        self._pose_goal = None
        try:
            vertices, note = make(odom)
        except (SphereRobotError, ValueError) as exc:
            self._reject(source, str(exc))
            return
        if len(vertices) < 2:
            goal = self._accept(now)
            self._goals.apply(goal.goal_id, GoalEvent.SUCCEEDED, 'already at the goal')
            self._event(goal, GoalEvent.SUCCEEDED, 'already at the goal')
            self._publish_goal_status()
            self.get_logger().info(f'{source}: the robot is already at the goal; nothing to do')
            self._status = Status(OK, f'{source}: already at the goal', {})
            self._diag.publish()
            return
        goal = self._accept(now)
        if self._pose_goal is not None:
            self._track = PoseTrack(goal.goal_id, *self._pose_goal)
        # The header stamp names the goal: a restarted generator compares it with goal_status.
        self._pub.publish(xy_to_path(vertices, self._cfg.value.frame_id, goal.stamp_ns))
        self._publish_goal_status()
        self._counts['published'] += 1
        self._last_vertices = vertices
        text = (f'{source}: contact path of {len(vertices)} vertices, '
                f'{path_length(vertices):.3f} m published (goal {format_goal_id(goal.goal_id)})')
        if note:
            # Duplicates and zero-length segments: warn once, use the cleaned path.
            self.get_logger().warning(f'{source}: {note}')
            self._status = Status(WARN, f'{source}: {note}', {})
        else:
            self._status = Status(OK, text, {})
        self.get_logger().info(text)
        self._diag.publish()

    def _reject(self, source: str, reason: str) -> None:
        self._counts['rejected'] += 1
        self._open(GoalEvent.REJECTED, self._now_ns(), f'{source}: {reason}')
        self._last_error = f'{source} rejected: {reason}'
        self.get_logger().error(f'{self._last_error}; keeping the last good contact path')
        self._status = Status(ERROR, self._last_error, {})
        self._diag.publish()

    # --- goal lifecycle --------------------------------------------------------------------

    def _open(self, event: GoalEvent, now_ns: int, reason: str = '') -> GoalRecord:
        """Give a new goal its id and stamp, accepted or rejected; publish both topics."""
        goal = self._goals.add(now_ns, event, reason)
        self._last_goal = goal
        self._event(goal, event, reason)
        if event is GoalEvent.REJECTED:
            self._publish_goal_status()
        return goal

    def _accept(self, now_ns: int) -> GoalRecord:
        """Accept a new goal: every goal still open is superseded by it (latest wins)."""
        older = self._goals.active()
        goal = self._open(GoalEvent.ACCEPTED, now_ns)
        for old in older:
            reason = f'by {format_goal_id(goal.goal_id)}'
            if self._goals.apply(old.goal_id, GoalEvent.SUPERSEDED, reason) is not None:
                self._event(old, GoalEvent.SUPERSEDED, reason)
            if self._track is not None and self._track.goal_id == old.goal_id:
                self._end_track(f'superseded: {reason}')
        return goal

    def _event(self, goal: GoalRecord, event: GoalEvent, reason: str = '') -> None:
        self._events_pub.publish(String(data=format_event(goal.goal_id, event, reason)))

    def _publish_goal_status(self) -> None:
        records = self._goals.records()
        kept = {r.goal_id for r in records}
        self._attempts = {g: s for g, s in self._attempts.items() if g in kept}
        listed = []
        for record in records:
            listed.append(record)
            # A goal's corrective contact paths: listed under their stamps, the newest
            # ACCEPTED until the generator takes it, then as the goal.
            stamps = self._attempts.get(record.goal_id, [])
            for i, stamp in enumerate(stamps):
                waiting = (self._track is not None and self._track.goal_id == record.goal_id
                           and not self._track.taken and i == len(stamps) - 1)
                listed.append(replace(record, stamp_ns=stamp,
                                      status=_ACCEPTED if waiting else record.status))
        self._status_pub.publish(records_to_status_array(listed))

    # --- diagnostics -----------------------------------------------------------------------

    def _collect(self) -> Status:
        status = self._status
        now = self._now_ns()
        values: dict[str, Any] = dict(self._counts)
        waited = self._state.waited_s(now)
        values['odom_requests'] = self._state.requests
        values['odom_wait_s'] = waited
        if self._state.waiting and waited > self._cfg.value.odom_timeout_s:
            source = self._pending[0] if self._pending else 'goal'
            status = Status(WARN, f'{source} waiting {waited:.1f} s for odom', {})
        values['contact_path_vertices'] = (0 if self._last_vertices is None
                                           else len(self._last_vertices))
        values['contact_path_length_m'] = (0.0 if self._last_vertices is None
                                           else path_length(self._last_vertices))
        values['last_error'] = self._last_error
        values['pose_solve_evaluations'] = self._last_solve
        values.update(self._pose_values())
        goal = self._last_goal and self._goals.get(self._last_goal.goal_id)
        values['last_goal_id'] = format_goal_id(goal.goal_id) if goal else ''
        values['last_goal_status'] = STATUS_NAMES[goal.status] if goal else ''
        values['last_goal_reason'] = goal.reason if goal else ''
        return self.parameter_status(Status(status.level, status.message, values))

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds


def main(argv: list[str] | None = None) -> int:
    """Run the path_input node (``ros2 run ros_sphere_robot path_input``)."""
    return run_node(PathInputNode, argv)


if __name__ == '__main__':
    raise SystemExit(main())
