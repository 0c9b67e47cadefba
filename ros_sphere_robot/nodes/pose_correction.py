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
Closed-loop pose goals of path_input: the attitude check at the end of a pose goal's plan.

:class:`PoseCorrection` is a mixin of ``nodes.path_input_node.PathInputNode`` (the node owns
the goals, their status and ids, the goal's pose and the pose solver); :class:`PoseTrack` is
the pose goal whose end is checked. When the trajectory generator reports a pose goal's plan
``succeeded``, the node reads the robot's state once it has settled
(``pose_goal.settle_speed_mps``, at most ``pose_goal.settle_timeout_s``) and
:meth:`PoseCorrection._check_pose` compares the measured attitude with the goal's: within
``pose_goal.orientation_tolerance_rad`` the goal ends SUCCEEDED; above it a corrective
polyline is solved from the measured rest state and published as a new contact path of the
same goal, at most ``pose_goal.max_corrections`` times; when those are used up or the
corrections diverge (an error over twice the first check's) the goal is ABORTED with a WARN.
The node's docstring and docs/operation.md ("Pose goals") tell why and how ``goal_status``
shows it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ros_sphere_robot.adapters.paths import StampedPoses, xy_to_path
from ros_sphere_robot.core.errors import InvalidInputError, SphereRobotError
from ros_sphere_robot.core.goals import format_goal_id, GoalEvent
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.orientation import orientation_error, unit_quaternion
from ros_sphere_robot.core.paths import path_length
from ros_sphere_robot.nodes.diagnostics import OK, Status, WARN

__all__ = ['PoseTrack', 'PoseCorrection']

#: Corrections diverge when the attitude error grows past this times the first check's.
_DIVERGING = 2.0


@dataclass
class PoseTrack:
    """The pose goal whose end is checked: its goal, the stamps and errors of its attempts."""

    goal_id: bytes
    xy: np.ndarray                   # goal position (2,) [m]
    quaternion: np.ndarray           # goal attitude (x, y, z, w)
    stamps_ns: list[int] = field(default_factory=list)     # one per corrective contact path
    taken: bool = True               # the generator has taken the newest contact path
    checking: bool = False           # a state is asked for, to check the end
    check_since_ns: int = 0          # when the plan was reported ended [ns, node clock]
    attitude_errors: list[float] = field(default_factory=list)   # one per check [rad]
    position_errors: list[float] = field(default_factory=list)   # one per check [m]
    outcome: str = ''


class PoseCorrection:
    """
    Mixin of ``PathInputNode``: check a pose goal's end, correct it or end the goal.

    It uses the node's goal book (``_goals``), pose solver (``_solve_pose``), publishers,
    state request and diagnostics; the node calls :meth:`_check_pose` with the settled state,
    :meth:`_end_track` when a goal ends otherwise, and reports :meth:`_pose_values`.
    """

    def _check_pose(self, track: PoseTrack, odom: StampedPoses) -> None:
        """Compare the measured attitude with the goal's: end the goal, or correct it."""
        xy, quat = odom.xy[0], odom.quaternions[0]
        try:
            if not np.all(np.isfinite(xy)):
                raise InvalidInputError(f'position must be finite, got {xy.tolist()}')
            quat = unit_quaternion('quaternion', quat)
        except InvalidInputError as exc:
            # a malformed measurement checks nothing (a zero quaternion would have no attitude
            # error, a NaN position no miss); the robot is at rest at the plan's end
            reason = f'measured state not usable to check the pose: {exc}'
            self.get_logger().warning(f'goal {format_goal_id(track.goal_id)} aborted: {reason}')
            self._finish(track, GoalEvent.ABORTED, reason, Status(WARN, reason, {}))
            return
        error = orientation_error(quat, track.quaternion)
        miss = float(np.hypot(*(xy - track.xy)))
        first = track.attitude_errors[0] if track.attitude_errors else None
        track.attitude_errors.append(error)
        track.position_errors.append(miss)
        cfg = self._correction.value
        done = len(track.stamps_ns)
        said = (f'attitude error {error:.4f} rad, position error {miss * 1e3:.1f} mm after '
                f'{done} correction(s)')
        if error <= cfg.orientation_tolerance_rad:
            self.get_logger().info(f'goal {format_goal_id(track.goal_id)} reached: {said}')
            self._finish(track, GoalEvent.SUCCEEDED, said, Status(OK, f'pose goal: {said}', {}))
            return
        diverging = first is not None and error > _DIVERGING * first
        if done >= cfg.max_corrections or diverging:
            reason = (f'orientation tolerance not reached: {error:.4f} rad after {done} '
                      'corrections')
            why = (f'corrections diverging: {first:.4f} -> {error:.4f} rad, over '
                   f'{_DIVERGING:g} times the first' if diverging
                   else f'max_corrections = {cfg.max_corrections}')
            text = (f'{reason} ({why}; orientation_tolerance_rad = '
                    f'{cfg.orientation_tolerance_rad:g}; position error {miss * 1e3:.1f} mm)')
            self.get_logger().warning(f'goal {format_goal_id(track.goal_id)} aborted: {text}')
            self._finish(track, GoalEvent.ABORTED, reason, Status(WARN, text, {}))
            return
        try:
            # at the gimbal singularity the measured attitude has no rest state of its own
            start = SphereState.at_rest(float(xy[0]), float(xy[1]), quat)
            vertices = self._solve_pose(start, track.xy, track.quaternion)
        except (SphereRobotError, ValueError) as exc:
            reason = (f'orientation tolerance not reached: {error:.4f} rad after {done} '
                      f'corrections (corrective plan {done + 1} failed: {exc})')
            self.get_logger().warning(f'goal {format_goal_id(track.goal_id)} aborted: {reason}')
            self._finish(track, GoalEvent.ABORTED, reason, Status(WARN, reason, {}))
            return
        stamps = [r.stamp_ns for r in self._goals.records()]
        stamps += [t for ts in self._attempts.values() for t in ts]
        stamp = max([self._now_ns()] + [t + 1 for t in stamps])
        track.stamps_ns.append(stamp)
        track.taken = False
        self._attempts[track.goal_id] = track.stamps_ns
        # Its own stamp: the generator plans it once its entry is listed ACCEPTED.
        self._pub.publish(xy_to_path(vertices, self._cfg.value.frame_id, stamp))
        self._publish_goal_status()
        self._counts['corrections_published'] += 1
        self._last_vertices = vertices
        text = (f'goal {format_goal_id(track.goal_id)}: attitude error {error:.4f} rad > '
                f'{cfg.orientation_tolerance_rad:g} rad (position error {miss * 1e3:.1f} mm): '
                f'correction {done + 1} of {cfg.max_corrections}, contact path of '
                f'{len(vertices)} vertices, {path_length(vertices):.3f} m published')
        self.get_logger().info(text)
        self._status = Status(OK, text, {})
        self._diag.publish()

    def _finish(self, track: PoseTrack, event: GoalEvent, reason: str,
                status: Status) -> None:
        """End a checked pose goal with its verdict (goal_status, goal_events, diagnostics)."""
        record = self._goals.apply(track.goal_id, event, reason)
        if record is not None:
            self._last_goal = record
            self._event(record, event, reason)
        self._end_track(f'{event.value}: {reason}')
        self._publish_goal_status()
        self._status = status
        self._diag.publish()

    def _end_track(self, outcome: str) -> None:
        """Forget the pose goal in progress (kept for the diagnostics)."""
        track = self._track
        if track is None:
            return
        if track.checking and self._pending is None:
            self._state.cancel()
            self._settle_timer.cancel()
        track.outcome = outcome
        self._checked, self._track = track, None

    def _on_settle_timer(self) -> None:
        self._settle_timer.cancel()
        track = self._track
        if track is not None and track.checking and self._pending is None:
            self._state.request(self._now_ns())

    def _pose_values(self) -> dict[str, Any]:
        """Diagnostic values of the pose goal in progress (or the last one checked)."""
        track = self._track or self._checked
        if track is None:
            return {'pose_check': '', 'pose_corrections': 0, 'pose_attitude_errors_rad': '',
                    'pose_position_errors_m': '', 'pose_final_attitude_error_rad': '',
                    'pose_final_position_error_m': ''}
        if track is self._track:
            check = ('checking the end' if track.checking else
                     f'correction {len(track.stamps_ns)} running' if track.stamps_ns
                     else 'plan running')
        else:
            check = track.outcome
        final = track is self._checked and bool(track.attitude_errors)
        return {
            'pose_check': check, 'pose_corrections': len(track.stamps_ns),
            'pose_attitude_errors_rad': ', '.join(f'{e:.5f}' for e in track.attitude_errors),
            'pose_position_errors_m': ', '.join(f'{e:.5f}' for e in track.position_errors),
            'pose_final_attitude_error_rad': (f'{track.attitude_errors[-1]:.5f}' if final
                                              else ''),
            'pose_final_position_error_m': (f'{track.position_errors[-1]:.5f}' if final
                                            else '')}
