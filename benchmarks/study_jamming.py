"""
Study how well the static jamming test predicts the outcome of held pushes.

For each shipped scenario with fixels and each candidate push, the static
prediction of ``seating_planner.jamming`` (jam: a proper subset of the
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
from seating_planner.candidates import Candidate
from seating_planner.jamming import can_hold, contacts_at, held_wrench, jamming_subset
from seating_planner.scenario import load_scenario
from study_engine_agreement import outcomes_for, ROOT, SCENARIOS

KINDS = ('seated', 'jammed', 'left', 'moving')
CLASSES = ('seat', 'jam', 'escape')


def predict(points, normals, friction, wrench) -> str:
    """Return 'jam', 'seat' or 'escape' for a held wrench at the given contacts."""
    if jamming_subset(points, normals, friction, wrench) is not None:
        return 'jam'
    return 'seat' if can_hold(points, normals, friction, wrench) else 'escape'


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
        pred_seated, pred_start = [], {'fixel': [], 'surface': []}
        for row in rows:
            cand = Candidate(np.array(row['position']), np.array(row['direction']),
                             row['segment'], row['tau'], row['source'])
            pred_seated.append(predict(*seated_contacts, held_wrench(cand)))
            for n, contacts in start_contacts.items():
                pred_start[n].append(predict(*contacts, held_wrench(cand, start)))
        print(f'\n## {data["scenario"]}: {len(rows)} candidates')
        table('at the seated contacts vs MuJoCo',
              zip(pred_seated, (r['mujoco'] for r in rows)))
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


if __name__ == '__main__':
    main()
