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

"""gp_tables: the tables hold both swings' costs against the optimum, consistently."""

from ros_sphere_robot.tools.gp_tables import make_tables


def _rows(doc):
    """Yield the cells of every data row of the per-system tables."""
    for line in doc.splitlines():
        cells = [c.strip() for c in line.strip('|').split('|')]
        if line.startswith('| ') and len(cells) == 16 and cells[0] != 'T [s]':
            yield cells


def test_tables_report_both_swings_against_the_optimum():
    doc = make_tables(['cartpole', 'ballbot'], [0.3, 0.7], [1.0], 1, 1, 24, False, 'test')
    rows = list(_rows(doc))
    assert len(rows) == 4, 'two systems x two moves'
    for cells in rows:
        j_gp, j_opt = float(cells[4]), float(cells[5])
        ratio, ratio_star = float(cells[6]), float(cells[7].split()[0])
        assert abs(ratio - j_gp / j_opt) < 1e-4
        assert 1.0 - 1e-9 <= ratio_star <= ratio, 'optimum <= optimised swing <= B(4, 4)'
        assert ratio_star <= 1.01, 'the optimised swing is within 1 % at 30 and 70 % of reach'
    assert doc.count('Worst J_gp*/J_opt') == 2 and 'plan* (optimised swing)' in doc
