"""
Answer quality of the verified plan against a 4x larger search, in the independent oracle.

For each shipped verified scenario (config/scenarios/verified/: a round tip, a real
cell's errors, 32 rollouts per push): the verified plan as shipped, and the same plan
with a search 4 times larger on the same seed -- 4 times the candidates screened
(``verification.MAX_SCREENED``) and 4 times the screened pushes whose neighbours are
refined (``verification.REFINE_TOP``).  Each plan's top push is then measured by the
independent oracle (test/mujoco_oracle.py: its own MuJoCo model, its own draws),
both on the same ``--rollouts`` draws, so that the difference of the two rates is
paired.  The plan holds its quality when its top push seats within 0.05 of the
larger search's, and every claim is within 0.15 of the oracle, or within three
standard errors of the difference where that is wider (a claim on 32 rollouts
at a rate near 0.5 has a standard error of 0.09 by itself).

Usage: ``.venv/bin/python benchmarks/study_search_quality.py [--rollouts N] [--only NAME]``
(about 10 minutes on the 2-core machine).
"""

import argparse
import datetime
from pathlib import Path
import platform
import sys
import time

import numpy as np
from seating_planner.execution import verification
from seating_planner.input.scenario import load_scenario
from seating_planner.planner import Planner

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
import mujoco_oracle  # noqa: E402, I100

NAMES = ('rectangle_fixels', 'l_bracket', 'curved_bspline')
#: How much larger the reference search is.
FACTOR = 4
#: Largest gap allowed between the two top pushes' oracle rates, and between a claim and
#: the oracle.
TOP_GAP = 0.05
CLAIM_GAP = 0.15


def _plan(scenario, factor: int, screened: int):
    saved = verification.MAX_SCREENED, verification.REFINE_TOP
    verification.MAX_SCREENED, verification.REFINE_TOP = \
        screened * factor, saved[1] * factor
    try:
        start = time.perf_counter()
        result = Planner().plan(scenario)
        return result, time.perf_counter() - start
    finally:
        verification.MAX_SCREENED, verification.REFINE_TOP = saved


def _oracle(path: Path, push, size: float, rollouts: int, error: float) -> float:
    return mujoco_oracle.seat_rate_tip(
        path, push.position, push.direction, float(np.linalg.norm(push.force)),
        {'shape': 'round', 'radius': 0.01 * size}, rollouts=rollouts,
        pusher_friction_uncertainty=error)


def _error(push, rate: float, rollouts: int) -> float:
    """Return the standard error of claim minus oracle rate (binomials at their mean rate)."""
    p = min(max(0.5 * (push.success_rate + rate), 0.5 / rollouts), 1.0 - 0.5 / rollouts)
    return float(np.sqrt(p * (1.0 - p) * (1.0 / push.rollouts + 1.0 / rollouts)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--rollouts', type=int, default=128, help='oracle draws per push')
    parser.add_argument('--only', default='', help='one scenario by name')
    parser.add_argument('--screened', type=int, default=verification.MAX_SCREENED,
                        help='candidates screened by the plan (default: as shipped)')
    args = parser.parse_args()
    print(f'study_search_quality: {platform.node()} {platform.machine()}, '
          f'Python {platform.python_version()}, '
          f'{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; '
          f'oracle rates on {args.rollouts} common draws; {args.screened} candidates '
          f'screened, {FACTOR * args.screened} in the larger search')
    print(f'{"scenario":<18} {"plan [s]":>8} {"top: claim / oracle":>20} '
          f'{f"{FACTOR}x [s]":>8} {f"{FACTOR}x top: claim / oracle":>22} {"gap":>6} '
          f'{"worst claim (n)":>15}  verdict')
    for name in NAMES:
        if args.only and name != args.only:
            continue
        path = ROOT / 'config' / 'scenarios' / 'verified' / f'{name}.yaml'
        scenario = load_scenario(path)
        size = float(scenario.problem.part.boundary.scale)
        error = scenario.verify.pusher_friction_uncertainty
        plan, wall = _plan(scenario, 1, args.screened)
        large, large_wall = _plan(scenario, FACTOR, args.screened)
        claims = [(p, _oracle(path, p, size, args.rollouts, error))
                  for p in plan.push_points if p.rollouts]
        top = plan.push_points[0]
        top_rate = next((r for p, r in claims if p is top), None)
        if top_rate is None:        # the top push was not rolled out (no verification)
            top_rate = _oracle(path, top, size, args.rollouts, error)
        large_top = large.push_points[0]
        large_rate = _oracle(path, large_top, size, args.rollouts, error)
        gap = large_rate - top_rate
        worst, off = max(((abs(p.success_rate - r), p) for p, r in claims), key=lambda x: x[0])
        allowed = [max(CLAIM_GAP, 3.0 * _error(p, r, args.rollouts)) for p, r in claims]
        within = all(abs(p.success_rate - r) <= a for (p, r), a in zip(claims, allowed))
        verdict = 'holds' if gap <= TOP_GAP and within else 'FAILS'
        print(f'{name:<18} {wall:>8.1f} {top.success_rate:>11.2f} / {top_rate:.2f} '
              f'{large_wall:>8.1f} {large_top.success_rate:>13.2f} / {large_rate:.2f} '
              f'{gap:>+6.2f} {worst:>6.2f} ({off.rollouts:>2d})  {verdict}', flush=True)


if __name__ == '__main__':
    main()
