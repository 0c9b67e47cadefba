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
Two namespaced stacks in one ROS graph: one robot's node sends the other its goal path.

Robot ``a`` gets its path from the test; a node of robot ``a`` (namespace ``/<a>``) publishes
a different path on robot ``b``'s ``/<b>/goal_path`` (the way one robot's planner would task
another). Both must roll to their own goals with no crosstalk: each stack plans exactly once
and each robot ends at its own goal, not the other's. Both stacks run in lockstep (issue 13):
each plant step waits for its controller's command, so sharing the CPU slows the simulated
clocks rather than the loops; each plant must report no lockstep timeout during the run, and
the wait is measured on the stacks' clocks.
"""

import math
import os

import pytest

from ros_sphere_robot.adapters.paths import xy_to_path
from ros_sphere_robot.adapters.qos import INPUT_QOS
from ros_sphere_robot.tools.run_stack import Monitor, Stack

pytestmark = pytest.mark.integration
TOL_M = 0.03
# Simulated time as in test_stack.py (each robot's plant is its own, namespaced, clock), at
# half the rate: two stacks share the CPU.
_RTF = os.environ.get('RSR_TEST_RTF', '0.5')
RTF = None if _RTF == 'wall' else float(_RTF) / 2.0
GOAL_TIMEOUT_S = 30.0   # [s of the stacks' clocks]
WALL_CAP_S = 900.0      # only stacks that stopped altogether get there


def _controller_value(monitor, stack, key):
    from ros_sphere_robot.adapters.diagnostics import values_from_status
    found = [st for st in monitor.diag_log
             if st.name.startswith(f'{stack.namespace}/fat_controller')]
    return values_from_status(found[-1]).get(key) if found else None


def test_two_robots_follow_their_own_goals(tmp_path):
    from nav_msgs.msg import Path

    a, b = f'it_a_{os.getpid()}', f'it_b_{os.getpid()}'
    # No controller dies here: a plant waits up to 10 s of wall time for its command, so
    # only a dead controller, not a starved one, ends a lockstep step early.
    patient = {'plant_sim': ['-p', 'lockstep_timeout_s:=10.0']}
    stacks = [Stack(a, tmp_path / 'a', record=False, real_time_factor=RTF, lockstep=True,
                    node_args=patient),
              Stack(b, tmp_path / 'b', record=False, real_time_factor=RTF, lockstep=True,
                    node_args=patient)]
    monitors = []
    try:
        for s in stacks:
            s.start()
        ma = Monitor(a, name='monitor_a')
        monitors.append(ma)
        mb = Monitor(b, name='monitor_b', share=ma)  # one executor spins both
        monitors.insert(0, mb)
        for m, s in zip((ma, mb), stacks):
            assert m.wait_ready(2, WALL_CAP_S, s), f'stack {s.namespace} did not come up'
        # A node of robot a that tasks robot b (absolute topic name into b's namespace).
        leader_pub = ma.node.create_publisher(Path, f'/{b}/goal_path', INPUT_QOS)
        assert ma.spin_until(lambda: leader_pub.get_subscription_count() > 0, 60.0)
        timeouts = [m.lockstep_timeouts(s, WALL_CAP_S) for m, s in zip((ma, mb), stacks)]
        goal_a, goal_b = (0.5, 0.0), (-0.4, 0.0)
        since = ma.odom[-1][0]
        ma.send_path([(0.0, 0.0), goal_a])
        leader_pub.publish(xy_to_path([(0.0, 0.0), goal_b], 'odom',
                                      ma.node.get_clock().now().nanoseconds))

        def both_there():
            return (bool(ma.plans) and bool(mb.plans)
                    and ma.at_goal(goal_a, TOL_M, 0.01, 0.5, since)
                    and mb.at_goal(goal_b, TOL_M, 0.01, 0.5, since))

        ta, tb = ma.odom_stamps[-1], mb.odom_stamps[-1]
        ok = ma.spin_until(lambda: both_there() or any(s.dead() for s in stacks) or (
            ma.odom_stamps[-1] > ta + GOAL_TIMEOUT_S and mb.odom_stamps[-1] > tb + GOAL_TIMEOUT_S),
            WALL_CAP_S) and both_there()
        sa = ma.summary(goal_a, since)
        sb = mb.summary(goal_b, since)
        print('robot a:', *sa.lines(), 'robot b:', *sb.lines(), sep='\n  ')
        assert not any(s.dead() for s in stacks), [s.dead() for s in stacks]
        assert ok, f'a: {sa.lines()}\nb: {sb.lines()}'
        assert len(ma.plans) == 1 and len(mb.plans) == 1, \
            'each stack planned once: its own goal only (no crosstalk)'
        assert len(ma.contact_paths) == 1 and len(mb.contact_paths) == 1
        after = [m.lockstep_timeouts(s, WALL_CAP_S) for m, s in zip((ma, mb), stacks)]
        assert after == timeouts, (
            f"every plant step of both robots waits for its own controller's command: "
            f'lockstep timeouts {timeouts} -> {after}; controller odom_misses '
            f'{[_controller_value(m, s, "odom_misses") for m, s in zip((ma, mb), stacks)]}')
        xa, ya = ma.position()
        xb, yb = mb.position()
        assert math.hypot(xa - goal_b[0], ya - goal_b[1]) > 0.5, "a did not go to b's goal"
        assert math.hypot(xb - goal_a[0], yb - goal_a[1]) > 0.5, "b did not go to a's goal"
        assert all(s.stop() for s in stacks), [s.return_codes for s in stacks]
    finally:
        for m in monitors:
            m.close()
        for s in stacks:
            s.stop()
