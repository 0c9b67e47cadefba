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
``offline_run``: the whole pipeline in-process, faster than real time, written to a bag.

Goal path -> contact path (the path-input pipeline, ``core.paths.prepare_path``) -> plan
(``core.reference.plan_polyline``, sampled like the trajectory generator) -> the planned
trajectory messages -> the reference the controller node rebuilds from them
(``adapters.trajectory.messages_to_trajectory``) -> the closed loop of controller and plant
(``core.harness.ClosedLoop``, 200 Hz control, 1 kHz plant). Every message the live stack
publishes is built with the same adapters and written with the recorder's writer, so the bag
has the same topics, types, schemas, QoS metadata and type hashes as a recording of a live run
(``bag_report`` and ``mcap_player`` treat both alike):

========================== ========================================= =================
topic (under --namespace)   content                                   rate / time
========================== ========================================= =================
goal_path                   the goal points                           once, t = 0
contact_path                polyline from the start to the goal        once, latched
planned_trajectory          pendulum q, q_dot, q_ddot, tau_ff          once, latched
planned_shell_trajectory    centre, orientation, twists (floor axes)   once, latched
planned_path                planned centre path (20 Hz samples)        once, latched
odom, joint_states          measured state; applied torque             200 Hz
effort_cmd                  controller torque                          200 Hz
markers                     robot markers (and the planned path once)  20 Hz
diagnostics                 status of the offline run                  1 Hz
/clock                      simulated time                             200 Hz
========================== ========================================= =================

The models, gains, limits and perturbations are those of the installed node configs
(``config/*.yaml``, as the live stack starts with; ``--params-file`` for others).

Times are simulated: stamps and log times start at 0, when the goal is given and the plan is
published (its motion starts the generator's ``start_delay_s`` later, as live),
so a run is deterministic (``--seed`` seeds the measurement noise) and its bag is the same
every time.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import math
from pathlib import Path
import sys
import time
from typing import Any, Sequence

import numpy as np
from rclpy.serialization import serialize_message

from ros_sphere_robot.adapters.diagnostics import array_to_msg, OK, status_to_msg
from ros_sphere_robot.adapters.markers import markers_from_state
from ros_sphere_robot.adapters.paths import ns_to_stamp, xy_to_path
from ros_sphere_robot.adapters.qos import (CLOCK_QOS, COMMAND_QOS, DIAGNOSTICS_QOS, LATCHED_QOS,
                                           MARKERS_QOS, STATE_QOS)
from ros_sphere_robot.adapters.recording import qos_from_rclpy
from ros_sphere_robot.adapters.state import (effort_to_msg, joint_state_from_state,
                                             odometry_from_state)
from ros_sphere_robot.adapters.trajectory import (messages_to_trajectory, path_marker,
                                                  trajectory_to_joint_trajectory,
                                                  trajectory_to_path,
                                                  trajectory_to_shell_trajectory)
from ros_sphere_robot.bag import BagInfo, BagWriter, new_bag_dir
from ros_sphere_robot.core.controller import ControllerParams
from ros_sphere_robot.core.errors import SphereRobotError
from ros_sphere_robot.core.harness import ClosedLoop
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.parameters import from_flat
from ros_sphere_robot.core.paths import PathLimits, prepare_path
from ros_sphere_robot.core.perturbations import Perturbations
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline, ReferenceOptions
from ros_sphere_robot.core.schedule import TrajectorySchedule
from ros_sphere_robot.params.trajectory_generator import GeneratorParams

from rosgraph_msgs.msg import Clock
import yaml

__all__ = ['OfflineResult', 'StackSettings', 'load_settings', 'run_offline', 'main']

_NS = 1_000_000_000
_TOPICS = {
    'goal_path': ('nav_msgs/msg/Path', LATCHED_QOS),
    'contact_path': ('nav_msgs/msg/Path', LATCHED_QOS),
    'planned_trajectory': ('trajectory_msgs/msg/JointTrajectory', LATCHED_QOS),
    'planned_shell_trajectory': ('trajectory_msgs/msg/MultiDOFJointTrajectory', LATCHED_QOS),
    'planned_path': ('nav_msgs/msg/Path', LATCHED_QOS),
    'odom': ('nav_msgs/msg/Odometry', STATE_QOS),
    'joint_states': ('sensor_msgs/msg/JointState', STATE_QOS),
    'effort_cmd': ('std_msgs/msg/Float64MultiArray', COMMAND_QOS),
    'markers': ('visualization_msgs/msg/MarkerArray', MARKERS_QOS),
    'diagnostics': ('diagnostic_msgs/msg/DiagnosticArray', DIAGNOSTICS_QOS),
}


@dataclass(frozen=True)
class OfflineResult:
    """
    Outcome of one offline run.

    Attributes
    ----------
    bag : BagInfo
        The written bag.
    final_position : tuple of float
        Shell centre (x, y) at the end [m] (true state).
    goal : tuple of float
        Last vertex of the contact path [m].
    plan_start_s, plan_duration_s, simulated_s, wall_s : float
        Start and duration of the planned motion (the plan's messages are stamped 0 and rest
        until ``plan_start_s``), simulated span and wall time of the run [s].

    """

    bag: BagInfo
    final_position: tuple[float, float]
    goal: tuple[float, float]
    plan_start_s: float
    plan_duration_s: float
    simulated_s: float
    wall_s: float

    @property
    def final_error_m(self) -> float:
        """Distance from the final centre position to the goal [m]."""
        return math.hypot(self.final_position[0] - self.goal[0],
                          self.final_position[1] - self.goal[1])

    @property
    def real_time_factor(self) -> float:
        """Return the simulated seconds per wall second."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else math.inf


@dataclass(frozen=True)
class StackSettings:
    """
    The settings of the live stack that shape a run, read from the nodes' YAML files.

    Attributes
    ----------
    robot : SphereParams
        The planner's model (trajectory_generator ``robot.*``).
    plant : SphereParams
        The simulated robot (plant_sim ``robot.*``).
    perturbations : Perturbations
        Plant perturbations and measurement noise (plant_sim ``perturbation.*``).
    controller : ControllerParams
        Gains and the controller's model (fat_controller ``controller.*``).
    limits : PlanLimits
        Planner limits (trajectory_generator ``limits.*``).
    options : ReferenceOptions
        Reference options, the swing shape among them (trajectory_generator ``reference.*``).
    path : PathLimits
        Goal-path limits (path_input ``limits.*``).
    start_delay_s, sample_rate_hz : float
        trajectory_generator ``start_delay_s`` and ``sample_rate_hz``.

    """

    robot: SphereParams = SphereParams()
    plant: SphereParams = SphereParams()
    perturbations: Perturbations = Perturbations()
    controller: ControllerParams = ControllerParams()
    limits: PlanLimits = PlanLimits()
    options: ReferenceOptions = ReferenceOptions()
    path: PathLimits = PathLimits()
    start_delay_s: float = GeneratorParams().start_delay_s
    sample_rate_hz: float = GeneratorParams().sample_rate_hz


def _flatten(data: Any, prefix: str = '') -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in (data or {}).items():
        if isinstance(value, dict):
            out.update(_flatten(value, f'{prefix}{key}.'))
        else:
            out[f'{prefix}{key}'] = value
    return out


def _node_params(files: Sequence[Path], node: str) -> dict[str, Any]:
    """Merge the ``ros__parameters`` of ``node`` (``/**/node``, ``node``, ``/**``) in order."""
    merged: dict[str, Any] = {}
    for file in files:
        data = yaml.safe_load(Path(file).read_text()) or {}
        for key, section in data.items():
            name = str(key).rsplit('/', 1)[-1]
            if name in (node, '**') and isinstance(section, dict):
                merged.update(_flatten(section.get('ros__parameters', {})))
    return merged


def load_settings(files: Sequence[str | Path] | None = None) -> StackSettings:
    """
    Read :class:`StackSettings` from parameter YAML files (default: the installed configs).

    Parameters
    ----------
    files : sequence of path, optional
        ``ros__parameters`` files, later ones overriding earlier ones. Default: the installed
        ``share/ros_sphere_robot/config/{plant_sim,fat_controller,trajectory_generator,
        path_input}.yaml``, the files the live stack starts with.

    Returns
    -------
    StackSettings

    Raises
    ------
    ParameterError
        A value is out of range or of the wrong type.

    """
    if files is None:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory('ros_sphere_robot')) / 'config'
        files = [share / f'{n}.yaml' for n in ('plant_sim', 'fat_controller',
                                               'trajectory_generator', 'path_input')]
        files = [f for f in files if f.is_file()]
    paths = [Path(f) for f in files]
    gen = _node_params(paths, 'trajectory_generator')
    plant = _node_params(paths, 'plant_sim')
    ctrl = _node_params(paths, 'fat_controller')
    path_input = _node_params(paths, 'path_input')
    generator = from_flat(GeneratorParams, gen)
    return StackSettings(robot=from_flat(SphereParams, gen, 'robot.'),
                         plant=from_flat(SphereParams, plant, 'robot.'),
                         perturbations=from_flat(Perturbations, plant, 'perturbation.'),
                         controller=from_flat(ControllerParams, ctrl, 'controller.'),
                         limits=from_flat(PlanLimits, gen, 'limits.'),
                         options=from_flat(ReferenceOptions, gen, 'reference.'),
                         path=from_flat(PathLimits, path_input, 'limits.'),
                         start_delay_s=generator.start_delay_s,
                         sample_rate_hz=generator.sample_rate_hz)


def run_offline(goal_xy: Any, bag_dir: str | Path, namespace: str = '/robot1',
                settings: StackSettings | None = None, settle_s: float = 3.0, seed: int = 0,
                frame_id: str = 'odom') -> OfflineResult:
    """
    Run goal path -> contact path -> plan -> controller + plant and write the bag.

    Parameters
    ----------
    goal_xy : array_like, shape (N, 2)
        Goal points [m] in the floor frame; the robot starts at rest at the origin (which is
        prepended to the goal path when it does not start there).
    bag_dir : str or Path
        Bag directory to create (must not hold a bag).
    namespace : str
        Robot namespace of the topics.
    settings : StackSettings, optional
        Models, limits, gains, perturbations (default: the defaults of the dataclasses; pass
        :func:`load_settings` for those of the installed configs, as the CLI does).
    settle_s : float
        Simulated time after the end of the plan [s].
    seed : int
        Seed of the measurement noise.
    frame_id : str
        Floor frame.

    Returns
    -------
    OfflineResult

    Raises
    ------
    PathError, UnreachableError, SimulationError
        From the pipeline (bad goal, unplannable path, blow-up).

    """
    wall0 = time.perf_counter()
    cfg = settings or StackSettings()
    robot, limits = cfg.robot, cfg.limits
    start_delay_s, sample_rate_hz = cfg.start_delay_s, cfg.sample_rate_hz
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    radius = cfg.plant.shell_radius
    goal = np.asarray(goal_xy, dtype=float).reshape(-1, 2)
    start = SphereState.at_rest(0.0, 0.0)
    if np.linalg.norm(goal[0] - start.position[:2]) > 1e-9:
        # A goal path starts where it was made: here, at the robot.
        goal = np.vstack([start.position[:2], goal])
    vertices = prepare_path(start.position, goal, cfg.path).vertices
    traj = plan_polyline(start, vertices, robot, limits, cfg.options)
    # As the trajectory generator publishes a plan made at t = 0: stamped 0, sampled from 0
    # by its schedule, at rest until the motion starts start_delay_s later.
    schedule = TrajectorySchedule([(int(round(start_delay_s * 1e9)), traj)])
    samples = schedule.sample(0, sample_rate_hz)
    msgs = {
        'goal_path': xy_to_path(goal, frame_id, 0),
        'contact_path': xy_to_path(vertices, frame_id, 0),
        'planned_trajectory': trajectory_to_joint_trajectory(samples, 0, frame_id),
        'planned_shell_trajectory': trajectory_to_shell_trajectory(samples, 0, radius,
                                                                   frame_id),
    }
    coarse = schedule.sample(0, 20.0)
    msgs['planned_path'] = trajectory_to_path(coarse, 0, radius, frame_id)
    # The controller follows what the messages carry, as the controller node does.
    reference, _ = messages_to_trajectory(msgs['planned_trajectory'],
                                          msgs['planned_shell_trajectory'])
    loop = ClosedLoop(reference, cfg.plant, controller_params=cfg.controller,
                      perturbations=cfg.perturbations, seed=seed)
    writer = BagWriter(bag_dir, custom_data={'source': 'offline_run', 'seed': str(seed)})
    try:
        ch = {name: writer.add_topic(f'{ns}/{name}', typ, [qos_from_rclpy(qos)])
              for name, (typ, qos) in _TOPICS.items()}
        clock_ch = writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock',
                                    [qos_from_rclpy(CLOCK_QOS)])
        for name, t_ns in (('goal_path', 0), ('contact_path', 100), ('planned_trajectory', 200),
                           ('planned_shell_trajectory', 300), ('planned_path', 400)):
            writer.write(ch[name], serialize_message(msgs[name]), t_ns)
        writer.write(ch['markers'], serialize_message(
            path_marker(coarse.position, 0, frame_id, z=0.0)), 500)
        t_end = start_delay_s + traj.duration + settle_s
        n_steps = int(math.floor(t_end * 200.0 + 1e-9)) + 1
        last_tau = np.zeros(2)
        state = None
        next_diag_ns = 0
        for k in range(n_steps):
            t, state, measured, tau, _, _ = loop.step()
            t_ns = int(round(t * _NS))
            stamp = ns_to_stamp(t_ns)
            clock = Clock()
            clock.clock = stamp
            writer.write(clock_ch, serialize_message(clock), t_ns)
            meas = SphereState.from_array(measured)
            writer.write(ch['odom'], serialize_message(
                odometry_from_state(meas, stamp, radius, frame_id)), t_ns + 1000)
            writer.write(ch['joint_states'], serialize_message(
                joint_state_from_state(meas, last_tau, stamp)), t_ns + 2000)
            writer.write(ch['effort_cmd'], serialize_message(effort_to_msg(tau)), t_ns + 3000)
            last_tau = np.asarray(tau, dtype=float)
            if k % 10 == 0:
                writer.write(ch['markers'], serialize_message(markers_from_state(
                    SphereState.from_array(state), cfg.plant, stamp, frame_id)), t_ns + 4000)
            if t_ns >= next_diag_ns:
                next_diag_ns += _NS
                status = status_to_msg(f'{ns}/offline_run: closed loop', OK, 'running', {
                    't_s': t, 'tracking_error_m': float(np.hypot(
                        *(state[0:2] - reference.sample(t).position[:2])))}, ns.strip('/'))
                writer.write(ch['diagnostics'], serialize_message(
                    array_to_msg(stamp, [status])), t_ns + 5000)
    finally:
        info = writer.close()
    return OfflineResult(bag=info, final_position=(float(state[0]), float(state[1])),
                         goal=(float(vertices[-1][0]), float(vertices[-1][1])),
                         plan_start_s=start_delay_s, plan_duration_s=float(traj.duration),
                         simulated_s=float(t_end), wall_s=time.perf_counter() - wall0)


def _points(text: Sequence[str]) -> np.ndarray:
    pts = []
    for item in text:
        x, sep, y = item.partition(',')
        if not sep:
            raise SystemExit(f'offline_run: a goal point is X,Y; got {item!r}')
        pts.append([float(x), float(y)])
    return np.asarray(pts)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the pipeline offline for one goal path and write its bag."""
    parser = argparse.ArgumentParser(
        prog='offline_run', description=__doc__.strip().split('\n\n')[0],
        epilog='Example: offline_run 1,0 1,1 -d bags --namespace /robot1 && '
               'bag_report bags/offline_*',
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('goal', nargs='+', help='goal points X,Y [m] (the robot starts at 0,0)')
    parser.add_argument('-o', '--output', help='exact bag directory to create')
    parser.add_argument('-d', '--output-dir', default='.',
                        help='directory for a new time-stamped bag (default .)')
    parser.add_argument('--namespace', default='/robot1', help='robot namespace (/robot1)')
    parser.add_argument('--settle', type=float, default=3.0,
                        help='simulated seconds after the plan ends (3)')
    parser.add_argument('--seed', type=int, default=0, help='measurement-noise seed (0)')
    parser.add_argument('--params-file', action='append', default=None,
                        help='node parameter YAML (repeatable; default: the installed '
                             'config/plant_sim, fat_controller, trajectory_generator.yaml)')
    parser.add_argument('--defaults', action='store_true',
                        help='use the dataclass defaults instead of any config file')
    args = parser.parse_args(None if argv is None else list(argv)[1:])
    try:
        settings = StackSettings() if args.defaults else load_settings(args.params_file)
        bag = Path(args.output) if args.output else new_bag_dir(args.output_dir, 'offline')
        result = run_offline(_points(args.goal), bag, args.namespace, settings,
                             settle_s=args.settle, seed=args.seed)
    except (SphereRobotError, ValueError) as exc:
        print(f'offline_run: {exc}', file=sys.stderr)
        return 1
    print(f'wrote {result.bag.path}: {result.bag.message_count} messages, '
          f'{result.simulated_s:.2f} s simulated in {result.wall_s:.2f} s '
          f'({result.real_time_factor:.1f}x real time); final error '
          f'{result.final_error_m * 1000:.1f} mm')
    return 0


if __name__ == '__main__':
    raise SystemExit(main(sys.argv))
