"""
Study the paper's open question (nonuniqueness) and the fidelity of the one-step model.

For every scenario in ``config/scenarios/*.yaml`` with contacts or fixels:

* **Ambiguity.**  Impulses are sampled uniformly in the box
  ``apex + [-R, R]^d`` around the apex of the seating set S, kept when they
  lie in S (rejection sampling), and classified with
  :func:`seating_planner.sets.nonuniqueness.classify_impulse`: the fraction that is
  ambiguous (some LCP solution seats the part, another does not) is printed
  for ``R = 5 max|apex|`` and ``R = 50 max|apex|``.  Along each ranked push
  (when the scenario has a boundary and the push ranking is available) the
  certain sub-intervals of the magnitude are printed.
* **Fidelity** (scenarios with a boundary, a planar body): for impulses
  sampled the same way (small box), the fraction that seats the part at time
  h in the rigid multi-step simulation (N sub-steps, contacts recomputed), for
  a constant push ``p_ext / h`` and for a blow at the start; and
  the same for the ranked pushes' recommended impulses and for multiples of
  the least-effort impulse.

A supplement repeats the ambiguity count on random three-fixel fixtures with
friction up to 1 (the paper's examples have 0.1), where ambiguous impulses do
occur.  Figures are printed with the machine and date.  Run with
``.venv/bin/python benchmarks/study_nonuniqueness.py`` (``--quick`` for a
smaller sample).
"""

import argparse
import datetime
import os
from pathlib import Path
import platform
import time
from typing import List, Optional

import numpy as np
from seating_planner.dynamics.model import build_model, Contact, Part, Problem
from seating_planner.dynamics.rigid_multistep import fixels_from_problem, simulate_multistep
from seating_planner.errors import SeatingPlannerError
from seating_planner.scenario import load_scenario
from seating_planner.sets.nonuniqueness import (
    all_lcp_solutions, certain_intervals, classify_impulse, mode_table)
from seating_planner.sets.seating_set import compute_seating_set

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / 'config' / 'scenarios'


def machine() -> str:
    """Return a one-line description of the machine."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return (f'{datetime.datetime.now().isoformat(timespec="minutes")}, {cpu}, '
            f'{os.cpu_count()} cores, Python {platform.python_version()}, '
            f'numpy {np.__version__}')


def sample_set(s, radius: float, count: int, rng: np.random.Generator,
               max_draws: int = 2_000_000) -> np.ndarray:
    """Return up to ``count`` impulses uniform in ``apex + [-radius, radius]^d`` and in S."""
    d = s.dim
    found: List[np.ndarray] = []
    drawn = 0
    while sum(len(f) for f in found) < count and drawn < max_draws:
        batch = s.apex + rng.uniform(-radius, radius, size=(20000, d))
        drawn += len(batch)
        found.append(batch[s.contains(batch)])
    points = np.concatenate(found) if found else np.zeros((0, d))
    return points[:count]


def timing() -> None:
    """Print the timing of all_lcp_solutions for n = 12."""
    contacts = [Contact(r, n, g, 0.1) for r, n, g in zip(
        ((-1.0, 0.0), (0.0, -1.0), (1.0, -1.0)), ((1.0, 0.0), (0.0, 1.0), (0.0, 1.0)),
        (0.10, 0.05, 0.20))]
    model = build_model(Problem(Part(1.0, 1.0), contacts, 1.0))
    rng = np.random.default_rng(0)
    colds = []
    for scale in (1.0, 1.0 + 1e-12, 1.0 + 2e-12):
        B = np.array(model.B) * scale
        start = time.perf_counter()
        mode_table(B)
        colds.append(time.perf_counter() - start)
    impulses = rng.normal(size=(300, 3))
    warm = []
    for p in impulses:
        warm.append(all_lcp_solutions(model.B, model.b(p)).elapsed)
    warm = np.array(warm) * 1e3
    table = mode_table(model.B)
    print('## all_lcp_solutions, n = 12 (Example 2 LCP, 4096 modes, '
          f'{table.n_singular} singular)')
    print(f'  mode analysis of B (once per matrix, batched SVD): '
          f'{1e3 * min(colds):.1f} ms (best of 3)')
    print(f'  per impulse with the analysis cached: median {np.median(warm):.2f} ms, '
          f'90th percentile {np.percentile(warm, 90):.2f} ms, min {warm.min():.2f} ms '
          f'({len(warm)} impulses ~ N(0, 1))')
    B = rng.normal(size=(12, 12))
    start = time.perf_counter()
    first = all_lcp_solutions(B, rng.normal(size=12))
    cold = time.perf_counter() - start
    warm_r = [all_lcp_solutions(B, rng.normal(size=12)).elapsed for _ in range(100)]
    print(f'  random dense 12x12 B: first call {1e3 * cold:.1f} ms '
          f'({first.singular_modes} singular modes), then median '
          f'{1e3 * np.median(warm_r):.2f} ms')


def labels_of(problem, model, impulses) -> dict:
    """Return the counts of each label over the impulses."""
    counts = {'certain': 0, 'ambiguous': 0, 'fails': 0}
    for p in impulses:
        counts[classify_impulse(problem, p, model=model).label] += 1
    return counts


def ranked_pushes(scenario, seating) -> list:
    """Return the scenario's ranked push points, or [] when unavailable."""
    part = scenario.problem.part
    if part.boundary is None or part.kind != 'body':
        return []
    try:
        from seating_planner.pushing.push_region import compute_push_region
        from seating_planner.pushing.ranking import rank_push_points
    except ImportError:
        return []
    target = seating.seating_set
    region = compute_push_region(part.boundary, part.pose, target,
                                 scenario.pusher.friction, scenario.push_region.resolution)
    return list(rank_push_points(part.boundary, part.pose, target, region,
                                 scenario.pusher.friction,
                                 scenario.push_region.max_push_points))


def push_wrench(point, pose) -> np.ndarray:
    """Return the unit-magnitude wrench (d, r x d) of a push point."""
    r = np.asarray(point.position) - np.asarray(pose[:2])
    d = np.asarray(point.direction)
    return np.array([d[0], d[1], r[0] * d[1] - r[1] * d[0]])


def end_gaps(part, fixels, p, h, substeps, profile) -> float:
    """Return the largest end gap [m] in the multi-step simulation."""
    gaps = simulate_multistep(part, fixels, p, h, substeps, profile=profile).final_gaps
    return float(np.max(np.where(np.isnan(gaps), np.inf, gaps)))


def fraction(values) -> str:
    """Format a fraction of booleans."""
    values = [bool(v) for v in values if v is not None]
    if not values:
        return 'n/a'
    return f'{np.mean(values):.2f} ({sum(values)}/{len(values)})'


def fidelity_line(label: str, gaps: list, size: float) -> str:
    """Format the seated fractions of multi-step end gaps at two tolerances."""
    tight, loose = 1e-4 * size, 1e-2 * size
    return (f'    {label}: multi-step seats {fraction([g <= tight for g in gaps])} '
            f'[within 1e-2 x size: {fraction([g <= loose for g in gaps])}]')


def study_scenario(path: Path, args, rng: np.random.Generator) -> None:
    """Print the ambiguity and fidelity figures of one scenario."""
    scenario = load_scenario(path)
    problem = scenario.problem
    model = build_model(problem)
    seating = compute_seating_set(problem, model, stability=False)
    s = seating.seating_set
    apex = s.apex
    size = float(np.abs(apex).max())
    print(f'\n## {scenario.name} ({path.name}): {problem.part.kind}, '
          f'{problem.n_contacts} contacts, apex {np.round(apex, 4).tolist()}')
    for factor in (5.0, 50.0):
        radius = factor * size
        impulses = sample_set(s, radius, args.samples, rng)
        start = time.perf_counter()
        counts = labels_of(problem, model, impulses)
        elapsed = time.perf_counter() - start
        n = max(1, len(impulses))
        print(f'  box apex +- {radius:.4g} (= {factor:g} max|apex|) ^ {s.dim}, '
              f'{len(impulses)} impulses in S: ambiguous {counts["ambiguous"] / n:.3f}, '
              f'certain {counts["certain"] / n:.3f}, fails {counts["fails"] / n:.3f} '
              f'({1e3 * elapsed / n:.1f} ms per impulse)')
    pushes = []
    try:
        pushes = ranked_pushes(scenario, seating)
    except SeatingPlannerError as exc:
        print(f'  ranked pushes: none ({exc})')
    for k, point in enumerate(pushes[:args.pushes]):
        w = push_wrench(point, problem.part.pose)
        intervals = certain_intervals(problem, w, float(point.min_impulse),
                                      float(point.max_impulse), n_grid=21, model=model)
        label = classify_impulse(problem, point.impulse, model=model).label
        shown = ', '.join(f'[{a:.4g}, {b:.4g}]' for a, b in intervals) or 'none'
        print(f'  push {k}: t in [{point.min_impulse:.4g}, {point.max_impulse:.4g}], '
              f'certain {shown}; recommended impulse {label}')
    part = problem.part
    if part.kind != 'body' or part.boundary is None:
        print('  fidelity: n/a (no boundary: the multi-step simulation needs the geometry)')
        return
    fixels = scenario.fixels or fixels_from_problem(problem)
    h = problem.time_step
    part_size = float(part.boundary.scale)
    impulses = sample_set(s, 5.0 * size, args.fidelity, rng)
    print(f'  fidelity: seated at time h = every gap <= 1e-4 x part size '
          f'({1e-4 * part_size:.3g} m); multi-step N = {args.substeps}')
    print(f'   {len(impulses)} impulses uniform in S within apex +- {5 * size:.4g}:')
    for profile in ('constant', 'impulse'):
        start = time.perf_counter()
        gaps = [end_gaps(part, fixels, p, h, args.substeps, profile) for p in impulses]
        print(fidelity_line(f'{profile:8s}', gaps, part_size)
              + f' [{time.perf_counter() - start:.0f} s]')
    try:
        stable = compute_seating_set(problem, model).stable_seating_set
    except (SeatingPlannerError, ValueError) as exc:
        stable = None
        print(f'   stable seating set unavailable ({type(exc).__name__}: {exc})')
    if stable is not None and not stable.empty:
        inside = sample_set(stable, 5.0 * size, args.fidelity // 2, rng)
        gaps = [end_gaps(part, fixels, p, h, args.substeps, 'constant') for p in inside]
        print(f'   {len(inside)} impulses uniform in the conservative stable seating set '
              f'within the same box:')
        print(fidelity_line('constant', gaps, part_size))
    gens = s.generators / np.linalg.norm(s.generators, axis=1)[:, None]
    mean = gens.mean(axis=0)
    mean /= np.linalg.norm(mean)
    row = []
    for factor in (0.0, 1.0, 2.0, 4.0, 8.0, 16.0):
        p = apex + factor * np.linalg.norm(apex) * mean
        multi = end_gaps(part, fixels, p, h, args.substeps, 'constant')
        row.append(f'{factor:g}: {multi:.2g}')
    print('   largest end gap [m] (multi-step), constant push, for apex + f |apex| g '
          '(g the mean generator direction): ' + ', '.join(row))
    if pushes:
        print(f'   {len(pushes[:args.pushes])} ranked pushes (recommended impulse):')
        for profile in ('constant', 'impulse'):
            gaps = [end_gaps(part, fixels, point.impulse, h, args.substeps, profile)
                    for point in pushes[:args.pushes]]
            print(fidelity_line(f'{profile:8s}', gaps, part_size))


def random_fixture(rng: np.random.Generator, mu_max: float) -> Optional[Problem]:
    """Return a well-conditioned random three-fixel fixture (as in test/problems.py)."""
    angles = rng.uniform(0.0, 2.0 * np.pi, 3)
    tilts = rng.uniform(-0.6, 0.6, 3)
    radius = rng.uniform(0.3, 2.0)
    points = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    normals = np.stack([np.cos(angles + np.pi + tilts), np.sin(angles + np.pi + tilts)], axis=1)
    contacts = [Contact(p, n, g, m) for p, n, g, m in zip(
        points, normals, rng.uniform(0.0, 0.3, 3), rng.uniform(0.0, mu_max, 3))]
    problem = Problem(Part(rng.uniform(0.2, 5.0), rng.uniform(0.05, 3.0)), contacts, 1.0)
    sv = np.linalg.svd(build_model(problem).W_n, compute_uv=False)
    return problem if sv[-1] > 0.05 * sv[0] else None


def supplement(args, rng: np.random.Generator) -> None:
    """Print the ambiguity on random fixtures."""
    print(f'\n## supplement: {args.fixtures} random fixtures (friction U(0, 1)), '
          f'{args.samples // 4} impulses each in S, box apex +- 5 max|apex|')
    fractions, with_any = [], 0
    done = 0
    while done < args.fixtures:
        problem = random_fixture(rng, 1.0)
        if problem is None:
            continue
        try:
            s = compute_seating_set(problem, stability=False).seating_set
        except SeatingPlannerError:
            continue
        model = build_model(problem)
        impulses = sample_set(s, 5.0 * float(np.abs(s.apex).max()), args.samples // 4, rng)
        if len(impulses) == 0:
            continue
        counts = labels_of(problem, model, impulses)
        share = counts['ambiguous'] / len(impulses)
        fractions.append(share)
        with_any += int(counts['ambiguous'] > 0)
        done += 1
    fractions = np.array(fractions)
    print(f'  fixtures with some ambiguous impulse: {with_any}/{len(fractions)}; '
          f'ambiguous fraction mean {fractions.mean():.3f}, max {fractions.max():.3f}')


def main() -> None:
    """Run the study."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--quick', action='store_true', help='small samples')
    parser.add_argument('--seed', type=int, default=2024)
    args = parser.parse_args()
    args.samples = 100 if args.quick else 1000
    args.fidelity = 10 if args.quick else 60
    args.substeps = 100 if args.quick else 200
    args.pushes = 3 if args.quick else 10
    args.fixtures = 5 if args.quick else 40
    rng = np.random.default_rng(args.seed)
    print(f'# nonuniqueness and fidelity study, {machine()}')
    timing()
    for path in sorted(SCENARIOS.glob('*.yaml')):
        study_scenario(path, args, rng)
    supplement(args, rng)


if __name__ == '__main__':
    main()
