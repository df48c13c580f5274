"""
The pure tasks of the search: (scenario document, settings) -> a plain result.

Each task builds its scenario with :func:`seating_planner.input.scenario.scenario_from_dict` and
plans it with a fresh :class:`seating_planner.planner.Planner`; it returns only plain data
(dicts, lists, floats), so that any engine can carry it back, and it reads no clock, no
global state and no randomness other than ``verify.seed``: the same task gives the same
result in this process, a process pool's worker or a Ray worker.  Time budgets are off in
every task (a budget would make the result depend on the machine's load).
"""

import copy
import math
from typing import List, Sequence, Tuple

#: Pushes of a verified plan kept in a task's result.
KEPT_PUSHES = 3


def fixture_doc(base: dict, fixels: Sequence[dict], name: str) -> dict:
    """Return the scenario document of one fixture: ``base`` plus its fixels, budgets off."""
    doc = copy.deepcopy(base)
    doc['name'] = name
    doc['fixels'] = [dict(f) for f in fixels]
    region = dict(doc.get('push_region') or {})
    region['time_budget'] = None
    doc['push_region'] = region
    if 'verify' in doc:
        verify = dict(doc['verify'])
        verify['time_budget'] = None
        doc['verify'] = verify
    return doc


def _one_step(doc: dict) -> dict:
    from seating_planner import GeometryError, SeatingPlannerError
    from seating_planner.input.scenario import scenario_from_dict
    from seating_planner.planner import Planner
    try:
        scenario = scenario_from_dict(doc)
        result = Planner().plan(scenario)
    except GeometryError as exc:
        if 'inside the part' in exc.message:
            return {'reason': 'blocks_start', 'message': str(exc)}
        return {'reason': 'no_seating_set', 'message': str(exc)}
    except SeatingPlannerError as exc:
        return {'reason': 'no_seating_set', 'message': str(exc)}
    seating = result.seating
    if seating.stable_seating_set is None or seating.stable_seating_set.empty:
        return {'reason': 'not_stable',
                'message': 'the stable seating set is empty: no held push keeps the part '
                           'seated'}
    if result.status == 'no_push_region' or not result.push_points:
        return {'reason': 'no_reachable_push', 'message': result.message}
    region = result.push_region
    boundary = scenario.problem.part.boundary
    in_fraction = float(region.in_length) / float(boundary.perimeter)
    return {'reason': None, 'in_fraction': in_fraction,
            'force_closure': bool(seating.force_closure),
            'best_score': float(result.push_points[0].score)}


def one_step_chunk(task: Tuple[dict, List[Tuple[int, List[dict]]]]) -> List[dict]:
    """
    Plan each fixture of a chunk with the one-step model (no MuJoCo).

    Parameters
    ----------
    task : (base, items)
        ``base``: the design file without ``design`` and ``verify``; ``items``: a list of
        ``(fixture id, fixels)``.

    Returns
    -------
    list of dict
        Per item, in order: ``fixture``, ``reason`` (None: passed; ``blocks_start``: a pin
        lies inside the part at its start pose; ``no_seating_set``, ``not_stable``,
        ``no_reachable_push``), ``message`` or the one-step figures.

    """
    base, items = task
    out = []
    for fid, fixels in items:
        row = _one_step(fixture_doc(base, fixels, f'fixture_{fid}'))
        row['fixture'] = fid
        out.append(row)
    return out


def _finite(value):
    value = float(value)
    return value if math.isfinite(value) else None


def push_to_dict(p) -> dict:
    """Return the plain summary of a verified push point."""
    return {'position': [float(v) for v in p.position],
            'direction': [float(v) for v in p.direction],
            'source': p.source, 'execution': p.execution,
            'force': [_finite(v) for v in p.force] if p.force is not None else None,
            'hold_time': _finite(p.hold_time) if p.hold_time is not None else None,
            'success_rate': _finite(p.success_rate), 'success_lower': _finite(p.success_lower),
            'rollouts': int(p.rollouts or 0), 'outcome': p.outcome}


def verify_fixture(task: Tuple[int, dict]) -> dict:
    """
    Plan one fixture with verification in MuJoCo (its document's ``verify:``).

    Parameters
    ----------
    task : (fixture id, scenario document)
        The document as :func:`fixture_doc` makes it; ``verify.threads`` is set to 1 here
        (the results do not depend on it; an engine runs one task per CPU).

    Returns
    -------
    dict
        ``fixture``, ``status``, ``message``, ``push_points`` (the best
        :data:`KEPT_PUSHES`), ``error`` (a planning error's text, else None).

    """
    from seating_planner import SeatingPlannerError
    from seating_planner.input.scenario import scenario_from_dict
    from seating_planner.planner import Planner
    fid, doc = task
    doc = copy.deepcopy(doc)
    doc['verify']['threads'] = 1
    try:
        result = Planner().plan(scenario_from_dict(doc))
    except SeatingPlannerError as exc:
        return {'fixture': fid, 'status': exc.code, 'message': str(exc), 'push_points': [],
                'error': str(exc)}
    points = [push_to_dict(p) for p in result.push_points if p.rollouts]
    return {'fixture': fid, 'status': result.status, 'message': result.message,
            'push_points': points[:KEPT_PUSHES], 'error': None}
