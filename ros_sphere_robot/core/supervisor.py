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
Supervisor of the control loop's timing and tracking: when to brake to a safe stop.

Pure and ROS-free: time is an argument (integer nanoseconds: the state's stamp and the node
clock at the update), no clock is read. The controller node calls :meth:`LoopSupervisor.update`
once per control update and acts on the :class:`SupervisorDecision`:

* NOMINAL: track the running trajectory with ``dt_s``;
* DEGRADED: timing is off but measured safe (rate below ``degraded_rate_hz``, or late periods
  below the limit): keep tracking with ``dt_s`` (the true interval between stamps), warn;
* STOPPING: on ``started_stop`` plan the brake from the measured state
  (``core.braking.plan_brake``) and track it with a controller built from
  ``stop_controller_params(params, rate_hz)``; report an ERROR with ``cause``;
* STOPPED: at rest after a stop, holding (keep tracking the brake's hold);
  ``may_resume`` is True on exactly one update, when the timing has been healthy for
  ``resume_after_s`` and the robot is at rest: the node turns it into a replan request and
  calls :meth:`LoopSupervisor.resume` once the new plan runs.

Rules (measurements in ``docs/control.md``, "Supervisor and safe stop")
-----------------------------------------------------------------------
Timing faults (each starts a stop): the control rate measured over ``rate_window_s`` below
``min_rate_hz``; one gap between updates longer than ``max_gap_s``; a state older than
``max_state_age_s`` when it is used; more than ``late_periods_limit`` periods in the window
longer than 1 / ``min_rate_hz``. Tracking faults: the
position error above ``position_error_limit_m``; the torque saturated continuously for
``saturation_time_limit_s``; the pendulum's angle from the vertical above ``lean_limit_rad``; its
angular rate above ``pendulum_rate_limit_rad_s``.

Discontinuities (a rebooted plant, a relocalised or swapped state source): the node clock or
the state stamps running backwards, the position jumping between consecutive states by more
than ``max_position_jump_m`` beyond what the measured speed explains over their interval, the
state's frame changing. The robot is not where the plan and the controller's memory think it
is: a stop starts at once (a new one even during a stop, braking from the new state), its
cause starts with ``state discontinuity:``, the decision says ``discontinuity``, and like an
external stop it never resumes by itself (the goal is over; the next plan releases it).

Sticky semantics: STOPPING lasts until the robot has been at rest (speed below
``rest_speed_mps``, pendulum rate below ``rest_pendulum_rate_rad_s``) for ``rest_time_s``,
then STOPPED. Further faults while stopping or stopped do not change the cause (the first
one is reported) but timing faults restart the resume clock. A stop of any cause may resume only
when the timing has been healthy for ``resume_after_s`` and the robot is at rest: tracking
faults (error, saturation, lean) are not retried while the timing is bad, since a replan at a
bad rate would fail the same way. An external :meth:`stop` never resumes by itself: it is
released by :meth:`reset`.

Cost: :meth:`update` is plain Python on floats and a deque (no numpy), 12.9 us per call on
the shared machine (``test_supervisor.py::test_update_is_cheap -s`` prints the figure).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace
import enum
import math

from ros_sphere_robot.core.controller import ControllerParams
from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.monitoring import TrackingSample
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['SupervisorMode', 'SupervisorParams', 'SupervisorDecision', 'LoopSupervisor',
           'stop_controller_params', 'FAT_MIN_RATE_HZ']

_NS = 1e-9

#: Lowest control rate [Hz] measured safe for the FAT loop with its margin (docs/control.md):
#: at the default gains it limit-cycles at 76.9 Hz and below (peak torque 1.38 N m, 0.17 m/s
#: left at the goal) and is clean at 83.3 Hz. The default ``min_rate_hz``.
FAT_MIN_RATE_HZ = 100.0


class SupervisorMode(enum.Enum):
    """Mode of the control loop (the node maps it to its diagnostic level)."""

    NOMINAL = 'nominal'
    DEGRADED = 'degraded'
    STOPPING = 'stopping'
    STOPPED = 'stopped'


@dataclass(frozen=True)
class SupervisorParams:
    """
    Parameters of :class:`LoopSupervisor` (ROS parameters ``supervisor.*`` of the controller).

    Defaults (ours; measurements in ``docs/control.md``, "Supervisor and safe stop"):

    * ``min_rate_hz`` 100 Hz: the FAT loop at the default gains tracks the 1 m polyline
      (peak speed 1.19 m/s) cleanly at 83.3 Hz and limit-cycles at 76.9 Hz and below (a 0.17 m/s
      oscillation at the goal, torque 1.38 N m; at 50 Hz it misses the goal by 0.95 m), so
      100 Hz keeps a 1.3 margin; the non-adaptive brake still holds at 20 Hz, so every rate
      that triggers a stop is one at which the stop works.
    * ``rate_window_s`` 0.5 s: 100 periods at 200 Hz; a drop to 40 Hz is seen within it.
    * ``max_gap_s`` 0.1 s: 20 periods; with the torque held (zero-order hold) that long, a
      swing's 1.5 N m lean command moves the pendulum by about a radian, so a longer stall
      cannot be ridden out. ``max_state_age_s`` 0.1 s likewise for a stale state (0.05 s stopped
      an idle wall-clock stack on the 2-core machine when planning a goal delayed one state by
      51 ms: a delay the loop rides out, like a gap of that length).
    * ``late_periods_limit`` 25: periods longer than 1 / ``min_rate_hz`` filling about half of
      the window (25 of them take at least 0.25 s of its 0.5 s) mean the loop spends half its
      time at an unsafe rate even when the average passes. Sporadic late periods are harmless
      (the average-rate rule is the one the measurements support): on the 2-core machine an
      idle wall-clock stack saw 11 such periods in 0.5 s with the robot holding still, which a
      limit of 10 turned into a stop.
    * ``position_error_limit_m`` 0.15 m: 3 times the largest error of any perturbed scenario
      of ``fat_scenarios`` (52 mm, rolling resistance); diverging loops reach 0.3-1 m.
    * ``saturation_time_limit_s`` 0.5 s: no nominal or perturbed scenario saturates at all.
    * ``lean_limit_rad`` 1.4 rad: above the controller's lean barrier (1.3 rad), which held
      every nominal run (65 deg on the default 1 m plan): beyond it the loop lost the pendulum.
    * ``pendulum_rate_limit_rad_s`` 12 rad/s: the default plans reach 4-5 rad/s.
    * ``resume_after_s`` 1.0 s of healthy timing, at rest for ``rest_time_s`` 0.25 s.
    """

    nominal_rate_hz: float = param(200.0, unit='Hz', low=1.0, high=10000.0,
                                   description='Nominal control rate (the controller node '
                                               'rate); the first update uses its period.')
    degraded_rate_hz: float = param(150.0, unit='Hz', low=0.1, high=10000.0,
                                    description='Measured control rate below which the loop '
                                                'is reported DEGRADED (still safe).')
    min_rate_hz: float = param(FAT_MIN_RATE_HZ, unit='Hz', low=0.1, high=10000.0,
                               description='Measured control rate below which the loop is '
                                           'unsafe and the robot is stopped.')
    rate_window_s: float = param(0.5, unit='s', low=0.01, high=60.0,
                                 description='Window over which the control rate and the late '
                                             'periods are measured.')
    max_gap_s: float = param(0.1, unit='s', low=1e-4, high=60.0,
                             description='Longest gap between two updates (a stall) before '
                                         'the robot is stopped.')
    max_state_age_s: float = param(0.1, unit='s', low=1e-4, high=60.0,
                                   description='Oldest state (node clock minus its stamp) the '
                                               'loop may use.')
    late_periods_limit: int = param(25, unit='-', low=0, high=100000,
                                    description='Most periods longer than 1/min_rate_hz in the '
                                                'window before the robot is stopped.')
    position_error_limit_m: float = param(0.15, unit='m', low=1e-4, high=100.0,
                                          description='Largest position tracking error.')
    saturation_time_limit_s: float = param(0.5, unit='s', low=0.0, high=60.0,
                                           description='Longest continuous torque saturation.')
    lean_limit_rad: float = param(1.4, unit='rad', low=0.05, high=3.2,
                                  description='Largest pendulum angle from the vertical.')
    pendulum_rate_limit_rad_s: float = param(12.0, unit='rad/s', low=0.01, high=1000.0,
                                             description='Largest angular rate of the pendulum '
                                                         'body axis (floor frame).')
    rest_speed_mps: float = param(0.01, unit='m/s', low=0.0, high=10.0,
                                  description='Shell centre speed below which the robot is at '
                                              'rest.')
    rest_pendulum_rate_rad_s: float = param(0.05, unit='rad/s', low=0.0, high=100.0,
                                            description='Pendulum rate below which the robot is '
                                                        'at rest.')
    rest_time_s: float = param(0.25, unit='s', low=0.0, high=60.0,
                               description='Time at rest that ends a stop (STOPPING -> '
                                           'STOPPED).')
    resume_after_s: float = param(1.0, unit='s', low=0.0, high=600.0,
                                  description='Healthy timing needed after the last timing '
                                              'fault before a stop may resume.')
    max_position_jump_m: float = param(0.05, unit='m', low=1e-4, high=100.0,
                                       description='Largest jump of the position between two '
                                                   'consecutive states beyond speed x '
                                                   'interval; more is a state discontinuity.')

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.min_rate_hz <= self.degraded_rate_hz <= self.nominal_rate_hz:
            raise ParameterError(
                f'SupervisorParams: need min_rate_hz ({self.min_rate_hz:g}) <= '
                f'degraded_rate_hz ({self.degraded_rate_hz:g}) <= nominal_rate_hz '
                f'({self.nominal_rate_hz:g}) [Hz]')
        if self.max_gap_s < 1.0 / self.min_rate_hz:
            raise ParameterError(f'SupervisorParams.max_gap_s = {self.max_gap_s:g} s is shorter '
                                 f'than the slowest allowed period 1/min_rate_hz = '
                                 f'{1.0 / self.min_rate_hz:g} s')


@dataclass(frozen=True)
class SupervisorDecision:
    """
    What the loop should do after one update.

    Attributes
    ----------
    mode : SupervisorMode
        NOMINAL, DEGRADED, STOPPING or STOPPED.
    cause : str
        One line a user can act on ('' when NOMINAL): the fault that started the stop, or what
        is degraded.
    dt_s : float
        Interval to integrate the controller with [s]: the difference of the state stamps,
        0 for a repeated or backward stamp, at most ``max_gap_s``.
    rate_hz : float
        Control rate measured over the window [Hz] (the nominal rate until two updates).
    may_resume : bool
        True on exactly one update after a stop, when the timing has been healthy for
        ``resume_after_s`` and the robot is at rest (the node requests a replan).
    started_stop : bool
        True on the update that entered STOPPING (the node plans the brake from this state).
    discontinuity : bool
        True on the update that found a state discontinuity (then ``started_stop`` too): the
        node drops its plan for good and its controller's memory of the old state.

    """

    mode: SupervisorMode
    cause: str
    dt_s: float
    rate_hz: float
    may_resume: bool = False
    started_stop: bool = False
    discontinuity: bool = False


def stop_controller_params(params: ControllerParams, rate_hz: float) -> ControllerParams:
    """
    Return the controller parameters to brake with at a measured control rate.

    The degraded-rate rule (measured, ``docs/control.md``): the FAT adaptation is what fails at
    low rates (its observer-adaptation loop, about 40 rad/s, is discretised explicitly: the
    loop limit-cycles at 76.9 Hz and below); the backstepping law with the default gains and
    without adaptation holds the brake from any point of a swing down to 15 Hz (and from its
    peak speed down to 10 Hz). The brake therefore always runs without adaptation (d_hat = 0),
    whatever the rate: the rate may keep falling during the stop, and the rate measured when
    the stop starts lags a sudden drop by up to the window. Costs: at 200 Hz the robot is at rest
    0.4 s later than with FAT; under a constant disturbance (a slope) it rests off the
    planned stop point by the non-adaptive law's steady error. The gains are kept; below 15 Hz
    no gain rule was found that holds every start (the rate is an argument for that reason).

    Parameters
    ----------
    params : ControllerParams
        The running controller's parameters.
    rate_hz : float
        Measured control rate [Hz], > 0.

    Returns
    -------
    ControllerParams
        A copy of ``params`` with ``adaptive=False`` (``params`` itself if already so).

    Raises
    ------
    InvalidInputError
        A non-positive or non-finite rate.

    """
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise InvalidInputError(f'rate_hz must be positive and finite, got {rate_hz!r}')
    if not params.adaptive:
        return params
    return replace(params, adaptive=False)


class LoopSupervisor:
    """
    Watch the control timing and the tracking; decide NOMINAL/DEGRADED/STOPPING/STOPPED.

    Parameters
    ----------
    params : SupervisorParams, optional
        Limits (defaults documented there).

    Examples
    --------
    >>> sup = LoopSupervisor()
    >>> d = sup.update(stamp_ns=0, now_ns=1_000_000, tracking=TrackingSample())
    >>> d.mode.name, d.dt_s
    ('NOMINAL', 0.005)

    """

    def __init__(self, params: SupervisorParams | None = None) -> None:
        self._p = SupervisorParams() if params is None else params
        if not isinstance(self._p, SupervisorParams):
            raise ParameterError('params must be a SupervisorParams')
        p = self._p
        self._window_ns = int(round(p.rate_window_s * 1e9))
        self._late_ns = 1.0e9 / p.min_rate_hz
        self._period = 1.0 / p.nominal_rate_hz
        self._times: deque[int] = deque()
        self._late: deque[int] = deque()
        self.reset()

    @property
    def params(self) -> SupervisorParams:
        """Return the parameters."""
        return self._p

    @property
    def mode(self) -> SupervisorMode:
        """Return the current mode."""
        return self._mode

    @property
    def cause(self) -> str:
        """Return the cause of the current stop ('' when not stopping or stopped)."""
        return self._cause

    def reset(self) -> None:
        """Forget all history (windows, stop, resume clock): back to NOMINAL."""
        self._times.clear()
        self._late.clear()
        self._last_now: int | None = None
        self._last_stamp: int | None = None
        self._last_xy: tuple[float, float, float] | None = None   # x, y [m], speed [m/s]
        self._last_frame: str | None = None
        self._mode = SupervisorMode.NOMINAL
        self._cause = ''
        self._external = False
        self._pending_external = ''
        self._sat_since: int | None = None
        self._rest_since: int | None = None
        self._healthy_since: int | None = None
        self._resume_sent = False

    def stop(self, cause: str) -> None:
        """
        Request a safe stop from outside (operator, another node); applied on the next update.

        Parameters
        ----------
        cause : str
            One line saying why; reported as the decision's cause. Such a stop is released
            only by :meth:`reset`.

        """
        self._pending_external = str(cause) or 'external stop request'

    def resume(self) -> bool:
        """
        Return to NOMINAL after a stop whose ``may_resume`` was reported (the replan runs).

        Returns
        -------
        bool
            True if resumed; False when no resume was granted (the mode is unchanged).

        """
        if self._mode is not SupervisorMode.STOPPED or not self._resume_sent:
            return False
        self._mode = SupervisorMode.NOMINAL
        self._cause = ''
        self._rest_since = None
        self._sat_since = None
        self._resume_sent = False
        return True

    def interval(self, stamp_ns: int) -> float:
        """
        Return the controller's dt for a state stamped ``stamp_ns`` (no state change).

        Call it before the controller update, then :meth:`update` with the same stamp (its
        ``dt_s`` is the same value): the stamp difference to the last accounted state [s],
        0 for a repeated or backward stamp, at most ``max_gap_s``; the nominal period first.
        """
        if self._last_stamp is None:
            return self._period
        return min(max((stamp_ns - self._last_stamp) * _NS, 0.0), self._p.max_gap_s)

    def _rate(self) -> float:
        n = len(self._times)
        if n < 2:
            return self._p.nominal_rate_hz
        span = self._times[-1] - self._times[0]
        return (n - 1) * 1e9 / span if span > 0 else self._p.nominal_rate_hz

    def _timing(self, stamp_ns: int, now_ns: int) -> tuple[str, str, str, float, float]:
        """Update the windows; return (discontinuity, fault, degradation, dt_s, rate_hz)."""
        p = self._p
        jump = ''
        fault = ''
        degraded = ''
        if self._last_now is not None and now_ns < self._last_now:
            jump = (f'clock ran backwards by {(self._last_now - now_ns) * _NS:.3g} s '
                    f'(node clock reset?)')
            self._times.clear()
            self._late.clear()
        elif self._last_now is not None:
            gap = now_ns - self._last_now
            if gap > self._late_ns:
                self._late.append(now_ns)
            if gap * _NS > p.max_gap_s:
                fault = f'control stall of {gap * _NS:.3g} s (> max_gap_s {p.max_gap_s:g} s)'
        dt = self.interval(stamp_ns)
        if self._last_stamp is not None:
            ds = stamp_ns - self._last_stamp
            if ds < 0 and not jump:
                jump = f'state stamp ran backwards by {-ds * _NS:.3g} s'
            if ds * _NS > p.max_gap_s and not (fault or jump):
                fault = f'state stall of {ds * _NS:.3g} s (> max_gap_s {p.max_gap_s:g} s)'
        self._times.append(now_ns)
        self._last_now = now_ns
        if self._last_stamp is None or stamp_ns >= self._last_stamp or jump:
            # after a discontinuity the new time base is the reference (reported once)
            self._last_stamp = stamp_ns
        start = now_ns - self._window_ns
        while self._times and self._times[0] < start:
            self._times.popleft()
        while self._late and self._late[0] < start:
            self._late.popleft()
        rate = self._rate()
        age = (now_ns - stamp_ns) * _NS
        # the rate needs a full window of history to be a measurement
        full = (len(self._times) >= 2
                and (self._times[-1] - self._times[0]) >= 0.5 * self._window_ns)
        if fault or jump:
            pass
        elif age > p.max_state_age_s:
            fault = (f'state is {age:.3g} s old when used (> max_state_age_s '
                     f'{p.max_state_age_s:g} s)')
        elif full and rate < p.min_rate_hz:
            fault = f'control rate {rate:.1f} Hz below min_rate_hz {p.min_rate_hz:g} Hz'
        elif len(self._late) > p.late_periods_limit:
            fault = (f'{len(self._late)} periods longer than {1.0 / p.min_rate_hz:.3g} s in '
                     f'{p.rate_window_s:g} s (> late_periods_limit {p.late_periods_limit})')
        elif full and rate < p.degraded_rate_hz:
            degraded = (f'control rate {rate:.1f} Hz below degraded_rate_hz '
                        f'{p.degraded_rate_hz:g} Hz')
        elif self._late:
            degraded = (f'{len(self._late)} periods longer than {1.0 / p.min_rate_hz:.3g} s in '
                        f'the last {p.rate_window_s:g} s')
        return jump, fault, degraded, dt, rate

    def _continuity(self, tracking: TrackingSample, frame_id: str | None, dt: float) -> str:
        """Return the position or frame discontinuity of this state ('' if none)."""
        p = self._p
        found = ''
        if frame_id is not None:
            if self._last_frame is not None and frame_id != self._last_frame:
                found = f"state frame changed from '{self._last_frame}' to '{frame_id}'"
            self._last_frame = frame_id
        x, y, v = tracking.x_m, tracking.y_m, tracking.speed_mps
        if not (math.isfinite(x) and math.isfinite(y)):
            return found
        if self._last_xy is not None and not found:
            lx, ly, lv = self._last_xy
            moved = math.hypot(x - lx, y - ly)
            # what the measured speed explains over the stamp interval is motion, not a jump
            explained = max(v, lv) * dt if math.isfinite(v) else 0.0
            if moved - explained > p.max_position_jump_m:
                found = (f'position jumped {moved:.3g} m between two states (> '
                         f'max_position_jump_m {p.max_position_jump_m:g} m beyond '
                         f'{explained:.3g} m of motion)')
        self._last_xy = (x, y, v)
        return found

    def _tracking(self, tracking: TrackingSample, now_ns: int) -> str:
        p = self._p
        if tracking.saturated:
            if self._sat_since is None:
                self._sat_since = now_ns
        else:
            self._sat_since = None
        if not (math.isfinite(tracking.position_error_m) and math.isfinite(tracking.lean_rad)
                and math.isfinite(tracking.pendulum_rate_rad_s)):
            return 'non-finite tracking figures (state or controller blew up)'
        if tracking.position_error_m > p.position_error_limit_m:
            return (f'position error {tracking.position_error_m:.3g} m > '
                    f'position_error_limit_m {p.position_error_limit_m:g} m')
        if tracking.lean_rad > p.lean_limit_rad:
            return (f'pendulum lean {tracking.lean_rad:.3g} rad > lean_limit_rad '
                    f'{p.lean_limit_rad:g} rad')
        if tracking.pendulum_rate_rad_s > p.pendulum_rate_limit_rad_s:
            return (f'pendulum rate {tracking.pendulum_rate_rad_s:.3g} rad/s > '
                    f'pendulum_rate_limit_rad_s {p.pendulum_rate_limit_rad_s:g} rad/s')
        if self._sat_since is not None:
            held = (now_ns - self._sat_since) * _NS
            if held >= p.saturation_time_limit_s:
                return (f'torque saturated for {held:.3g} s (>= saturation_time_limit_s '
                        f'{p.saturation_time_limit_s:g} s)')
        return ''

    def update(self, stamp_ns: int, now_ns: int, tracking: TrackingSample,
               frame_id: str | None = None) -> SupervisorDecision:
        """
        Account one control update and return the decision.

        Parameters
        ----------
        stamp_ns : int
            Stamp of the state used [ns] (the plant's clock).
        now_ns : int
            Node clock at this update [ns] (``use_sim_time`` aware: the same time base as the
            stamps).
        tracking : TrackingSample
            Tracking figures of this update.
        frame_id : str, optional
            Frame of the state (odom's ``header.frame_id``); a change is a discontinuity.

        Returns
        -------
        SupervisorDecision

        Raises
        ------
        InvalidInputError
            Non-integer times or a tracking argument of the wrong type.

        """
        if not (isinstance(stamp_ns, int) and isinstance(now_ns, int)):
            raise InvalidInputError(f'stamp_ns and now_ns must be int nanoseconds, got '
                                    f'{stamp_ns!r}, {now_ns!r}')
        if not isinstance(tracking, TrackingSample):
            raise InvalidInputError('tracking must be a TrackingSample')
        p = self._p
        previous_stamp = self._last_stamp
        jump, fault, degraded, dt, rate = self._timing(stamp_ns, now_ns)
        # the motion the speed explains is over the whole stamp interval, not the controller's
        # dt (clamped at max_gap_s): a stalled but rolling state is a stall, not a jump
        span = (0.0 if previous_stamp is None
                else max(0.0, (stamp_ns - previous_stamp) * _NS))
        moved = self._continuity(tracking, frame_id, span)  # always: it keeps the last state
        jump = jump or moved
        if fault or jump or self._healthy_since is None:
            self._healthy_since = None if (fault or jump) else now_ns
        tracking_fault = self._tracking(tracking, now_ns)
        at_rest = (tracking.speed_mps < p.rest_speed_mps
                   and tracking.pendulum_rate_rad_s < p.rest_pendulum_rate_rad_s)
        started = False
        cause = fault or tracking_fault
        if self._pending_external:
            # an external stop wins the cause of a new stop and pins any stop until reset()
            cause = self._pending_external
            self._pending_external = ''
            self._external = True
        if jump:
            # a new stop even during one: the brake of the old state is meaningless now
            cause = f'state discontinuity: {jump}'
            self._external = True
        if cause and (jump or self._mode in (SupervisorMode.NOMINAL, SupervisorMode.DEGRADED)):
            self._mode = SupervisorMode.STOPPING
            self._cause = cause
            self._rest_since = None
            self._resume_sent = False
            started = True
        may_resume = False
        if self._mode is SupervisorMode.STOPPING:
            if at_rest:
                if self._rest_since is None:
                    self._rest_since = now_ns
                if (now_ns - self._rest_since) * _NS >= p.rest_time_s:
                    self._mode = SupervisorMode.STOPPED
            else:
                self._rest_since = None
        elif self._mode is SupervisorMode.STOPPED:
            healthy = (self._healthy_since is not None
                       and (now_ns - self._healthy_since) * _NS >= p.resume_after_s)
            if healthy and at_rest and not self._external and not self._resume_sent:
                may_resume = True
                self._resume_sent = True
        if self._mode in (SupervisorMode.STOPPING, SupervisorMode.STOPPED):
            out_cause = self._cause
        else:
            out_cause = degraded
            self._mode = SupervisorMode.DEGRADED if degraded else SupervisorMode.NOMINAL
        return SupervisorDecision(mode=self._mode, cause=out_cause, dt_s=dt, rate_hz=rate,
                                  may_resume=may_resume, started_stop=started,
                                  discontinuity=bool(jump))
