"""
The staged fixture search (:func:`design_fixtures`), cheapest test first.

1. **Sites** (:mod:`.sites`): the plate's holes where a pin touches the outline at the goal.
2. **Fixel sets** (:mod:`.enumerate`): every ``design.fixels``-subset of the sites; those
   with two pins overlapping each other are ``pins_overlap``, those whose normals cannot
   locate the part are ``degenerate`` (a rank test, no solver).
3. **One-step model** (:func:`.tasks.one_step_chunk`, milliseconds a fixture): the planner
   without ``verify:``.  Rejected: ``blocks_start`` (a pin lies inside the part at the
   file's start pose ``part.pose``), ``no_seating_set`` (the model has none: the planner
   refuses the fixture), ``not_stable`` (the stable seating set is empty: no held push
   keeps the part seated; the force-closure flag is kept for the report),
   ``no_reachable_push`` (no boundary point seats the part with one push).  The rest are
   ordered by a one-step score: the share of the boundary that seats in one push, times
   ``1 +`` the smallest distance between two contacts over the part size (spread pins
   resist pose errors), then by fixture id.
4. **Screen** (:func:`.tasks.verify_fixture`, seconds a fixture): the ``design.screen``
   best, skipping any that shares two pins with one already taken (near-duplicates differ
   by one pin a pitch apart, and rate alike), get the library's verified plan with
   ``design.screen_rollouts`` rollouts per push (the tip's own candidates, the jamming and
   holding tests of the library).  Rejected:
   ``no_reachable_push`` (no tip line reaches a push), ``jams`` / ``not_robust`` (the best
   push seats in less than half its rollouts; jams when its commonest failure is a jam).
5. **Race**: rollouts go only where they can still change the ranking.  A screened
   fixture whose best push's Wilson upper bound is below the leader's lower bound cannot
   overtake it (``outranked``); of the others the ``design.verify_top`` best go on.
6. **Full verification**: those are planned with the file's own ``verify:`` (its rollouts,
   candidates and seed) and ranked by their top push's ``success_lower``, then
   ``success_rate``, then fixture id.  Each design's scenario is exactly the document that
   was planned: ``seating-planner plan`` on it gives the same pushes.

Every stage is a list of pure tasks mapped by an engine (:mod:`.engines`), and every
order is by value then fixture id, so a seed gives the same result on every engine.
"""

import copy
from dataclasses import dataclass, field
import math
from pathlib import Path
import time
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
from seating_planner import Boundary, ScenarioError
from seating_planner.design.engines import SerialEngine
from seating_planner.design.enumerate import count_sets, fixel_sets, locates, overlapping
from seating_planner.design.sites import admissible_sites, Site
from seating_planner.design.spec import DesignSpec, parse_design
from seating_planner.design.tasks import fixture_doc, one_step_chunk, verify_fixture
import yaml

#: Order in which rejection reasons are reported.
REJECTIONS = ('pins_overlap', 'degenerate', 'blocks_start', 'no_seating_set', 'not_stable',
              'no_reachable_push', 'jams', 'not_robust', 'outranked', 'not_screened')
#: Fixtures listed per rejection reason.
EXAMPLES = 5
#: Wilson z of the 95 % bounds.
WILSON_Z = 1.959963984540054
#: A screened push below this rate is a failing one (jams / not_robust).
SCREEN_FAIL = 0.5


@dataclass
class DesignResult:
    """
    What :func:`design_fixtures` found.

    Attributes
    ----------
    name : str
        The design file's name.
    spec : DesignSpec
        Its ``design:`` section.
    sites : list of Site
        The admissible pin sites.
    designs : list of dict
        The fully verified fixtures, best first (:func:`seating_planner.design.report`).
    rejected : dict
        Reason -> ``{'count', 'message', 'fixtures'}`` (the first few site sets).
    stages : dict
        How many holes, sites and fixtures each stage saw and kept.
    timings : dict
        Wall time per stage [s] (not part of the result's identity).
    engine : str
        The engine that ran the tasks; ``workers`` its size.

    """

    name: str
    spec: DesignSpec
    boundary: Any
    sites: List[Site]
    designs: List[dict]
    rejected: Dict[str, dict]
    stages: Dict[str, Any]
    timings: Dict[str, float] = field(default_factory=dict)
    engine: str = 'serial'
    workers: int = 1


def wilson_upper(rate: float, n: int) -> float:
    """Return the 95 % Wilson upper bound of a rate measured on ``n`` trials."""
    if not n:
        return 1.0
    z2 = WILSON_Z ** 2
    centre = rate + z2 / (2 * n)
    half = WILSON_Z * math.sqrt(rate * (1 - rate) / n + z2 / (4 * n * n))
    return min(1.0, (centre + half) / (1 + z2 / n))


def load_design(path: Union[str, Path]) -> dict:
    """
    Read a design file (YAML).

    Raises
    ------
    ScenarioError
        The file cannot be read or is not a YAML mapping (field ``design``).

    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise ScenarioError(f'cannot read {path}: {exc.strerror}', field='design') from exc
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{path} is not valid YAML', field='design') from exc
    if not isinstance(data, dict):
        raise ScenarioError(f'{path} is not a mapping', field='design')
    data.setdefault('name', path.stem)
    return data


def _boundary(doc: dict):
    part = doc.get('part')
    if not isinstance(part, dict) or not isinstance(part.get('boundary'), dict):
        raise ScenarioError('a design needs the part outline', field='part.boundary')
    data = part['boundary']
    if 'file' in data:
        raise ScenarioError('design from a drawing file is not supported yet: give kind and '
                            'points', field='part.boundary.file')
    if 'kind' not in data or 'points' not in data:
        raise ScenarioError('give kind and points', field='part.boundary')
    return Boundary(kind=data['kind'], points=data['points'])


def _base(doc: dict, spec: DesignSpec) -> dict:
    if 'fixels' in doc or 'contacts' in doc:
        raise ScenarioError('a design file has no fixels or contacts: the design places them',
                            field='fixels' if 'fixels' in doc else 'contacts')
    verify = doc.get('verify') or {}
    if spec.screen and (not isinstance(verify, dict) or not verify.get('rollouts')):
        raise ScenarioError('a design needs verify.rollouts > 0: fixtures are rated by '
                            'verified pushes', field='verify.rollouts')
    base = {k: copy.deepcopy(v) for k, v in doc.items() if k != 'design'}
    return base


def _spread(sites: List[Site], scale: float) -> float:
    pts = np.array([s.contact for s in sites])
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    return float(np.min(d[np.triu_indices(len(sites), 1)])) / scale


def _reject(rejected: dict, reason: str, message: str, site_ids) -> None:
    entry = rejected.setdefault(reason, {'count': 0, 'message': message, 'fixtures': []})
    entry['count'] += 1
    if len(entry['fixtures']) < EXAMPLES:
        entry['fixtures'].append(list(site_ids))


def _best(row: dict) -> Optional[dict]:
    return row['push_points'][0] if row.get('push_points') else None


def design_fixtures(doc: dict, engine=None,
                    progress: Optional[Callable[[str], None]] = None) -> DesignResult:
    """
    Search the fixtures of a design document (module docstring).

    Parameters
    ----------
    doc : dict
        The design file: a scenario without ``fixels`` plus ``design:``
        (``doc/fixture_design.md``).
    engine : optional
        From :func:`seating_planner.design.make_engine` (default: serial, this process).
    progress : callable, optional
        Called with one line per stage.

    Returns
    -------
    DesignResult

    Raises
    ------
    ScenarioError, InvalidInputError, GeometryError
        The design document is invalid (one error naming the field).

    """
    say = progress or (lambda _line: None)
    engine = engine or SerialEngine()
    timings: Dict[str, float] = {}
    t0 = time.perf_counter()
    if not isinstance(doc, dict):
        raise ScenarioError('a design file is a mapping', field='design')
    boundary = _boundary(doc)
    scale = float(boundary.scale)
    spec = parse_design(doc.get('design'), scale)
    base = _base(doc, spec)
    name = str(doc.get('name', 'design'))
    sites, hole_counts = admissible_sites(boundary, spec.holes, spec.pin_radius, spec.tolerance)
    n_sets = count_sets(len(sites), spec.n_fixels)
    stages: Dict[str, Any] = {'holes': hole_counts, 'fixel_sets': n_sets}
    say(f'{hole_counts["holes"]} holes, {len(sites)} sites (pins touching the outline); '
        f'{n_sets} sets of {spec.n_fixels}')
    if n_sets > spec.max_fixtures:
        raise ScenarioError(f'{len(sites)} sites give {n_sets} sets of {spec.n_fixels}, more '
                            f'than {spec.max_fixtures}: use a coarser pitch, a smaller '
                            f'tolerance or a larger max_fixtures', field='design.max_fixtures')
    rejected: Dict[str, dict] = {}
    located: List[Tuple[int, Tuple[int, ...]]] = []
    for fid, ids in enumerate(fixel_sets(len(sites), spec.n_fixels)):
        if overlapping([sites[i] for i in ids]):
            _reject(rejected, 'pins_overlap', 'two pins of the set overlap each other', ids)
        elif locates([sites[i] for i in ids], scale):
            located.append((fid, ids))
        else:
            _reject(rejected, 'degenerate', 'the contact normals do not locate the part '
                    '(their wrenches span fewer than 3 dimensions)', ids)
    timings['enumerate'] = time.perf_counter() - t0
    stages['located'] = len(located)

    # Stage 3: the one-step model, in chunks.
    t1 = time.perf_counter()
    one_base = {k: v for k, v in base.items() if k != 'verify'}
    items = [(fid, [sites[i].fixel(spec.friction) for i in ids]) for fid, ids in located]
    workers = max(1, int(getattr(engine, 'workers', 1) or 1))
    size = max(1, min(64, math.ceil(len(items) / (4 * workers)))) if items else 1
    chunks = [(one_base, items[i:i + size]) for i in range(0, len(items), size)]
    rows = [row for chunk in engine.map(one_step_chunk, chunks) for row in chunk]
    ids_of = dict(located)
    passed = []
    for row in rows:
        ids = ids_of[row['fixture']]
        if row['reason'] is None:
            row['spread'] = _spread([sites[i] for i in ids], scale)
            row['score'] = row['in_fraction'] * (1.0 + row['spread'])
            passed.append(row)
        else:
            _reject(rejected, row['reason'], row['message'], ids)
    passed.sort(key=lambda r: (-r['score'], r['fixture']))
    timings['one_step'] = time.perf_counter() - t1
    stages['one_step_passed'] = len(passed)
    say(f'{len(located)} locate the part; {len(passed)} pass the one-step model '
        f'({timings["one_step"]:.1f} s)')

    # Stage 4: the MuJoCo screen of the best by one-step score.
    t2 = time.perf_counter()
    screened, rest = [], []
    for row in passed:       # the best by score, no two sharing more than one pin
        ids = set(ids_of[row['fixture']])
        if len(screened) < spec.screen and \
                all(len(ids & set(ids_of[r['fixture']])) < 2 for r in screened):
            screened.append(row)
        else:
            rest.append(row)
    for row in rest:
        _reject(rejected, 'not_screened', f'below the {spec.screen} screened by one-step score '
                f'(or two pins shared with a better one)', ids_of[row['fixture']])
    docs = {}
    for row in passed:
        fid = row['fixture']
        docs[fid] = fixture_doc(base, [sites[i].fixel(spec.friction) for i in ids_of[fid]],
                                f'{name}_fixture_{fid}')
    screen_tasks = []
    for row in screened:
        sdoc = copy.deepcopy(docs[row['fixture']])
        sdoc['verify'].update(rollouts=spec.screen_rollouts, candidates=1)
        screen_tasks.append((row['fixture'], sdoc))
    screen = {r['fixture']: r for r in engine.map(verify_fixture, screen_tasks)}
    timings['screen'] = time.perf_counter() - t2
    stages['screened'] = len(screen_tasks)
    say(f'screened {len(screen_tasks)} in MuJoCo ({spec.screen_rollouts} rollouts a push, '
        f'{timings["screen"]:.1f} s)')

    # Stage 5: the race.
    contenders = []
    for row in screened:
        fid = row['fixture']
        best = _best(screen[fid])
        ids = ids_of[fid]
        if best is None:
            _reject(rejected, 'no_reachable_push', screen[fid]['message'], ids)
            continue
        rate, n = best['success_rate'], best['rollouts']
        best['success_upper'] = wilson_upper(rate, n)
        if rate < SCREEN_FAIL:
            reason = 'jams' if str(best['outcome']).startswith('jammed') else 'not_robust'
            _reject(rejected, reason, f'best screened push seats {rate:.0%} of {n}: '
                    f'{best["outcome"]}', ids)
            continue
        contenders.append(row)
    contenders.sort(key=lambda r: (-_best(screen[r['fixture']])['success_lower'],
                                   -_best(screen[r['fixture']])['success_rate'], r['fixture']))
    chosen = []
    if contenders:
        leader = _best(screen[contenders[0]['fixture']])['success_lower']
        for row in contenders:
            best = _best(screen[row['fixture']])
            if best['success_upper'] < leader:
                _reject(rejected, 'outranked', f'screen upper bound {best["success_upper"]:.2f}'
                        f' below the lower bound {leader:.2f} of the leader',
                        ids_of[row['fixture']])
            elif len(chosen) < spec.verify_top:
                chosen.append(row)
            else:
                _reject(rejected, 'outranked', f'not among the {spec.verify_top} best '
                        f'screened', ids_of[row['fixture']])

    # Stage 6: full verification.
    t3 = time.perf_counter()
    full = engine.map(verify_fixture, [(r['fixture'], docs[r['fixture']]) for r in chosen])
    timings['verify'] = time.perf_counter() - t3
    stages['verified'] = len(chosen)
    say(f'verified {len(chosen)} in full ({timings["verify"]:.1f} s)')
    designs = []
    for row, res in zip(chosen, full):
        fid = row['fixture']
        ids = ids_of[fid]
        designs.append({
            'fixture': fid, 'sites': list(ids),
            'pins': [{'hole': list(sites[i].hole), 'radius': sites[i].radius} for i in ids],
            'scenario': docs[fid], 'status': res['status'], 'message': res['message'],
            'push_points': res['push_points'],
            'one_step': {k: row[k] for k in ('in_fraction', 'spread', 'score',
                                             'force_closure')},
            'screen': _best(screen[fid])})

    def key(d):
        best = d['push_points'][0] if d['push_points'] else None
        if best is None:
            return (1.0, 1.0, d['fixture'])
        return (-best['success_lower'], -best['success_rate'], d['fixture'])

    designs.sort(key=key)
    for rank, d in enumerate(designs, 1):
        d['rank'] = rank
    timings['total'] = time.perf_counter() - t0
    ordered = {r: rejected[r] for r in REJECTIONS if r in rejected}
    return DesignResult(name=name, spec=spec, boundary=boundary, sites=sites, designs=designs,
                        rejected=ordered, stages=stages, timings=timings,
                        engine=getattr(engine, 'name', 'custom'), workers=workers)
