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
The monitor of a running stack: an rclpy node that sends goals and measures the run.

:class:`Monitor` joins the robot's namespace, records ``odom``, ``effort_cmd``,
``diagnostics``, the plans and ``goal_status``, sends goal paths and poses, waits for the
stack to be ready and for the robot to be at the goal, and measures the run into a
:class:`RunSummary` (what ``run_stack`` prints). The integration tests and the benchmarks use it
beside a :class:`~ros_sphere_robot.tools.run_stack.supervisor.Stack`. rclpy and the message
packages are imported when a monitor is made, not with this module.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import time
from typing import Any, Callable, Sequence, TYPE_CHECKING

if TYPE_CHECKING:
    from ros_sphere_robot.tools.run_stack.supervisor import Stack

__all__ = ['Monitor', 'PLANT_FAILURE_PREFIX', 'RunSummary']

#: How plant_sim's diagnostic message starts once its simulation has failed (blow-up, gimbal
#: singularity; level ERROR): the state is frozen from then on, until its ``reset`` service.
PLANT_FAILURE_PREFIX = 'simulation stopped'


@dataclass
class RunSummary:
    """
    What one run measured (printed by ``run_stack``).

    Attributes
    ----------
    reached : bool
        At the goal (within tolerance) and at rest before the timeout.
    duration_s : float
        From publishing the goal to the end of the run [s].
    distance_m : float
        Distance rolled by the shell centre (sum of odometry steps) [m].
    final_error_m : float
        Distance of the final position from the goal [m].
    final_orientation_error_rad : float
        Angle from the goal orientation (goal poses only; nan otherwise) [rad].
    peak_torque_nm : float
        Largest |tau1| or |tau2| commanded [N m].
    odom_rate_hz, effort_rate_hz : float
        Achieved message rates of odom and effort_cmd while running [Hz].
    plans : int
        Planned trajectories received.
    diagnostics : dict
        Latest ``{status name: (level, message)}``.
    bag : str
        Bag directory ('' without recording).
    stopped_cleanly : bool
        Every process exited 0 after SIGINT.

    """

    reached: bool = False
    duration_s: float = math.nan
    distance_m: float = 0.0
    final_error_m: float = math.nan
    final_orientation_error_rad: float = math.nan
    peak_torque_nm: float = 0.0
    odom_rate_hz: float = math.nan
    effort_rate_hz: float = math.nan
    plans: int = 0
    diagnostics: dict[str, tuple[int, str]] = field(default_factory=dict)
    bag: str = ''
    stopped_cleanly: bool = False

    def lines(self) -> list[str]:
        """Return the summary as printable lines."""
        out = [f'goal reached and at rest: {"yes" if self.reached else "NO"} '
               f'({self.duration_s:.1f} s after the goal was sent, {self.plans} plan(s))',
               f'distance rolled: {self.distance_m:.3f} m',
               f'final position error: {self.final_error_m * 1e3:.1f} mm']
        if math.isfinite(self.final_orientation_error_rad):
            out.append(f'final orientation error: '
                       f'{math.degrees(self.final_orientation_error_rad):.2f} deg')
        out += [f'peak torque: {self.peak_torque_nm:.3f} N m',
                f'achieved rates: odom {self.odom_rate_hz:.1f} Hz, effort_cmd '
                f'{self.effort_rate_hz:.1f} Hz',
                f'bag: {self.bag or "(not recorded)"}',
                f'stopped cleanly: {"yes" if self.stopped_cleanly else "NO"}']
        return out


class Monitor:
    """
    An rclpy node in the robot's namespace: sends goals, measures odom, torques, diagnostics.

    Parameters
    ----------
    namespace : str
        Robot namespace.
    context : rclpy.context.Context, optional
        Context to use (default: a new one, initialised here, shut down by :meth:`close`).
    name : str
        Node name.
    share : Monitor, optional
        Another monitor whose context and executor this one joins (one spin serves both).

    """

    def __init__(self, namespace: str, context: Any = None, name: str = 'run_stack',
                 share: Monitor | None = None) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.experimental import EventsExecutor
        from rclpy.node import Node
        from rclpy.task import Future

        from action_msgs.msg import GoalStatusArray
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry, Path
        from std_msgs.msg import Float64MultiArray
        from trajectory_msgs.msg import JointTrajectory

        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from ros_sphere_robot.adapters.qos import (DIAGNOSTICS_QOS, GOAL_STATUS_QOS, INPUT_QOS,
                                                   LATCHED_QOS)

        if share is not None:
            context = share.context
        self._own_context = context is None
        if context is None:
            context = Context()
            rclpy.init(context=context)
        self.context = context
        self.namespace = '/' + namespace.strip('/')
        self.node = Node(name, namespace=self.namespace, context=context)
        self._own_executor = share is None
        # The events executor and raw odom / effort_cmd (adapters.wire): the monitor shares
        # the machine's two cores with the stack it measures, so it takes little of them.
        self.executor = (EventsExecutor(context=context) if share is None
                         else share.executor)
        self._never = Future()
        self.executor.add_node(self.node)
        self.odom: list[tuple[float, float, float, tuple[float, ...], float]] = []
        self.odom_stamps: list[float] = []
        self.effort: list[tuple[float, float, float]] = []
        self.diagnostics: dict[str, Any] = {}
        self.diag_log: list[Any] = []
        self.diag_stamps: list[int] = []   # [ns] the header stamp of each diag_log entry
        #: ``'<status name>: <message>'`` of the plant's first simulation-failure diagnostic.
        self.plant_failure: str | None = None
        self.plans: list[Any] = []
        self.contact_paths: list[Any] = []
        n = self.node
        # Deep queues: a monitor starved of CPU for a moment catches up instead of losing
        # messages (reliable, keep_last; compatible with the publishers' profiles).
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        n.create_subscription(Odometry, 'odom', self._on_odom, deep, raw=True)
        n.create_subscription(Float64MultiArray, 'effort_cmd', self._on_effort, deep, raw=True)
        n.create_subscription(DiagnosticArray, 'diagnostics', self._on_diag, DIAGNOSTICS_QOS)
        n.create_subscription(JointTrajectory, 'planned_trajectory', self.plans.append,
                              LATCHED_QOS)
        n.create_subscription(Path, 'contact_path', self.contact_paths.append, LATCHED_QOS)
        #: path_input's latched ``goal_status`` arrays, as received (newest last).
        self.goal_status: list[Any] = []
        n.create_subscription(GoalStatusArray, 'goal_status', self.goal_status.append,
                              GOAL_STATUS_QOS)
        self.path_pub = n.create_publisher(Path, 'goal_path', INPUT_QOS)
        self.pose_pub = n.create_publisher(PoseStamped, 'goal_pose', INPUT_QOS)
        self._pose_type = PoseStamped

    # --- measurement -------------------------------------------------------------------

    def _on_odom(self, data: bytes) -> None:
        from ros_sphere_robot.adapters.wire import decode_odometry
        stamp_ns, _, _, pose, twist = decode_odometry(data)
        vx, vy, vz = twist[:3]
        self.odom.append((time.monotonic(), pose[0], pose[1], tuple(pose[3:7]),
                          math.sqrt(vx * vx + vy * vy + vz * vz)))
        self.odom_stamps.append(stamp_ns * 1e-9)

    def _on_effort(self, data: bytes) -> None:
        from ros_sphere_robot.adapters.wire import decode_effort
        from ros_sphere_robot.core.errors import SphereRobotError
        try:
            tau = decode_effort(data)
        except SphereRobotError:
            return                         # not the stack's command: nothing to measure
        self.effort.append((time.monotonic(), float(tau[0]), float(tau[1])))

    def _on_diag(self, msg: Any) -> None:
        from ros_sphere_robot.adapters.diagnostics import ERROR
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        for status in msg.status:
            self.diagnostics[status.name] = status
            self.diag_log.append(status)
            self.diag_stamps.append(stamp_ns)
            if (self.plant_failure is None and 'plant_sim' in status.name
                    and int.from_bytes(status.level, 'little') == ERROR
                    and status.message.startswith(PLANT_FAILURE_PREFIX)):
                self.plant_failure = f'{status.name}: {status.message}'

    def status_after(self, node: str, timeout_s: float, after_ns: int | None = None,
                     stack: Stack | None = None) -> Any:
        """
        Return the first status of ``<namespace>/<node>`` published after ``after_ns``.

        ``after_ns`` is on the publishing node's clock (default: the system clock now, the
        clock of a node on wall time, which a plant publishing ``/clock`` is). A status
        already in flight at the call is older than the call: only the array stamp tells.
        None when none came within ``timeout_s`` of wall time or a process of ``stack`` died.
        """
        if after_ns is None:
            after_ns = time.time_ns()
        prefix = f'{self.namespace}/{node}'
        seen = 0

        def found() -> Any:
            nonlocal seen
            for i in range(seen, len(self.diag_log)):
                if self.diag_stamps[i] > after_ns and self.diag_log[i].name.startswith(prefix):
                    return self.diag_log[i]
            seen = len(self.diag_log)
            return None
        self.spin_until(lambda: found() is not None or bool(stack and stack.dead()), timeout_s)
        return found()

    def lockstep_timeouts(self, stack: Stack | None = None,
                          timeout_s: float = 900.0) -> int | None:
        """
        Return the plant's ``lockstep_timeouts`` from a status published after this call.

        Steps the plant took without the controller's command once commands had come, each
        one a break of the sampled-data loop. None when ``stack`` is not in lockstep; raises
        ``TimeoutError`` when no plant status comes within ``timeout_s`` of wall time.
        """
        from ros_sphere_robot.adapters.diagnostics import values_from_status
        if stack is not None and not stack.lockstep:
            return None
        status = self.status_after('plant_sim', timeout_s, stack=stack)
        if status is None:
            raise TimeoutError(f'no plant_sim status in {self.namespace}')
        return int(values_from_status(status)['lockstep_timeouts'])

    def spin_on_stack_clock(self, cond: Callable[[], bool], sim_s: float,
                            stack: Stack | None = None, wall_cap_s: float = 900.0) -> bool:
        """
        Spin until ``cond()``, a process of ``stack`` dies, or the stack's clock advanced.

        The deadline is ``sim_s`` on the stack's clock (odom stamps): a loaded machine slows a
        lockstep stack down, which must not end a wait (``wall_cap_s`` only ends a stack that
        stopped altogether). Returns ``cond()``.
        """
        t0 = self.odom_stamps[-1]
        self.spin_until(lambda: cond() or bool(stack and stack.dead())
                        or self.odom_stamps[-1] >= t0 + sim_s, wall_cap_s)
        return cond()

    def pose_verdict(self, since_index: int) -> Any:
        """
        Return path_input's verdict on the goal pose sent at ``diag_log[since_index]``.

        Its status (``pose goal: ...`` when SUCCEEDED, ``... orientation tolerance not
        reached ...`` with a WARN when ABORTED), or None yet. Only a verdict after that goal's
        acceptance counts: the periodic status repeats the last one, the previous goal's too.
        """
        accepted = False
        for st in self.diag_log[since_index:]:
            if 'path_input' not in st.name:
                continue
            if st.message.startswith('goal_pose: contact path'):
                accepted = True
            elif accepted and (st.message.startswith('pose goal:')
                               or 'orientation tolerance not reached' in st.message):
                return st
        return None

    def goal_statuses(self) -> dict[int, int]:
        """
        Return ``{goal stamp [ns]: status}`` of the latest ``goal_status`` (empty if none).

        The status codes are ``action_msgs/GoalStatus``'s (1 accepted, 2 executing, 4
        succeeded, 5 canceled, 6 aborted); the stamp of a goal is the header stamp of its
        contact path.
        """
        if not self.goal_status:
            return {}
        from ros_sphere_robot.adapters.goal_status import status_array_to_records
        return {r.stamp_ns: r.status for r in status_array_to_records(self.goal_status[-1])}

    def set_parameters(self, node: str, values: dict[str, Any],
                       timeout_s: float = 60.0) -> list[Any]:
        """
        Set parameters of ``<namespace>/<node>`` through its ``set_parameters`` service.

        Returns the ``SetParametersResult`` of each (``successful``, ``reason``); raises
        ``TimeoutError`` when the service or its answer does not come within ``timeout_s``.
        """
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        client = self.node.create_client(SetParameters,
                                         f'{self.namespace}/{node}/set_parameters')
        try:
            if not self.spin_until(client.service_is_ready, timeout_s):
                raise TimeoutError(f'{self.namespace}/{node}/set_parameters not available')
            future = client.call_async(SetParameters.Request(parameters=[
                Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]))
            if not self.spin_until(future.done, timeout_s):
                raise TimeoutError(f'{self.namespace}/{node}/set_parameters did not answer')
            return list(future.result().results)
        finally:
            self.node.destroy_client(client)

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for ``seconds``."""
        self.spin_until(lambda: False, seconds)

    def spin_until(self, cond: Callable[[], bool], timeout_s: float) -> bool:
        """Process callbacks until ``cond()`` or the timeout; return ``cond()``."""
        end = time.monotonic() + timeout_s
        while True:
            if cond():
                return True
            left = end - time.monotonic()
            if left <= 0.0:
                return False
            self.executor.spin_until_future_complete(self._never, timeout_sec=min(0.01, left))

    def position(self) -> tuple[float, float] | None:
        """Return the latest measured position, if any."""
        return (self.odom[-1][1], self.odom[-1][2]) if self.odom else None

    def wait_ready(self, n_odom_subscribers: int, timeout_s: float = 90.0,
                   stack: Stack | None = None) -> bool:
        """
        Wait until odometry flows and each node of the stack subscribes to its input.

        Readiness is by node: ``path_input`` on ``goal_path`` and ``goal_pose``,
        ``trajectory_generator`` on ``contact_path``, ``fat_controller`` on ``joint_states``
        (its odom is polled, by a hidden node of its own; counts of subscribers would be met
        by the recorder, which subscribes to every topic it sees). ``n_odom_subscribers`` is
        the least number of ``odom`` subscribers: the controller, this monitor and the
        recorder when recording. With a controller in the stack, its ``effort_cmd`` must flow
        too: the loop is closed. (In lockstep the plant's first state can reach a controller
        still discovering it and be lost; the plant then waits ``lockstep_timeout_s`` before
        it steps on, and a goal sent meanwhile waits as long for the robot's state.) Returns
        False at once when a process of ``stack`` dies or the plant reports a simulation
        failure.
        """
        wanted = {'goal_path': 'path_input', 'goal_pose': 'path_input',
                  'contact_path': 'trajectory_generator', 'joint_states': 'fat_controller'}
        if stack is not None:
            wanted = {t: n for t, n in wanted.items() if n in stack.executables}
        closed = stack is None or 'fat_controller' in stack.executables

        def subscribed(topic: str, node: str) -> bool:
            infos = self.node.get_subscriptions_info_by_topic(f'{self.namespace}/{topic}')
            return any(i.node_name == node for i in infos)

        def ready() -> bool:
            if stack is not None and stack.dead() or self.plant_failure is not None:
                return True
            return (bool(self.odom) and (bool(self.effort) or not closed)
                    and self.path_pub.get_subscription_count() > 0
                    and self.node.count_subscribers(self.namespace + '/odom')
                    >= n_odom_subscribers
                    and all(subscribed(t, n) for t, n in wanted.items()))
        return (self.spin_until(ready, timeout_s) and not (stack and stack.dead())
                and self.plant_failure is None)

    # --- goals -------------------------------------------------------------------------

    def send_path(self, points: Sequence[Sequence[float]], frame_id: str = 'odom') -> None:
        """Publish a goal path (list of (x, y)) on ``goal_path``."""
        from ros_sphere_robot.adapters.paths import xy_to_path
        self.path_pub.publish(xy_to_path(list(points), frame_id,
                                         self.node.get_clock().now().nanoseconds))

    def deliver(self, send: Callable[[], None], tries: int = 3, wait_s: float = 3.0) -> int:
        """
        Send a goal until path_input answers it; return the number of sends (0: no answer).

        path_input answers every goal at once with a diagnostic (contact path published,
        refused, or already there). A goal published the instant the publisher matched can
        still be lost while the reader has not matched the writer yet (volatile QoS keeps no
        history for it), so an unanswered goal is sent again after ``wait_s``.
        """
        for attempt in range(1, tries + 1):
            n0 = len(self.diag_log)
            send()

            def answered() -> bool:
                return any('path_input' in st.name and (
                    'contact path' in st.message or 'rejected' in st.message
                    or 'already at the goal' in st.message) for st in self.diag_log[n0:])
            if self.spin_until(answered, wait_s):
                return attempt
        return 0

    def send_pose(self, xy: Sequence[float], quaternion: Sequence[float],
                  frame_id: str = 'odom') -> None:
        """Publish a goal pose (position (x, y), shell orientation x, y, z, w)."""
        msg = self._pose_type()
        msg.header.frame_id = frame_id
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y = float(xy[0]), float(xy[1])
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in quaternion)
        self.pose_pub.publish(msg)

    def at_goal(self, goal_xy: Sequence[float], tolerance_m: float, rest_speed_mps: float,
                hold_s: float, after: float, goal_quaternion: Sequence[float] | None = None,
                orientation_tolerance_rad: float = math.inf) -> bool:
        """
        Return whether the robot stayed at the goal and at rest for ``hold_s``.

        ``hold_s`` is in seconds of the stack's clock (odom stamps); only odometry received
        since the monotonic time ``after`` counts. With ``goal_quaternion`` (a goal pose) the
        shell's orientation must also be within ``orientation_tolerance_rad`` of it.
        """
        if not self.odom:
            return False
        from ros_sphere_robot.core.orientation import orientation_error
        t_end = self.odom_stamps[-1]
        for (arrival, x, y, q, speed), t in zip(reversed(self.odom),
                                                reversed(self.odom_stamps)):
            if arrival < after or math.hypot(x - goal_xy[0], y - goal_xy[1]) > tolerance_m \
                    or speed > rest_speed_mps:
                return False
            if goal_quaternion is not None \
                    and orientation_error(q, goal_quaternion) > orientation_tolerance_rad:
                return False
            if t <= t_end - hold_s:
                return True
        return False

    def summary(self, goal_xy: Sequence[float], since: float,
                goal_quaternion: Sequence[float] | None = None) -> RunSummary:
        """
        Measure the run since ``since`` (monotonic time of sending the goal).

        Rates are per second of the stack's clock: odom from its stamps, effort_cmd from its
        arrival times mapped onto that clock through the odom arrivals.
        """
        odom = [o for o in self.odom if o[0] >= since]
        s = RunSummary(plans=len(self.plans))
        if odom:
            s.distance_m = sum(math.hypot(b[1] - a[1], b[2] - a[2])
                               for a, b in zip(odom, odom[1:]))
            s.final_error_m = math.hypot(odom[-1][1] - goal_xy[0], odom[-1][2] - goal_xy[1])
            stamps = self.odom_stamps[len(self.odom) - len(odom):]
            s.duration_s = stamps[-1] - stamps[0]
            if len(stamps) > 1 and stamps[-1] > stamps[0]:
                s.odom_rate_hz = (len(stamps) - 1) / (stamps[-1] - stamps[0])
            if goal_quaternion is not None:
                from ros_sphere_robot.core.orientation import orientation_error
                s.final_orientation_error_rad = orientation_error(odom[-1][3], goal_quaternion)
        effort = [e for e in self.effort if e[0] >= since]
        if effort:
            s.peak_torque_nm = max(max(abs(e[1]), abs(e[2])) for e in effort)
        if len(effort) > 1 and len(self.odom) > 1:
            # effort_cmd has no stamp: map its arrival times onto the stack's clock through the
            # odom arrivals and stamps (a machine that runs the simulated clock slower than
            # real_time_factor would otherwise show as a low command rate).
            import numpy as np
            clock = np.interp([e[0] for e in effort], [o[0] for o in self.odom],
                              self.odom_stamps)
            if clock[-1] > clock[0]:
                s.effort_rate_hz = (len(effort) - 1) / float(clock[-1] - clock[0])
        s.diagnostics = {name: (int.from_bytes(st.level, 'little'), st.message)
                         for name, st in self.diagnostics.items()}
        return s

    def close(self) -> None:
        """Destroy the node (and the context if it was created here)."""
        import rclpy
        if self._own_executor:
            self.executor.shutdown()
        else:
            self.executor.remove_node(self.node)
        self.node.destroy_node()
        if self._own_context:
            rclpy.try_shutdown(context=self.context)
