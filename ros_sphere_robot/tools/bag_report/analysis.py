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
The series and metrics of ``bag_report``: a run's bag read into arrays, and what it measured.

ROS-free and without matplotlib: :func:`load_series` reads the stack's topics of one robot
with the readers of :mod:`ros_sphere_robot.bag` (messages decoded from the stored
``ros2msg`` schemas) into a :class:`RunSeries`; :func:`compute_metrics` summarises it and
:func:`tracking_error` and :func:`contact_on_shell` are the derived series the figures show.

Metrics: final error (centre to the goal, and to the end of the reference), RMS and maximum
tracking error, peak torque per axis, control effort (integral of tau^2), achieved rate per
topic, dropped messages of the 200 Hz streams (odom, joint_states, effort_cmd: gaps of whole
periods in the header stamps; effort_cmd has no header: the net count of its receive times,
span over period minus messages, so that receipt jitter is no loss; a stream that stopped
counts its silence as dropped), message counts and whether the bag was finished cleanly
(``complete``).

Time axis: seconds of the header stamps (sim time in a simulated run) from the start of the
planned trajectory when there is one, else from the first odometry stamp
(:attr:`RunSeries.t0_ns`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ros_sphere_robot.bag import iter_decoded, read_bag_info
from ros_sphere_robot.core.kinematics import quats_conjugate, quats_to_matrices

__all__ = ['RunSeries', 'compute_metrics', 'contact_on_shell', 'load_series', 'tracking_error']

_NS = 1e-9
_STREAMS = ('odom', 'joint_states', 'effort_cmd', 'diagnostics', 'markers', 'goal_path',
            'goal_pose', 'contact_path', 'planned_trajectory', 'planned_shell_trajectory',
            'planned_path')


def _stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """
    Rotate vectors v (N, 3) by quaternions (N, 4), scalar-last: ``R(quat) v`` per row.

    Rows whose quaternion is not finite or is zero give NaN (no orientation, no rotated
    vector); the others go through :func:`~ros_sphere_robot.core.kinematics.quats_to_matrices`.
    """
    quat = np.asarray(quat, dtype=float)
    v = np.asarray(v, dtype=float)
    out = np.full(v.shape, np.nan)
    ok = np.all(np.isfinite(quat), axis=1) & (np.einsum('ij,ij->i', quat, quat) > 0.0)
    out[ok] = np.einsum('nij,nj->ni', quats_to_matrices(quat[ok]), v[ok])
    return out


def contact_on_shell(quat: np.ndarray) -> np.ndarray:
    """
    Return the contact point on the unit sphere in the shell frame, ``c = R^T (-e_z)``.

    Parameters
    ----------
    quat : ndarray, shape (N, 4)
        Shell orientations (x, y, z, w), e.g. :attr:`RunSeries.odom_q`.

    Returns
    -------
    ndarray, shape (N, 3)

    """
    quat = np.asarray(quat, dtype=float)
    return _rotate(quats_conjugate(quat), np.tile([0.0, 0.0, -1.0], (len(quat), 1)))


@dataclass
class RunSeries:
    """
    Time series of one run, as arrays (times in ns of the header-stamp clock).

    Attributes
    ----------
    namespace : str
        The robot namespace the topics were found under.
    odom_t, odom_p, odom_q, odom_v, odom_w : ndarray
        Odometry stamps (N,), centre position (N, 3), orientation (N, 4), centre velocity and
        angular velocity in floor axes (N, 3) (rotated from the REP 105 child frame).
    js_t, js_q, js_qd, js_tau : ndarray
        Joint-state stamps (M,), gimbal angles, rates, applied torques (M, 2).
    cmd_t, cmd_tau : ndarray
        Command times (receive times mapped onto the stamp clock) (K,), torques (K, 2).
    ref_t, ref_q, ref_qd, ref_qdd, ref_tau : ndarray
        Planned pendulum trajectory (last plan): absolute times (P,), q, q_dot, q_ddot, tau_ff.
    shell_t, shell_p, shell_v : ndarray
        Planned shell trajectory (last plan): times, centre position and velocity (S, 3).
    contact_path, goal_path : ndarray
        Planned contact path and goal path points (x, y) (last message of each).
    log_times : dict
        Receive times [ns] per topic (relative name), for rates and drops.
    stamps : dict
        Header stamps [ns] per topic with a header.
    counts : dict
        Messages per absolute topic name.
    complete : bool
        Whether the bag has its summary (recorder finished cleanly).
    duration_s : float
        Span of receive times [s].

    """

    namespace: str = ''
    odom_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    odom_p: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    odom_q: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    odom_v: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    odom_w: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    js_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    js_q: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    js_qd: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    js_tau: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    cmd_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cmd_tau: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    ref_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ref_q: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    ref_qd: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    ref_qdd: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    ref_tau: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    shell_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    shell_p: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    shell_v: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    contact_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    goal_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    log_times: dict[str, np.ndarray] = field(default_factory=dict)
    stamps: dict[str, np.ndarray] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    complete: bool = True
    duration_s: float = 0.0

    @property
    def t0_ns(self) -> int:
        """Origin of the time axis: start of the plan, else the first odometry stamp."""
        if self.ref_t.size:
            return int(self.ref_t[0])
        if self.shell_t.size:
            return int(self.shell_t[0])
        return int(self.odom_t[0]) if self.odom_t.size else 0


def _joint_values(msg: Any, attr: str) -> list[float]:
    names = list(msg.name)
    values = list(getattr(msg, attr))
    out = []
    for j, name in enumerate(('pendulum_q1', 'pendulum_q2')):
        k = names.index(name) if name in names else j
        out.append(float(values[k]) if k < len(values) else math.nan)
    return out


def _pick_namespace(topics: Sequence[str], namespace: str | None) -> str:
    if namespace is not None:
        return '/' + namespace.strip('/') if namespace.strip('/') else ''
    for name in sorted(topics):
        if name.endswith('/odom'):
            return name[:-len('/odom')]
    for name in sorted(topics):
        for stream in _STREAMS:
            if name.endswith('/' + stream):
                return name[:-len(stream) - 1]
    return ''


def load_series(path: str | Path, namespace: str | None = None,
                progress: Callable[[int, int], None] | None = None) -> RunSeries:
    """
    Read the stack's topics of one robot from a bag into arrays.

    Parameters
    ----------
    path : str or Path
        Bag directory or ``.mcap`` file.
    namespace : str, optional
        Robot namespace (default: the one of the first ``*/odom`` topic).
    progress : callable, optional
        ``progress(done, total)`` called every few thousand messages.

    Returns
    -------
    RunSeries

    """
    info = read_bag_info(path)
    ns = _pick_namespace([t.name for t in info.topics], namespace)
    wanted = {f'{ns}/{s}': s for s in _STREAMS}
    topics = [t.name for t in info.topics if t.name in wanted]
    total = sum(t.message_count for t in info.topics if t.name in wanted)
    s = RunSeries(namespace=ns, complete=info.complete, duration_s=info.duration_ns * _NS,
                  counts={t.name: t.message_count for t in info.topics})
    odom: list[list[float]] = []
    js: list[list[float]] = []
    cmd: list[list[float]] = []
    logs: dict[str, list[int]] = {}
    stamps: dict[str, list[int]] = {}
    last: dict[str, Any] = {}
    done = 0
    for raw, msg in iter_decoded(path, topics):
        rel = wanted[raw.topic]
        logs.setdefault(rel, []).append(raw.log_time_ns)
        header = getattr(msg, 'header', None)
        if header is not None:
            stamps.setdefault(rel, []).append(_stamp_ns(header))
        if rel == 'odom':
            p, o = msg.pose.pose.position, msg.pose.pose.orientation
            lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
            odom.append([_stamp_ns(msg.header), p.x, p.y, p.z, o.x, o.y, o.z, o.w,
                         lin.x, lin.y, lin.z, ang.x, ang.y, ang.z])
        elif rel == 'joint_states':
            js.append([_stamp_ns(msg.header)] + _joint_values(msg, 'position')
                      + _joint_values(msg, 'velocity') + _joint_values(msg, 'effort'))
        elif rel == 'effort_cmd':
            data = list(msg.data) + [math.nan, math.nan]
            cmd.append([raw.log_time_ns, float(data[0]), float(data[1])])
        else:
            last[rel] = msg
        done += 1
        if progress is not None and done % 5000 == 0:
            progress(done, total)
    if progress is not None:
        progress(done, total)
    s.log_times = {k: np.asarray(v, dtype=np.int64) for k, v in logs.items()}
    s.stamps = {k: np.asarray(v, dtype=np.int64) for k, v in stamps.items()}
    if odom:
        a = np.asarray(odom, dtype=float)
        s.odom_t = a[:, 0].astype(np.int64)
        s.odom_p, s.odom_q = a[:, 1:4], a[:, 4:8]
        s.odom_v, s.odom_w = _rotate(s.odom_q, a[:, 8:11]), _rotate(s.odom_q, a[:, 11:14])
    if js:
        a = np.asarray(js, dtype=float)
        s.js_t, s.js_q, s.js_qd, s.js_tau = a[:, 0].astype(np.int64), a[:, 1:3], a[:, 3:5], \
            a[:, 5:7]
    if cmd:
        a = np.asarray(cmd, dtype=float)
        log = a[:, 0]
        if s.odom_t.size > 1 and 'odom' in s.log_times:
            # No header: map receive times onto the stamp clock through the odom stream.
            log = np.interp(log, s.log_times['odom'].astype(float), s.odom_t.astype(float))
        s.cmd_t, s.cmd_tau = log.astype(np.int64), a[:, 1:3]
    _load_plans(s, last)
    return s


def _load_plans(s: RunSeries, last: dict[str, Any]) -> None:
    traj = last.get('planned_trajectory')
    if traj is not None and len(traj.points):
        t0 = _stamp_ns(traj.header)
        pts = traj.points
        s.ref_t = np.array([t0 + int(p.time_from_start.sec) * 1_000_000_000
                            + int(p.time_from_start.nanosec) for p in pts], dtype=np.int64)

        def col(attr: str) -> np.ndarray:
            rows = [list(getattr(p, attr))[:2] for p in pts]
            return np.array([r + [math.nan] * (2 - len(r)) for r in rows], dtype=float)
        s.ref_q, s.ref_qd, s.ref_qdd, s.ref_tau = (col('positions'), col('velocities'),
                                                   col('accelerations'), col('effort'))
    shell = last.get('planned_shell_trajectory')
    if shell is not None and len(shell.points):
        t0 = _stamp_ns(shell.header)
        pts = [p for p in shell.points if len(p.transforms)]
        s.shell_t = np.array([t0 + int(p.time_from_start.sec) * 1_000_000_000
                              + int(p.time_from_start.nanosec) for p in pts], dtype=np.int64)
        s.shell_p = np.array([[p.transforms[0].translation.x, p.transforms[0].translation.y,
                               p.transforms[0].translation.z] for p in pts])
        s.shell_v = np.array([[p.velocities[0].linear.x, p.velocities[0].linear.y,
                               p.velocities[0].linear.z] if len(p.velocities) else
                              [math.nan] * 3 for p in pts])
    for name in ('contact_path', 'goal_path'):
        msg = last.get(name)
        if msg is not None and len(msg.poses):
            setattr(s, name, np.array([[p.pose.position.x, p.pose.position.y]
                                       for p in msg.poses]))
    if not s.goal_path.size and last.get('goal_pose') is not None:
        p = last['goal_pose'].pose.position
        s.goal_path = np.array([[p.x, p.y]])


def _polyline_distance(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 2) to a polyline (M, 2)."""
    if len(line) == 1:
        return np.linalg.norm(points - line[0], axis=1)
    a, b = line[:-1], line[1:]
    ab = b - a
    denom = np.maximum(np.einsum('ij,ij->i', ab, ab), 1e-300)
    ap = points[:, None, :] - a[None, :, :]
    u = np.clip(np.einsum('nij,ij->ni', ap, ab) / denom, 0.0, 1.0)
    closest = a[None] + u[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2).min(axis=1)


def tracking_error(s: RunSeries) -> np.ndarray:
    """
    Return the centre tracking error [m] at each odometry sample.

    Against the planned shell trajectory at the same time (held at its ends) when there is
    one, else the distance to the contact path polyline; NaN when neither exists.
    """
    if not s.odom_t.size:
        return np.zeros(0)
    xy = s.odom_p[:, :2]
    if s.shell_t.size:
        ref = np.column_stack([np.interp(s.odom_t, s.shell_t, s.shell_p[:, k])
                               for k in range(2)])
        return np.linalg.norm(xy - ref, axis=1)
    if s.contact_path.size:
        return _polyline_distance(xy, s.contact_path)
    return np.full(len(xy), np.nan)


def _net_missing(times: np.ndarray) -> int:
    """
    Return the messages missing from a periodic stream timed by receipt: span vs count.

    Receive times jitter (on simulated time the recorder's clock moves in whole /clock steps,
    so a message lands a step early or late): a long gap next to a short one is no loss. The
    net count ``round(span / period) + 1 - n`` is; it may be off by one at the two ends.
    """
    if times.size < 3:
        return 0
    t = np.sort(times.astype(np.int64))
    dt = np.diff(t).astype(float)
    if not np.any(dt > 0):
        return 0
    period = float(np.median(dt[dt > 0]))
    return max(0, int(round((t[-1] - t[0]) / period)) + 1 - int(t.size))


def _rate_and_drops(times: np.ndarray) -> tuple[float, int]:
    if times.size < 3:
        return math.nan, 0
    t = np.sort(times.astype(np.int64))
    dt = np.diff(t).astype(float)
    dt = dt[dt > 0]
    if not dt.size:
        return math.nan, 0
    period = float(np.median(dt))
    rate = (len(t) - 1) / ((t[-1] - t[0]) * _NS) if t[-1] > t[0] else math.nan
    missing = np.round(dt / period) - 1.0
    return rate, int(missing[dt > 1.5 * period].sum())


def compute_metrics(s: RunSeries) -> dict[str, Any]:
    """
    Return the metrics summary of a run.

    Returns
    -------
    dict
        ``final_error_m`` (final centre position to the goal: last goal-path point, else end
        of the contact path), ``final_reference_error_m`` (to the end of the reference),
        ``rms_error_m``, ``max_error_m``, ``peak_torque_nm`` [tau1, tau2],
        ``effort_n2m2s`` (integral of tau1^2 + tau2^2 over the applied torques),
        ``rates_hz`` and ``dropped`` per topic, ``message_counts``, ``duration_s``,
        ``complete``, ``namespace``.

    """
    out: dict[str, Any] = {'namespace': s.namespace, 'complete': s.complete,
                           'duration_s': s.duration_s, 'message_counts': dict(s.counts)}
    err = tracking_error(s)
    finite = err[np.isfinite(err)] if err.size else err
    out['rms_error_m'] = float(np.sqrt(np.mean(finite ** 2))) if finite.size else None
    out['max_error_m'] = float(finite.max()) if finite.size else None
    final_xy = s.odom_p[-1, :2] if s.odom_p.size else None
    goal = (s.goal_path[-1] if s.goal_path.size else
            s.contact_path[-1] if s.contact_path.size else None)
    out['final_position_m'] = final_xy.tolist() if final_xy is not None else None
    out['final_error_m'] = (float(np.linalg.norm(final_xy - goal))
                            if final_xy is not None and goal is not None else None)
    out['final_reference_error_m'] = (float(np.linalg.norm(final_xy - s.shell_p[-1, :2]))
                                      if final_xy is not None and s.shell_p.size else None)
    tau_t, tau = (s.js_t, s.js_tau) if s.js_t.size else (s.cmd_t, s.cmd_tau)
    ok = np.all(np.isfinite(tau), axis=1) if tau.size else np.zeros(0, bool)
    if ok.sum() > 1:
        tt, tv = tau_t[ok] * _NS, tau[ok]
        out['peak_torque_nm'] = np.abs(tv).max(axis=0).tolist()
        sq = (tv ** 2).sum(axis=1)
        out['effort_n2m2s'] = float(np.sum(0.5 * (sq[1:] + sq[:-1]) * np.diff(tt)))
    else:
        out['peak_torque_nm'], out['effort_n2m2s'] = None, None
    rates, drops = {}, {}
    for topic, times in s.log_times.items():
        base = s.stamps.get(topic, times)
        if topic in ('odom', 'joint_states', 'effort_cmd', 'diagnostics', 'markers'):
            rates[topic], missing = _rate_and_drops(base)
            # Gaps only mean lost messages on a single-publisher periodic stream; diagnostics
            # and markers come from several nodes at several rates.
            if topic in ('odom', 'joint_states'):
                drops[topic] = missing
            elif topic == 'effort_cmd':
                drops[topic] = _net_missing(base)
    out['rates_hz'] = {k: (None if math.isnan(v) else v) for k, v in rates.items()}
    out['dropped'] = drops
    return out
