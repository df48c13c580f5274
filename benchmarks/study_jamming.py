"""
Study how well the static jamming test predicts the outcome of held pushes.

For each shipped scenario with fixels and each candidate push, the static
prediction of ``seating_planner.execution.jamming`` (jam: a proper subset of the
contacts holds the held wrench; seat: only all of them do; escape: not even
all of them) at the seated contacts and at the start contacts, against the
held-push outcome in MuJoCo and in ``multistep`` (the outcomes of
``study_engine_agreement.py``; ``--load FILE`` reuses its ``--save`` output).
Prints confusion tables.  Run with ``.venv/bin/python benchmarks/study_jamming.py``.
"""

import argparse
from collections import Counter
import datetime
import json
import os
from pathlib import Path
import platform

import numpy as np
from seating_planner.execution.jamming import (
    can_hold, contacts_at, held_wrench, jam_friction_share, jamming_subset)
from seating_planner.pushing.candidates import Candidate
from seating_planner.scenario import load_scenario
from study_engine_agreement import outcomes_for, ROOT, SCENARIOS

KINDS = ('seated', 'jammed', 'left', 'moving')
CLASSES = ('seat', 'jam', 'escape')


def predict(points, normals, friction, wrench) -> str:
    """Return 'jam', 'seat' or 'escape' for a held wrench at the given contacts."""
    if jamming_subset(points, normals, friction, wrench) is not None:
        return 'jam'
    return 'seat' if can_hold(points, normals, friction, wrench) else 'escape'


def shares(title: str, values, outcomes) -> None:
    """Print the jam friction shares of the predicted jams, by outcome."""
    by = {}
    for v, k in zip(values, outcomes):
        if v is not None:
            by.setdefault(k == 'seated', []).append(v)
    text = '; '.join(f'{"seated" if key else "not seated"}: '
                     + ' '.join(f'{v:.2f}' for v in sorted(vals))
                     for key, vals in sorted(by.items(), reverse=True))
    print(f'  {title}: friction share a jam needs (s: jam at s * mu) -- {text}')


def table(title: str, pairs) -> None:
    """Print a confusion table of (predicted class, outcome) pairs."""
    count = Counter(pairs)
    print(f'{title}\n  {"predicted":<9}' + ''.join(f'{k:>9}' for k in KINDS) + f'{"total":>8}')
    for c in CLASSES:
        row = [count[(c, k)] for k in KINDS]
        print(f'  {c:<9}' + ''.join(f'{v:>9}' for v in row) + f'{sum(row):>8}')
    seat_row = sum(count[('seat', k)] for k in KINDS)
    jam_row = sum(count[('jam', k)] for k in KINDS)
    seated = sum(count[(c, 'seated')] for c in CLASSES)
    print(f'  seats when predicted seat {count[("seat", "seated")]}/{seat_row}; '
          f'fails when predicted jam {jam_row - count[("jam", "seated")]}/{jam_row}; '
          f'of {seated} seating pushes, {count[("seat", "seated")]} predicted seat')


def main() -> None:
    """Print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--load', type=Path, action='append',
                        help='outcomes saved by study_engine_agreement.py --save')
    parser.add_argument('--scenario', choices=SCENARIOS, action='append')
    args = parser.parse_args()
    print(f'# jamming prediction, {datetime.datetime.now().isoformat(timespec="seconds")}, '
          f'{platform.machine()} {os.cpu_count()} cores (shared), Python '
          f'{platform.python_version()}')
    if args.load:
        results = [r for p in args.load for r in json.loads(p.read_text())]
    else:
        results = [outcomes_for(name) for name in (args.scenario or SCENARIOS)]
    for data in results:
        scenario = load_scenario(ROOT / 'config' / 'scenarios' / f'{data["scenario"]}.yaml')
        part = scenario.problem.part
        start = np.asarray(part.pose, dtype=float)
        seated_contacts = contacts_at(part.boundary, scenario.fixels)
        start_contacts = {n: contacts_at(part.boundary, scenario.fixels, start, n)
                          for n in ('fixel', 'surface')}
        rows = data['rows']
        pred_seated, pred_start, share = [], {'fixel': [], 'surface': []}, []
        pred_turning = []
        for row in rows:
            cand = Candidate(np.array(row['position']), np.array(row['direction']),
                             row['segment'], row['tau'], row['source'])
            # as simulated: the wrench fixed in the fixture frame at its start value
            wrench = held_wrench(cand, start)
            pred_seated.append(predict(*seated_contacts, wrench))
            pred_turning.append(predict(*seated_contacts, held_wrench(cand)))
            share.append(jam_friction_share(*seated_contacts, wrench)
                         if pred_seated[-1] == 'jam' else None)
            for n, contacts in start_contacts.items():
                pred_start[n].append(predict(*contacts, wrench))
        print(f'\n## {data["scenario"]}: {len(rows)} candidates')
        table('at the seated contacts, wrench as simulated (fixed at its start value) vs MuJoCo',
              zip(pred_seated, (r['mujoco'] for r in rows)))
        shares('MuJoCo', share, (r['mujoco'] for r in rows))
        table('at the seated contacts, wrench turned with the part to the goal vs MuJoCo',
              zip(pred_turning, (r['mujoco'] for r in rows)))
        table('at the start contacts (fixel normals) vs MuJoCo',
              zip(pred_start['fixel'], (r['mujoco'] for r in rows)))
        table('at the start contacts (surface normals) vs MuJoCo',
              zip(pred_start['surface'], (r['mujoco'] for r in rows)))
        simulated = [i for i, r in enumerate(rows) if r['fixel'] != 'cannot-rest-seated']
        table(f'at the seated contacts vs multistep (fixel normal; the {len(simulated)} '
              f'candidates simulated there)',
              ((pred_seated[i], rows[i]['fixel']) for i in simulated))
        table('at the seated contacts vs multistep (surface normal)',
              ((pred_seated[i], rows[i]['surface']) for i in simulated))
        shares('multistep, surface normal', share, (r['surface'] for r in rows))


if __name__ == '__main__':
    main()
