"""
The result of a design search as ``seating-planner design --json`` prints it, and as text.

.. code-block:: text

    {"name": ..., "design": {the design: section with its defaults},
     "designs": [{"rank": 1, "fixture": 17, "sites": [0, 3, 9],
                  "pins": [{"hole": [x, y], "radius": r}, ...],
                  "scenario": {... a scenario document: seating-planner plan loads it ...},
                  "status": "ok", "message": ..., "push_points": [{"position", "direction",
                  "success_rate", "success_lower", "rollouts", "source", "outcome", ...}],
                  "one_step": {"in_fraction", "spread", "score", "force_closure"},
                  "screen": {the best screened push}}, ...],
     "rejected": {"degenerate": {"count": n, "message": ..., "fixtures": [[site ids]...]},
                  "no_seating_set": ..., "not_stable": ..., "no_reachable_push": ...,
                  "jams": ..., "not_robust": ..., "outranked": ..., "not_screened": ...},
     "sites": [{"hole", "radius", "contact", "normal"}, ...],
     "stages": {...}, "engine": "ray", "workers": 2, "timings": {...}}

``designs`` and ``rejected`` depend only on the file and its seed; ``engine``, ``workers``
and ``timings`` say how this run went.
"""

import math
from typing import Any, List

import numpy as np


def _clean(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def design_to_dict(result) -> dict:
    """Return the JSON document of a :class:`seating_planner.design.DesignResult`."""
    return _clean({
        'name': result.name,
        'design': result.spec.to_dict(),
        'designs': result.designs,
        'rejected': result.rejected,
        'sites': [{'hole': s.hole, 'radius': s.radius, 'contact': s.contact,
                   'normal': s.normal} for s in result.sites],
        'stages': result.stages,
        'engine': result.engine, 'workers': result.workers,
        'timings': result.timings})


def ranking(result) -> List[tuple]:
    """Return what must not depend on the engine: each design's fixture, sites and top push."""
    out = []
    for d in result.designs:
        top = d['push_points'][0] if d['push_points'] else {}
        out.append((d['fixture'], tuple(d['sites']), d['status'],
                    tuple(top.get('position', ())), tuple(top.get('direction', ())),
                    top.get('success_rate'), top.get('success_lower'), top.get('rollouts')))
    return out


def _vec(v) -> str:
    return '(' + ', '.join(f'{float(x): .3f}' for x in v) + ')'


def format_design(result) -> str:
    """Return a human-readable summary of a design search."""
    st = result.stages
    holes = st['holes']
    lines = [f'design {result.name}: {len(result.designs)} fixtures verified '
             f'({result.engine}, {result.workers} workers, {result.timings["total"]:.1f} s)',
             f'  {holes["holes"]} holes: {holes["sites"]} sites touch the outline '
             f'({holes["far"]} too far, {holes["intersects"]} would intersect the part, '
             f'{holes["inside"]} inside it, {holes["corner"]} at a corner)',
             f'  {st["fixel_sets"]} fixel sets, {st["located"]} locate the part, '
             f'{st["one_step_passed"]} pass the one-step model, {st["screened"]} screened in '
             f'MuJoCo, {st["verified"]} verified in full']
    for d in result.designs:
        lines.append('')
        top = d['push_points'][0] if d['push_points'] else None
        lines.append(f'#{d["rank"]} fixture {d["fixture"]} (sites {d["sites"]}): {d["status"]}')
        for pin in d['pins']:
            lines.append(f'  pin at {_vec(pin["hole"])} radius {pin["radius"]:.4f}')
        if top is None:
            lines.append('  no verified push')
            continue
        lines.append(f'  top push ({top["source"]}) at {_vec(top["position"])} along '
                     f'{_vec(top["direction"])}: seats {top["success_rate"]:.0%} of '
                     f'{top["rollouts"]} rollouts (95 % lower bound {top["success_lower"]:.2f})'
                     f'; {top["outcome"]}')
    if result.rejected:
        lines.append('')
        lines.append('rejected:')
        for reason, entry in result.rejected.items():
            lines.append(f'  {reason}: {entry["count"]} (e.g. sites {entry["fixtures"][0]}: '
                         f'{entry["message"]})')
    return '\n'.join(lines)
