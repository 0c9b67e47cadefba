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
Controller lost mid-motion (issue 12): the plant's drive safe stop, not a coast.

One lockstep stack (plant the clock) rolls toward a 2 m goal; at 0.5 m/s fat_controller is
killed with SIGKILL. The plant, standing in for the motor drivers, must bring the robot to
rest within the bound of its brake limits (core.drive_stop: the last command held for
command_timeout_s, then v^2/(2a) + 3 v/p), far short of the coast of zero torque, report
ERROR 'controller lost: drive safe stop: ...' and log it once. Then a restarted controller
takes the motors back and holds where the robot is. Every wait is on a condition with a
generous timeout; spans are measured on the stack's clock (odom stamps).
"""

import math
import os
import signal

import pytest

from ros_sphere_robot.core.braking import BrakeLimits
from ros_sphere_robot.core.drive_stop import DriveStopParams
from ros_sphere_robot.params.plant_sim import PlantSimParams
from ros_sphere_robot.tools.run_stack import Monitor, Stack

pytestmark = pytest.mark.integration
NS = f'it_lost_{os.getpid()}'
RTF = 0.5
TIMEOUT_S = 180.0
KILL_SPEED_MPS = 0.5


def _subscribed(monitor, topic, node):
    infos = monitor.node.get_subscriptions_info_by_topic(f'/{NS}/{topic}')
    return any(i.node_name == node for i in infos)


def _plant_status(monitor, since):
    found = [s for s in monitor.diag_log[since:] if s.name.startswith(f'/{NS}/plant_sim')]
    return found[-1] if found else None


def test_a_killed_controller_mid_motion_the_plant_brakes_to_rest(tmp_path):
    # The fast swings of the default PlanLimits (our YAML's gentle ones, for attitude
    # accuracy, never reach 0.5 m/s on this path): the drive stop is tested at speed.
    fast = {'trajectory_generator': ['-p', 'limits.max_swing_rad:=0.6',
                                     '-p', 'limits.max_swing_rate_rad_s:=0.0']}
    stack = Stack(NS, tmp_path / 'logs', record=False, real_time_factor=RTF, lockstep=True,
                  node_args=fast)
    monitor = None
    try:
        stack.start()
        monitor = Monitor(NS, name='it_lost_monitor')
        assert monitor.spin_until(lambda: bool(stack.dead()) or (
            bool(monitor.odom) and _subscribed(monitor, 'goal_path', 'path_input')
            and _subscribed(monitor, 'contact_path', 'trajectory_generator')
            and _subscribed(monitor, 'joint_states', 'fat_controller')), TIMEOUT_S) \
            and not stack.dead(), f'stack not up: {stack.dead()}'
        x0, y0 = monitor.position()
        assert monitor.deliver(lambda: monitor.send_path([(x0, y0), (x0 + 2.0, y0)])), \
            'goal not answered'
        assert monitor.spin_until(lambda: monitor.odom[-1][4] >= KILL_SPEED_MPS, TIMEOUT_S), \
            'the robot never reached 0.5 m/s'
        proc = stack.procs['fat_controller']
        proc.send_signal(signal.SIGKILL)
        proc.wait(30.0)
        kill = len(monitor.odom) - 1
        _, x_kill, y_kill, _, v_kill = monitor.odom[kill]
        t_kill = monitor.odom_stamps[kill]
        n_diag = len(monitor.diag_log)

        def at_rest():
            st = _plant_status(monitor, n_diag)
            return st is not None and 'at rest' in st.message
        assert monitor.spin_until(at_rest, TIMEOUT_S), (
            f'no drive stop at rest: {stack.log_tail("plant_sim")}')
        st = _plant_status(monitor, n_diag)
        assert int.from_bytes(st.level, 'little') == 2 and st.message.startswith(
            'controller lost: drive safe stop: at rest, holding'), st.message
        t0 = monitor.odom_stamps[-1]
        assert monitor.spin_until(lambda: monitor.odom_stamps[-1] >= t0 + 1.0, TIMEOUT_S)
        after = monitor.odom[kill:]
        v_peak = max(o[4] for o in after)
        moved = math.hypot(after[-1][1] - x_kill, after[-1][2] - y_kill)
        span = monitor.odom_stamps[-1] - t_kill
        brake, timeout = BrakeLimits(), PlantSimParams().command_timeout_s
        assert DriveStopParams().brake == brake
        a, p = brake.max_deceleration_mps2, brake.response_rate
        bound = v_peak * (timeout + 0.02) + v_peak ** 2 / (2 * a) + 3 * v_peak / p
        print(f'killed at {v_kill:.3f} m/s (peak after {v_peak:.3f}): {moved:.3f} m to rest, '
              f'bound {bound:.3f} m, a coast over the {span:.2f} s: {v_kill * span:.2f} m')
        assert moved <= bound, f'{moved:.3f} m after the kill, bound {bound:.3f} m'
        assert moved < 0.5 * v_kill * span, 'far below the coast of zero torque'
        assert after[-1][4] < 0.01, 'at rest'
        log = (tmp_path / 'logs' / 'plant_sim.log').read_text(errors='replace')
        assert log.count('controller lost: no effort_cmd') == 1, 'one log line per event'
        # A restarted controller takes the motors back and holds where the robot is.
        held = len(monitor.odom) - 1
        stack.restart('fat_controller')         # (the killed process is gone: only started)
        n_diag = len(monitor.diag_log)

        def handed_back():
            st = _plant_status(monitor, n_diag)
            return st is not None and not st.message.startswith('controller lost')
        assert monitor.spin_until(handed_back, TIMEOUT_S), (
            f'the plant never gave the motors back: {stack.log_tail("plant_sim")}')
        t0 = monitor.odom_stamps[-1]
        assert monitor.spin_until(lambda: monitor.odom_stamps[-1] >= t0 + 2.0, TIMEOUT_S)
        x_h, y_h = monitor.odom[held][1], monitor.odom[held][2]
        drift = max(math.hypot(o[1] - x_h, o[2] - y_h) for o in monitor.odom[held:])
        assert drift < 0.01, f'the restarted controller moved the robot {drift:.3f} m'
        assert not stack.dead()
    finally:
        if monitor is not None:
            monitor.close()
        stack.stop()
