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

"""The README is the truth about setup and interfaces: keep it equal to what the code does."""

from pathlib import Path

from ros_sphere_robot.tools import param_table

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / 'README.md').read_text()


def test_parameter_tables_match_the_nodes_declarations(ros_context):
    start, end = README.index(param_table.BEGIN), README.index(param_table.END)
    in_readme = README[start:end + len(param_table.END)] + '\n'
    generated = param_table.tables()
    assert in_readme == generated, (
        'README parameter tables are out of date; regenerate with '
        '`python -m ros_sphere_robot.tools.param_table` and paste:\n' + generated)


def test_every_stack_node_has_a_parameter_table():
    for exe, _, _ in param_table.NODES:
        assert f'#### `{exe}`' in README, f'no parameter table for {exe}'


def test_the_two_commands_exist_and_ci_runs_the_test_command():
    for cmd in ('bash scripts/run_stack.sh', 'bash scripts/test.sh'):
        assert cmd in README, f'README lacks the command {cmd!r}'
        assert (ROOT / cmd.split()[1]).is_file()
    assert 'bash scripts/test.sh' in (ROOT / '.ci' / 'run').read_text()


def test_every_topic_of_the_stack_is_in_the_interface_table():
    for topic in ('goal_path', 'goal_pose', 'contact_path', 'planned_trajectory',
                  'planned_shell_trajectory', 'planned_path', 'odom', 'joint_states',
                  'effort_cmd', 'diagnostics', 'markers', '/clock'):
        assert f'| `{topic}` |' in README, f'topic {topic} missing from the README table'
