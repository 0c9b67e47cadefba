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
``bag_report``: plots and metrics of one run from its bag (live or offline).

Reads a bag (directory or ``.mcap``) with the ROS-free readers of
:mod:`ros_sphere_robot.bag` (no ROS installation is needed) and writes, into
``--output`` (default ``<bag>/report``), the figures of :mod:`~.plots` (``--no-plots``: none)
and ``metrics.json``, the metrics of :mod:`~.analysis` plus ``recovered`` (whether this run
recovered the bag); the metrics are also printed.

A bag whose recorder was killed (no summary) is first recovered into a finished bag
(:func:`ros_sphere_robot.bag.open_bag`: every flushed chunk is kept) and the report
says so in one line; a bag still being recorded, a read-only one, or any with
``--no-recover`` is read as it is, up to its last flushed chunk.

This module holds the command line, :func:`main`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import time
from typing import Any, Callable, Sequence

from ros_sphere_robot.bag import BagError, open_bag
from ros_sphere_robot.tools.bag_report.analysis import compute_metrics, load_series
from ros_sphere_robot.tools.bag_report.plots import plot_report

__all__ = ['main']


def _progress_printer(stream: Any) -> Callable[[int, int], None]:
    state = {'last': 0.0}

    def show(done: int, total: int) -> None:
        now = time.monotonic()
        if done < total and now - state['last'] < 0.5:
            return
        state['last'] = now
        pct = 100.0 * done / total if total else 100.0
        stream.write(f'\rbag_report: {done}/{total} messages ({pct:5.1f} %)')
        if done >= total:
            stream.write('\n')
        stream.flush()
    return show


def _format(metrics: dict[str, Any]) -> str:
    def fmt(v: Any) -> str:
        if isinstance(v, float):
            return f'{v:.6g}'
        if isinstance(v, list):
            return '[' + ', '.join(fmt(x) for x in v) + ']'
        if isinstance(v, dict):
            return ', '.join(f'{k}: {fmt(x)}' for k, x in v.items())
        return str(v)
    return '\n'.join(f'{k:26s} {fmt(v)}' for k, v in metrics.items())


def main(argv: Sequence[str] | None = None) -> int:
    """Write the plots and the metrics of one bag; print the metrics."""
    parser = argparse.ArgumentParser(
        prog='bag_report', description=__doc__.strip().split('\n\n')[0],
        epilog='Example: bag_report bags/run1 -o report/ --namespace /robot1')
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('-o', '--output', help='output directory (default <bag>/report)')
    parser.add_argument('--namespace', help='robot namespace (default: that of */odom)')
    parser.add_argument('--no-plots', action='store_true', help='metrics only')
    parser.add_argument('--quiet', action='store_true', help='no progress line')
    parser.add_argument('--recover', action=argparse.BooleanOptionalAction, default=True,
                        help='rewrite a bag whose recorder was killed into a finished one '
                             'first, keeping every flushed chunk (default); --no-recover '
                             'reads it as it is')
    args = parser.parse_args(None if argv is None else list(argv)[1:])
    try:
        opened = open_bag(args.bag, recover=args.recover)
        if opened.note:
            print(f'bag_report: {opened.note}', flush=True)
        series = load_series(args.bag, args.namespace,
                             None if args.quiet else _progress_printer(sys.stderr))
    except BagError as exc:
        print(f'bag_report: {exc}', file=sys.stderr)
        return 1
    bag = Path(args.bag)
    output = Path(args.output) if args.output else (bag if bag.is_dir() else bag.parent) / \
        'report'
    output.mkdir(parents=True, exist_ok=True)
    metrics = compute_metrics(series)
    metrics['recovered'] = opened.recovered
    (output / 'metrics.json').write_text(json.dumps(metrics, indent=2) + '\n')
    if not args.no_plots:
        for path in plot_report(series, output):
            print(f'wrote {path}')
    print(f'wrote {output / "metrics.json"}')
    print(_format(metrics))
    return 0
