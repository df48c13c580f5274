"""
Fixture design: fixtures evaluated per second and the design's time, per engine.

For each shipped design file (``config/designs/``) the same search runs on 1 process
(``serial``), a local process pool of 2 and a local Ray with 2 workers; the script prints
a Markdown table (fixtures per second in the one-step stage and in MuJoCo, each stage's
time, the total) and checks that the three rankings are identical.  ``--oracle`` rolls the
top design's top push out 64 times in the independent oracle (``test/mujoco_oracle.py``).
``--resolution`` prints how the search grows with the plate's resolution (the L-bracket on
pitches 0.25, 0.125, 0.0833 m with pins of radius 0.025 m; sites, fixel sets and the
stages up to the one-step model; 1 process only up to 0.125 m).
``--quick`` screens 2 fixtures and verifies 1 (the table of doc/benchmarks.md says which).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_design.py [--quick] [--oracle]
        [--resolution] [--parts l_bracket ...] [--engines serial process ray]
"""

import argparse
import copy
import datetime
from pathlib import Path
import platform
import sys
import tempfile
import time

import numpy as np
from seating_planner.design.engines import make_engine
from seating_planner.design.report import ranking
from seating_planner.design.search import design_fixtures, load_design
from seating_planner.design.tasks import one_step_chunk
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
import mujoco_oracle  # noqa: E402, I100

PARTS = ('l_bracket', 'rectangle_fixels', 'curved_bspline')
ENGINES = ('serial', 'process', 'ray')


def oracle_rate(design: dict, rollouts: int = 64) -> float:
    """Return the independent oracle's seat rate of a design's top push."""
    doc = design['scenario']
    top = design['push_points'][0]
    size = max(abs(v) for p in doc['part']['boundary']['points'] for v in p)
    tip = doc.get('pusher', {}).get('tip') or {'shape': 'round'}
    tip = {'shape': 'round', 'radius': tip.get('radius') or 0.01 * size} \
        if tip.get('shape', 'round') == 'round' else \
        {'shape': 'flat', 'width': tip.get('width') or 0.25 * size}
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / 'design.yaml'
        path.write_text(yaml.safe_dump(doc))
        return mujoco_oracle.seat_rate_tip(
            path, top['position'], top['direction'], float(np.linalg.norm(top['force'])), tip,
            rollouts=rollouts,
            pusher_friction_uncertainty=doc['verify']['pusher_friction_uncertainty'])


def run(doc: dict, engine_name: str, workers: int):
    """Return the design result of ``doc`` on an engine, and its wall time [s]."""
    engine = make_engine(engine_name, workers)
    try:
        if engine_name == 'ray':        # start Ray and its workers before the clock (~10 s)
            engine.map(one_step_chunk, [({}, [])] * workers)
        start = time.perf_counter()
        result = design_fixtures(copy.deepcopy(doc), engine)
        return result, time.perf_counter() - start
    finally:
        engine.close()


def _quick(doc: dict) -> dict:
    doc['design'].update(screen=2, verify_top=1)
    return doc


def engines_table(args) -> None:
    """Print the engine table (module docstring)."""
    print('| part | engine | sites | fixel sets | one-step: fixtures/s | MuJoCo: fixtures/min '
          '| enumerate + one-step [s] | screen [s] | full [s] | total [s] | top push: claimed '
          '| oracle |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|')
    for part in args.parts:
        doc = load_design(ROOT / 'config' / 'designs' / f'{part}.yaml')
        if args.quick:
            doc = _quick(doc)
        ranks = {}
        for name in args.engines:
            result, wall = run(doc, name, 1 if name == 'serial' else args.workers)
            t = result.timings
            st = result.stages
            mj = st['screened'] + st['verified']
            one = st['located'] / max(t['one_step'], 1e-9)
            per_min = 60.0 * mj / max(t['screen'] + t['verify'], 1e-9)
            ranks[name] = ranking(result)
            top = result.designs[0]['push_points'][0] if result.designs and \
                result.designs[0]['push_points'] else None
            claim = 'none' if top is None else \
                f'{top["success_rate"]:.2f} ({top["rollouts"]}), lower {top["success_lower"]:.2f}'
            oracle = ''
            if args.oracle and top is not None and name == args.engines[0]:
                oracle = f'{oracle_rate(result.designs[0]):.2f}'
            label = '1 process' if name == 'serial' else f'{args.workers} processes' \
                if name == 'process' else f'Ray, {args.workers} workers'
            print(f'| {part} | {label} | {st["holes"]["sites"]} | {st["fixel_sets"]} | '
                  f'{one:.0f} | {per_min:.1f} | {t["enumerate"] + t["one_step"]:.1f} | '
                  f'{t["screen"]:.1f} | {t["verify"]:.1f} | {wall:.1f} | {claim} | {oracle} |',
                  flush=True)
            if name == args.engines[0]:
                for d in result.designs[:1]:
                    pins = ', '.join(f'({p["hole"][0]:.3f}, {p["hole"][1]:.3f}) r '
                                     f'{p["radius"]:.3f}' for p in d['pins'])
                    print(f'<!-- {part}: fixture {d["fixture"]} pins {pins}; top push '
                          f'{top["position"]} along {top["direction"]} -->', flush=True)
        same = len({tuple(r) for r in ranks.values()}) == 1
        print(f'<!-- {part}: rankings identical on {", ".join(ranks)}: {same} -->', flush=True)


def resolution_table(args) -> None:
    """Print how the cheap stages grow with the plate's pitch (the L-bracket)."""
    print('| pitch [m] | holes | sites | fixel sets | located | pass one-step | '
          f'1 process [s] | {args.workers} processes [s] | fixtures/s ({args.workers} proc.) |')
    print('|---|---|---|---|---|---|---|---|---|')
    base = load_design(ROOT / 'config' / 'designs' / 'l_bracket.yaml')
    for pitch in (0.25, 0.125, 0.25 / 3):
        doc = copy.deepcopy(base)
        plate = doc['design']['plate']
        plate['pitch'] = pitch          # pins of radius 0.025 fit every pitch; a hole lies
        plate['pin_radius'] = 0.025     # 0.025 from the left and bottom faces on each
        plate['extent'] = [[-1.025, -0.775], [1.575, 1.325]]
        plate['tolerance'] = 0.005
        doc['design'].update(screen=0, max_fixtures=100000)
        times = {'serial': float('nan')}
        for name in ('serial', 'process') if pitch >= 0.125 else ('process',):
            result, wall = run(doc, name, 1 if name == 'serial' else args.workers)
            times[name] = wall
        st = result.stages
        print(f'| {pitch:.4g} | {st["holes"]["holes"]} | {st["holes"]["sites"]} | '
              f'{st["fixel_sets"]} | {st["located"]} | {st["one_step_passed"]} | '
              f'{times["serial"]:.1f} | {times["process"]:.1f} | '
              f'{st["located"] / times["process"]:.0f} |', flush=True)


def main() -> None:
    """Run the benchmark (module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--parts', nargs='+', default=list(PARTS), choices=PARTS)
    parser.add_argument('--engines', nargs='+', default=list(ENGINES), choices=ENGINES)
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--quick', action='store_true')
    parser.add_argument('--oracle', action='store_true')
    parser.add_argument('--resolution', action='store_true')
    parser.add_argument('--no-engines', action='store_true')
    args = parser.parse_args()
    print(f'<!-- {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, '
          f'{platform.machine()}, {platform.python_version()} -->', flush=True)
    if not args.no_engines:
        engines_table(args)
    if args.resolution:
        resolution_table(args)


if __name__ == '__main__':
    main()
