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
offline_run: the in-process pipeline writes a live-compatible, deterministic bag of a good run.

One 0.6 m straight run is made once per module (the plan and the 200 Hz closed loop take a few
seconds); the tests check its bag against the stack's interface (topics, types, schemas, type
hashes, QoS), its physics (the robot ends at the goal, tracks the plan, the reference in the
bag is the plan), determinism, and that ``bag_report`` and the player's reader accept it.
"""

from dataclasses import replace
import os
from pathlib import Path
import subprocess
import sys
import time

from ament_index_python.packages import get_package_prefix
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import deserialize_message

from ros_sphere_robot import bag as rec
from ros_sphere_robot.adapters.recording import message_class
from ros_sphere_robot.core.perturbations import MeasurementNoise
from ros_sphere_robot.tools import bag_report, offline_run

from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

STORE = get_typestore(Stores.ROS2_JAZZY)
GOAL = [[0.6, 0.0]]
SETTINGS = offline_run.load_settings()  # the installed configs, as the live stack
STACK = {'goal_path': 'nav_msgs/msg/Path', 'contact_path': 'nav_msgs/msg/Path',
         'planned_trajectory': 'trajectory_msgs/msg/JointTrajectory',
         'planned_shell_trajectory': 'trajectory_msgs/msg/MultiDOFJointTrajectory',
         'planned_path': 'nav_msgs/msg/Path', 'odom': 'nav_msgs/msg/Odometry',
         'joint_states': 'sensor_msgs/msg/JointState',
         'effort_cmd': 'std_msgs/msg/Float64MultiArray',
         'markers': 'visualization_msgs/msg/MarkerArray',
         'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}
LATCHED = {'goal_path', 'contact_path', 'planned_trajectory', 'planned_shell_trajectory',
           'planned_path'}


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    bag = tmp_path_factory.mktemp('offline') / 'run'
    return offline_run.run_offline(GOAL, bag, '/robot3', SETTINGS, settle_s=1.0, seed=4)


def test_bag_has_the_live_stacks_topics_types_schemas_and_qos(run):
    types = rec.TypeLibrary()
    expected = {f'/robot3/{k}': v for k, v in STACK.items()} | {
        '/clock': 'rosgraph_msgs/msg/Clock'}
    with open(run.bag.files[0], 'rb') as f:
        summary = make_reader(f).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    assert {t: summary.schemas[c.schema_id].name for t, c in channels.items()} == expected
    for topic, ch in channels.items():
        schema = summary.schemas[ch.schema_id]
        assert schema.encoding == 'ros2msg'
        assert schema.data.decode() == types.schema_text(schema.name), (
            'the schema must be the one a live recording stores')
        assert ch.metadata['topic_type_hash'] == STORE.hash_rihs01(schema.name)
        (qos,) = rec.parse_qos_yaml(ch.metadata['offered_qos_profiles'])
        rel = topic.rsplit('/', 1)[-1]
        assert qos.latched == (rel in LATCHED), f'{topic}: latched exactly like the live node'
        assert qos.reliability == 'reliable'
    with Reader(run.bag.path) as reader:
        n = 0
        for conn, _, data in reader.messages():
            STORE.deserialize_cdr(bytes(data), conn.msgtype)
            n += 1
    assert n == run.bag.message_count, 'rosbags decodes every message'


def test_run_reaches_the_goal_and_the_bag_holds_the_plan(run):
    assert run.final_error_m < 0.01, f'the closed loop ends within 1 cm: {run.final_error_m}'
    assert run.goal == pytest.approx((0.6, 0.0))
    assert run.simulated_s == pytest.approx(run.plan_start_s + run.plan_duration_s + 1.0)
    assert run.plan_start_s == pytest.approx(SETTINGS.start_delay_s)
    series = bag_report.load_series(run.bag.path)
    m = bag_report.compute_metrics(series)
    assert m['final_error_m'] == pytest.approx(run.final_error_m, abs=2e-3), (
        'the report, from measured odometry, agrees with the true final state within noise')
    assert m['rms_error_m'] < 0.02, 'the robot tracks the plan'
    assert m['dropped'] == {'odom': 0, 'joint_states': 0, 'effort_cmd': 0}
    assert m['rates_hz']['odom'] == pytest.approx(200.0, rel=1e-6)
    assert series.shell_p[-1, :2] == pytest.approx([0.6, 0.0], abs=1e-6), (
        'the planned shell trajectory in the bag ends at the goal')
    stamps = series.odom_t
    assert stamps[0] == series.ref_t[0], 'the closed loop starts with the plan (sim time)'
    assert np.all(np.diff(stamps) == 5_000_000), '200 Hz in simulated time, no gap'


def test_same_seed_gives_the_same_bag(tmp_path):
    noisy = replace(SETTINGS, perturbations=replace(
        SETTINGS.perturbations, noise=MeasurementNoise(position=1e-3, orientation=2e-3)))
    run = offline_run.run_offline(GOAL, tmp_path / 'first', '/robot3', noisy, settle_s=1.0,
                                  seed=4)
    again = offline_run.run_offline(GOAL, tmp_path / 'again', '/robot3', noisy, settle_s=1.0,
                                    seed=4)
    a = list(rec.iter_messages(run.bag.path))
    b = list(rec.iter_messages(again.bag.path))
    assert [(m.topic, m.log_time_ns) for m in a] == [(m.topic, m.log_time_ns) for m in b]
    # Compared as messages: rclpy's serializer leaves CDR padding bytes uninitialised.
    for ma, mb in zip(a, b):
        cls = message_class(ma.type)
        assert deserialize_message(ma.data, cls) == deserialize_message(mb.data, cls), (
            f'{ma.topic} at {ma.log_time_ns}: an offline run is deterministic')
    other = offline_run.run_offline(GOAL, tmp_path / 'other', '/robot3', noisy, settle_s=1.0,
                                    seed=5)
    odom_a = [deserialize_message(m.data, Odometry) for m in a if m.topic.endswith('/odom')]
    odom_c = [deserialize_message(m.data, Odometry)
              for m in rec.iter_messages(other.bag.path, ['/robot3/odom'])]
    assert len(odom_a) == len(odom_c)
    assert any(oa.pose.pose.position.x != oc.pose.pose.position.x
               for oa, oc in zip(odom_a, odom_c)), 'another seed draws other noise'
    assert abs(run.final_error_m - other.final_error_m) < 0.01, (
        'another noise seed changes the run only within the noise')


def test_cli_help_and_a_bad_goal(tmp_path):
    exe = Path(get_package_prefix('ros_sphere_robot')) / 'lib' / 'ros_sphere_robot' / \
        'offline_run'
    out = subprocess.run([str(exe), '--help'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.startswith('usage:')
    assert offline_run.main(['offline_run', 'nan,0', '-o', str(tmp_path / 'bad')]) == 1


def test_the_tool_imports_no_node_module():
    """Its parameters come from ``params``, its QoS from ``adapters.qos``: no node is loaded."""
    probe = ('import sys, ros_sphere_robot.tools.offline_run\n'
             'print(" ".join(sorted(m for m in sys.modules\n'
             '                      if m.startswith("ros_sphere_robot.nodes"))))\n')
    res = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == '', f'offline_run imports {res.stdout.strip()}'


def test_live_nodes_on_the_same_plan_agree_with_the_offline_run(run, ros_context, tmp_path):
    """
    The real plant_sim and fat_controller nodes, fed the offline run's plan, track alike.

    The nodes run in-process in one executor with their installed configs, the plant driving
    /clock in lockstep with the controller, which computes on every state
    (``trigger_on_state``): the harness's timing, as the main job runs. The plan messages are
    the offline bag's, restamped to the current simulated time. The recorder records the live
    run; its odometry, aligned on the plan start, must agree with the offline odometry within
    10 um (RMS and at the end; measured 5e-15 to 3e-8 m RMS, at most 9e-7 m at the end).
    """
    from ament_index_python.packages import get_package_share_directory
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from ros_sphere_robot.adapters.qos import LATCHED_QOS
    from ros_sphere_robot.nodes.fat_controller_node import FatControllerNode
    from ros_sphere_robot.nodes.mcap_recorder_node import McapRecorderNode
    from ros_sphere_robot.nodes.plant_sim_node import PlantSimNode
    from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

    ns = f'/live{os.getpid()}'
    share = Path(get_package_share_directory('ros_sphere_robot')) / 'config'

    def cli(node):
        return ['--ros-args', '--params-file', str(share / f'{node}.yaml')]

    plant = PlantSimNode(context=ros_context, namespace=ns, cli_args=cli('plant_sim'),
                         parameter_overrides=[Parameter('publish_clock', value=True),
                                              Parameter('lockstep', value=True),
                                              Parameter('real_time_factor', value=0.25)])
    ctrl = FatControllerNode(context=ros_context, namespace=ns, cli_args=cli('fat_controller'),
                             parameter_overrides=[Parameter('use_sim_time', value=True),
                                                  Parameter('trigger_on_state', value=True)])
    bag = tmp_path / 'live'
    recorder = McapRecorderNode([Parameter('bag_name', value=str(bag)),
                                 Parameter('topics', value='odom, joint_states, effort_cmd, '
                                                           'planned_*'),
                                 Parameter('discovery_period_s', value=0.1),
                                 Parameter('use_sim_time', value=True)],
                                namespace=ns, context=ros_context)
    probe = Node('plan_source', namespace=ns, context=ros_context)
    odom_stamps = []
    probe.create_subscription(Odometry, 'odom',
                              lambda m: odom_stamps.append(m.header.stamp.sec * 10**9
                                                           + m.header.stamp.nanosec), 50)
    pub_j = probe.create_publisher(JointTrajectory, 'planned_trajectory', LATCHED_QOS)
    pub_s = probe.create_publisher(MultiDOFJointTrajectory, 'planned_shell_trajectory',
                                   LATCHED_QOS)
    executor = SingleThreadedExecutor(context=ros_context)
    for n in (plant, ctrl, recorder, probe):
        executor.add_node(n)

    def spin_until(cond, timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not cond():
            executor.spin_once(timeout_sec=0.01)
        return cond()

    try:
        wanted = {f'{ns}/odom', f'{ns}/effort_cmd'}
        assert spin_until(lambda: wanted <= set(recorder.recorded_topics) and
                          len(odom_stamps) > 20, 60.0), 'the live nodes did not come up'
        plans = {m.topic.rsplit('/', 1)[-1]: m for m in rec.iter_messages(run.bag.path)
                 if 'planned_' in m.topic and 'path' not in m.topic}
        jt = deserialize_message(plans['planned_trajectory'].data, JointTrajectory)
        st = deserialize_message(plans['planned_shell_trajectory'].data,
                                 MultiDOFJointTrajectory)
        offline_start = jt.header.stamp.sec * 10**9 + jt.header.stamp.nanosec
        # Stamped now, as the generator stamps a plan when it publishes it (the plan itself
        # rests for start_delay_s before the motion).
        live_start = odom_stamps[-1]
        for msg in (jt, st):
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(live_start, 10**9)
        pub_j.publish(jt)
        pub_s.publish(st)
        end_ns = live_start + int(run.simulated_s * 1e9)
        assert spin_until(lambda: odom_stamps[-1] >= end_ns, 120.0), 'the run did not finish'
    finally:
        recorder.finish()
        executor.shutdown()
        for n in (plant, ctrl, recorder, probe):
            n.destroy_node()

    def track(path, topic, start):
        out = []
        for m in rec.iter_messages(path, [topic]):
            o = deserialize_message(m.data, Odometry)
            t = o.header.stamp.sec * 10**9 + o.header.stamp.nanosec - start
            out.append((t * 1e-9, o.pose.pose.position.x, o.pose.pose.position.y))
        return np.array(out)

    off = track(run.bag.path, '/robot3/odom', offline_start)
    live = track(bag, f'{ns}/odom', live_start)
    window = (off[:, 0] >= 0.0) & (off[:, 0] <= run.simulated_s)
    t = off[window, 0]
    diff = np.hypot(np.interp(t, live[:, 0], live[:, 1]) - off[window, 1],
                    np.interp(t, live[:, 0], live[:, 2]) - off[window, 2])
    rms, final = float(np.sqrt(np.mean(diff ** 2))), float(diff[-1])
    print(f'live vs offline over {len(t)} samples: RMS {rms:.3g} m, final {final:.3g} m, '
          f'max {diff.max():.3g} m', file=sys.stderr)
    assert rms < 1e-5 and final < 1e-5, (
        f'live and offline runs of the same plan must agree within 10 um: RMS {rms:.3g} m, '
        f'final {final:.3g} m')
