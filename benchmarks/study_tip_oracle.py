"""
The robot-tip planner against the independent tip oracle (test/mujoco_oracle.py).

For each fixture (the shipped scenarios of config/scenarios/verified/ and the
unseen ones of test/problems.py, under a real cell's errors) and each tip (round
1 % of the size, flat plate 25 %): the verified plan's status and time; each
reported claim beside the oracle's ``seat_rate_tip`` on 64 fresh draws; and the
oracle's own dense search (``best_push_tip``).  Then the earlier model's top
pushes (config/scenarios/verified_small/, a force applied to the part) done by
each tip, measured by the oracle and by the library's engine.  These are the
figures of README.md and doc/verification.md.

Usage: ``.venv/bin/python benchmarks/study_tip_oracle.py [--no-dense] [--only NAME]``
(about 20 minutes on the 2-core machine; ``--no-dense`` skips the dense searches).
"""

import argparse
import copy
import datetime
import os
from pathlib import Path
import platform
import sys
import tempfile
import time

import numpy as np
from seating_planner.execution.verification import verify_pushes
from seating_planner.execution.verified_plan import push_spec, scenario_tip
from seating_planner.planner import Planner
from seating_planner.scenario import load_scenario, scenario_from_dict
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
import mujoco_oracle  # noqa: E402, I100
from problems import UNSEEN_VERIFIED  # noqa: E402, I100

SHIPPED = ('rectangle_fixels', 'l_bracket', 'curved_bspline')
TIPS = ('round', 'flat')


def _size(doc) -> float:
    return max(abs(v) for p in doc['part']['boundary']['points'] for v in p)


def _oracle_tip(shape: str, size: float) -> dict:
    return {'shape': 'round', 'radius': 0.01 * size} if shape == 'round' else \
        {'shape': 'flat', 'width': 0.25 * size}


def _fixtures():
    """Yield (name, document) under a real cell's errors."""
    for name in SHIPPED:
        yield name, yaml.safe_load((ROOT / 'config' / 'scenarios' / 'verified' /
                                    f'{name}.yaml').read_text(encoding='utf-8'))
    for name, base in UNSEEN_VERIFIED.items():
        doc = copy.deepcopy(base)
        size = _size(doc)
        doc['verify'].update(pose_uncertainty=[0.01 * size, 0.01 * size, 0.02],
                             friction_uncertainty=0.3, pusher_friction_uncertainty=0.3)
        yield name, doc


def claims_against_the_oracle(folder: Path, dense: bool, only: str) -> None:
    print('\n1. Verified plans with a tip: claimed / oracle (64 fresh draws) per reported push')
    for name, base in _fixtures():
        if only and name != only:
            continue
        for shape in TIPS:
            doc = copy.deepcopy(base)
            doc['pusher']['tip'] = {'shape': shape}
            path = folder / f'{name}_{shape}.yaml'
            path.write_text(yaml.safe_dump(doc), encoding='utf-8')
            start = time.perf_counter()
            result = Planner().plan(scenario_from_dict(doc))
            elapsed = time.perf_counter() - start
            tip = _oracle_tip(shape, _size(doc))
            error = doc['verify'].get('pusher_friction_uncertainty', 0.0)
            rows = []
            for push in (p for p in result.push_points if p.rollouts):
                rate = mujoco_oracle.seat_rate_tip(
                    path, push.position, push.direction, float(np.linalg.norm(push.force)),
                    tip, rollouts=64, pusher_friction_uncertainty=error)
                rows.append((push, rate))
            top, top_rate = rows[0]
            worst = max(abs(p.success_rate - r) for p, r in rows)
            line = (f'{name:<17} {shape:<5} plan {elapsed:6.1f} s  {result.status:<15} top '
                    f'{top.source} ({top.position[0]:.3f}, {top.position[1]:.3f}) along '
                    f'({top.direction[0]:.3f}, {top.direction[1]:.3f}): '
                    f'{top.success_rate:.2f} / {top_rate:.2f}; {len(rows)} claims, largest '
                    f'|claimed - oracle| {worst:.3f}')
            if dense:
                best, _ = mujoco_oracle.best_push_tip(path, tip,
                                                      pusher_friction_uncertainty=error)
                line += f'; dense search best {best[2]:.2f}'
            print(line, flush=True)


def earlier_pushes_by_a_tip(only: str) -> None:
    print('\n2. The earlier model (verified_small: a force applied to the part, small errors):'
          ' its top push done by a tip, oracle (library engine)')
    for name in SHIPPED:
        if only and name != only:
            continue
        path = ROOT / 'config' / 'scenarios' / 'verified_small' / f'{name}.yaml'
        scenario = load_scenario(path)
        size = float(scenario.problem.part.boundary.scale)
        top = Planner().plan(scenario).push_points[0]
        force = float(np.linalg.norm(top.force))
        applied = mujoco_oracle.seat_rate(path, top.position, top.direction, force)
        cells = [f'applied {applied:.2f}']
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
        for shape in TIPS:
            doc['pusher']['tip'] = {'shape': shape}
            tipped = scenario_from_dict(doc)
            oracle = mujoco_oracle.seat_rate_tip(path, top.position, top.direction, force,
                                                 _oracle_tip(shape, size), rollouts=64)
            v, part = tipped.verify, tipped.problem.part
            run = verify_pushes(part, tipped.fixels, [push_spec(tipped, top)], 64,
                                v.pose_uncertainty, v.friction_uncertainty, 'hold',
                                tipped.execution.seat_tolerance * size, 1, seed=99,
                                tip=scenario_tip(tipped), pusher_friction=tipped.pusher.friction)
            stats = run.trials[0].stats
            cells.append(f'{shape} {oracle:.2f} ({stats.seated / stats.n:.2f})')
        print(f'{name:<17} {top.source} ({top.position[0]:.3f}, {top.position[1]:.3f}) along '
              f'({top.direction[0]:.3f}, {top.direction[1]:.3f}), claimed '
              f'{top.success_rate:.2f}: ' + ', '.join(cells), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--no-dense', action='store_true', help="skip the oracle's searches")
    parser.add_argument('--only', default='', help='one fixture by name')
    args = parser.parse_args()
    load = os.getloadavg()
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M')
    print(f'study_tip_oracle: {platform.node()} {platform.machine()} {os.cpu_count()} cores, '
          f'Python {platform.python_version()}, {now} UTC, '
          f'load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}')
    with tempfile.TemporaryDirectory() as folder:
        claims_against_the_oracle(Path(folder), not args.no_dense, args.only)
    earlier_pushes_by_a_tip(args.only)


if __name__ == '__main__':
    main()
