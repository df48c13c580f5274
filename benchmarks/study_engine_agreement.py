"""
Study how often multistep and MuJoCo agree, push by push, on held candidate pushes.

For each shipped scenario with fixels, every candidate of
``seating_planner.pushing.candidates.generate_candidates`` (seeded by the ranked
pushes) is held from the nominal start in MuJoCo (``verification.RolloutEngine``,
one rollout, nominal friction) and in ``multistep`` with the fixel's and with
the part surface's contact normal; prints the outcomes and the agreement on
seated / not.  ``--save FILE`` keeps the outcomes (JSON) for
``study_jamming.py``.  Run with ``.venv/bin/python benchmarks/study_engine_agreement.py``
(tens of minutes: multistep is slow; ``--scenario NAME`` runs one).
"""

import argparse
from collections import Counter
import datetime
import json
import os
from pathlib import Path
import platform
import time

import numpy as np
from seating_planner.dynamics.rigid_multistep import fixel_state, simulate_multistep
from seating_planner.execution.jamming import can_hold, contacts_at, held_wrench
from seating_planner.execution.verification import (
    hold_force, HOLD_TIME_SCALE, LEAVE_ANGLE, LEAVE_RTOL, PushSpec, REST_RTOL, RolloutEngine)
from seating_planner.planner import Planner
from seating_planner.pushing.candidates import generate_candidates
from seating_planner.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ('rectangle_fixels', 'curved_bspline', 'l_bracket')
#: Directions per cone (candidates.generate_candidates' n_directions).
DIRECTIONS = 3
#: Held time [s] and sub-steps of a multistep rollout (2 ms sub-steps); the hold force
#: moves a free part by half its size in HOLD_TIME_SCALE = 0.5 s.
HOLD_TIME = 3.0
SUBSTEPS = 1500
NORMALS = ('fixel', 'surface')


def load(name: str):
    """Return the scenario, its candidates and the seat tolerance."""
    scenario = load_scenario(ROOT / 'config' / 'scenarios' / f'{name}.yaml')
    part = scenario.problem.part
    seeds = Planner().plan(scenario).push_points
    candidates = generate_candidates(part.boundary, part.pose, scenario.pusher.friction,
                                     seeds=seeds, n_directions=DIRECTIONS)
    execution = getattr(scenario, 'execution', None)
    tol = float(getattr(execution, 'seat_tolerance', 1e-3))
    return scenario, candidates, tol


def classify(part, fixels, pose, velocity, start, tol: float) -> str:
    """Classify an end state as verification does: seated / jammed / left / moving."""
    size = float(part.boundary.scale)
    if (np.hypot(*(pose[:2] - start[:2])) > LEAVE_RTOL * size
            or abs(pose[2] - start[2]) > LEAVE_ANGLE):
        return 'left'
    gaps = fixel_state(part.boundary, pose, fixels).gaps
    speed = np.hypot(velocity[0], velocity[1]) + abs(velocity[2]) * size
    if np.all(np.isfinite(gaps)) and np.all(gaps <= tol):
        return 'seated'
    if speed >= REST_RTOL * size / HOLD_TIME_SCALE:
        return 'moving'
    if not np.any(np.isfinite(gaps) & (gaps <= tol)):
        return 'left'
    return 'jammed'


def multistep_outcome(scenario, cand, tol: float, normal: str) -> str:
    """Hold the candidate for HOLD_TIME in multistep; classify the end."""
    part, fixels = scenario.problem.part, scenario.fixels
    start = np.asarray(part.pose, dtype=float)
    wrench = held_wrench(cand, start, hold_force(part))
    result = simulate_multistep(part, fixels, wrench * HOLD_TIME, HOLD_TIME, SUBSTEPS,
                                tol=tol, contact_normal=normal)
    return classify(part, fixels, result.final_pose, result.velocities[-1], start, tol)


def mujoco_outcomes(scenario, candidates, tol: float) -> list:
    """Hold every candidate in MuJoCo from the nominal start; return the outcome kinds."""
    part, fixels = scenario.problem.part, scenario.fixels
    force = hold_force(part)
    mu = np.array([f.friction for f in fixels], dtype=float)
    start = np.asarray(part.pose, dtype=float)
    jobs = [(PushSpec(c.position, c.direction, force), 0, start, mu) for c in candidates]
    with RolloutEngine(part, fixels, 'hold', tol, nthread=2) as engine:
        outcomes, _ = engine.run(jobs)
    return [(o.kind, o.time) if o is not None else ('unfinished', float('nan'))
            for o in outcomes]


def outcomes_for(name: str, limit: int = 0) -> dict:
    """Return the candidates and their outcomes in every engine for one scenario."""
    scenario, candidates, tol = load(name)
    if limit:
        candidates = candidates[::max(1, len(candidates) // limit)][:limit]
    boundary = scenario.problem.part.boundary
    points, normals, friction = contacts_at(boundary, scenario.fixels)
    start = time.perf_counter()
    mujoco = mujoco_outcomes(scenario, candidates, tol)
    t_mujoco = time.perf_counter() - start
    rows = []
    start = time.perf_counter()
    for cand, (mj, t_end) in zip(candidates, mujoco):
        holds = can_hold(points, normals, friction, held_wrench(cand))
        row = {'source': cand.source, 'segment': cand.segment, 'tau': cand.tau,
               'position': cand.position.tolist(), 'direction': cand.direction.tolist(),
               'holds_seated': holds, 'mujoco': mj, 'mujoco_time': t_end}
        for normal in NORMALS:
            # a push that all the seated contacts cannot hold cannot end at rest seated:
            # simulated anyway when MuJoCo seats it (a check of that argument)
            if holds or mj == 'seated':
                row[normal] = multistep_outcome(scenario, cand, tol, normal)
            else:
                row[normal] = 'cannot-rest-seated'
        rows.append(row)
    return {'scenario': name, 'seat_tolerance': tol, 'rows': rows,
            'mujoco_seconds': t_mujoco, 'multistep_seconds': time.perf_counter() - start}


def report(data: dict) -> None:
    """Print the agreement table of one scenario."""
    rows = data['rows']
    print(f'\n## {data["scenario"]}: {len(rows)} candidates '
          f'({dict(Counter(r["source"] for r in rows))}), seat tolerance '
          f'{data["seat_tolerance"]:g} m; MuJoCo {data["mujoco_seconds"]:.1f} s, '
          f'multistep {data["multistep_seconds"]:.0f} s (under load)')
    seat_times = [r['mujoco_time'] for r in rows if r['mujoco'] == 'seated']
    print(f'MuJoCo outcomes: {dict(Counter(r["mujoco"] for r in rows))}; seated by '
          f'{max(seat_times, default=float("nan")):.2f} s at the latest')
    simulated = [r for r in rows if r['fixel'] != 'cannot-rest-seated']
    skipped = [r for r in rows if r['fixel'] == 'cannot-rest-seated']
    print(f'simulated in multistep: {len(simulated)}; the other {len(skipped)} cannot be held '
          f'at the seated pose by all the contacts (MuJoCo seats '
          f'{sum(r["mujoco"] == "seated" for r in skipped)} of those)')
    for normal in NORMALS:
        agree = Counter((r['mujoco'] == 'seated', r[normal] == 'seated') for r in simulated)
        n = len(simulated)
        same = agree[(True, True)] + agree[(False, False)]
        print(f'multistep normal={normal:<7} seats {sum(r[normal] == "seated" for r in rows):3d};'
              f' agrees with MuJoCo on {same}/{n} ({same / max(n, 1):.0%}): both seat '
              f'{agree[(True, True)]}, only MuJoCo {agree[(True, False)]}, only multistep '
              f'{agree[(False, True)]}, neither {agree[(False, False)]}; outcomes '
              f'{dict(Counter(r[normal] for r in simulated))}')
    both = Counter((r['fixel'] == 'seated', r['surface'] == 'seated') for r in simulated)
    print(f'fixel vs surface normal in multistep: differ on '
          f'{both[(True, False)] + both[(False, True)]}/{len(simulated)}')


def main() -> None:
    """Run the scenarios and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--scenario', choices=SCENARIOS, action='append')
    parser.add_argument('--save', type=Path, help='write the outcomes (JSON)')
    parser.add_argument('--limit', type=int, default=0,
                        help='at most this many candidates per scenario (evenly picked)')
    parser.add_argument('--load', type=Path, action='append',
                        help='print saved outcomes instead of simulating')
    args = parser.parse_args()
    print(f'# engine agreement, {datetime.datetime.now().isoformat(timespec="seconds")}, '
          f'{platform.machine()} {os.cpu_count()} cores (shared), Python '
          f'{platform.python_version()}; held push, force m size / {HOLD_TIME_SCALE}^2, '
          f'multistep {HOLD_TIME} s in {SUBSTEPS} sub-steps, MuJoCo to rest or 12 s; '
          f'{DIRECTIONS} directions per cone')
    if args.load:
        results = [json.loads(p.read_text()) for p in args.load]
        results = [r for group in results for r in group]
    else:
        results = [outcomes_for(name, args.limit) for name in (args.scenario or SCENARIOS)]
        if args.save:
            args.save.write_text(json.dumps(results))
    for data in results:
        report(data)


if __name__ == '__main__':
    main()
