"""
Command line: ``seating-planner plan SCENARIO.yaml [--json] [--plot FILE.png]``.

``seating-planner design DESIGN.yaml`` places the fixels (:mod:`seating_planner.design`).

``seating-planner import DRAWING`` shows what a DXF or SVG drawing gives (outline,
holes, pins, mass properties) before a scenario uses it.

Exit codes: 0 success, 2 bad input or a planning error (one line on stderr,
no traceback), 1 an unexpected internal error.
"""

import argparse
import json
import math
import os
import sys
from typing import Any, List, Optional

import numpy as np

from seating_planner.dynamics.one_step import simulate_step
from seating_planner.errors import SeatingPlannerError
from seating_planner.execution.config import FORCE_MODES
from seating_planner.input.scenario import load_scenario
from seating_planner.planner import Planner, PlanResult

PROG = 'seating-planner'


def _clean(value: Any) -> Any:
    """Make numpy values JSON-serialisable; infinities become None (JSON has no inf)."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (np.floating, float)):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def plan_to_dict(result: PlanResult) -> dict:
    """Return the JSON document of ``seating-planner plan --json`` (see the README)."""
    seating = result.seating
    paper = seating.paper_form
    frictional = seating.frictional_stable_seating_set  # None: frictional_stability=False
    doc = {
        'status': result.status,
        'message': result.message,
        'scenario': result.scenario.name,
        'seating_set': seating.seating_set.to_dict(),
        'stable_seating_set': seating.stable_seating_set.to_dict(),
        'frictional_stable_seating_set': None if frictional is None else frictional.to_dict(),
        'force_closure': seating.force_closure,
        'min_effort_impulse': result.min_effort.impulse.tolist(),
        'min_effort_cost': result.min_effort.cost,
        'end_velocity': seating.nu_plus.tolist(),
        'tangential_velocity': seating.tangential_velocity.tolist(),
        'sliding': seating.sliding.tolist(),
        'paper_form': None if paper is None else paper.to_dict(),
        'paper_form_reason': seating.paper_form_reason or None,
        'push_region': None,
        'push_points': [],
        'timings': result.timings,
    }
    if result.push_region is not None:
        doc['push_region'] = [
            {'segment': piece.segment, 'tau0': piece.tau0, 'tau1': piece.tau1,
             'status': piece.status} for piece in result.push_region.pieces]
        doc['push_region_length'] = {
            'in': result.push_region.in_length, 'out': result.push_region.out_length,
            'partial': result.push_region.partial_length,
            'cone_tests': result.push_region.cone_tests}
    doc['push_points'] = [
        {'position': p.position, 'direction': p.direction, 'segment': p.segment, 'tau': p.tau,
         'min_impulse': p.min_impulse, 'max_impulse': p.max_impulse, 'impulse': p.impulse,
         'angular_margin': p.angular_margin, 'magnitude_tolerance': p.magnitude_tolerance,
         'position_tolerance': p.position_tolerance, 'score': p.score,
         'certainty': p.certainty, 'certain_min_impulse': p.certain_min_impulse,
         'certain_max_impulse': p.certain_max_impulse, 'simulated': p.simulated,
         'simulated_impulse': p.simulated_impulse, 'source': p.source,
         'execution': p.execution, 'force': p.force, 'hold_time': p.hold_time,
         'success_rate': p.success_rate, 'success_lower': p.success_lower,
         'rollouts': p.rollouts, 'outcome': p.outcome}
        for p in result.push_points]
    doc['verified'] = result.verified
    doc['verification_cancelled'] = result.verification_cancelled
    return _clean(doc)


def _fmt(vec) -> str:
    return '(' + ', '.join(f'{x: .4f}' for x in np.asarray(vec, dtype=float)) + ')'


def format_summary(result: PlanResult) -> str:
    """Human-readable summary of a plan."""
    seating = result.seating
    s = seating.seating_set
    lines = [f'scenario {result.scenario.name}: {result.status}', result.message, '',
             'Seating set S = {p : A p >= b} = apex + cone(generators)   (eqs 19-27)',
             f'  apex        {_fmt(s.apex)}']
    for g, (contact, edge) in zip(s.generators, seating.generator_contacts):
        tag = {1: '+t', -1: '-t', 0: 'no friction'}[edge]
        lines.append(f'  generator   {_fmt(g)}   contact {contact + 1}, friction along {tag}')
    for a_row, b_val in zip(s.A, s.b):
        lines.append(f'  facet       {_fmt(a_row)} . p >= {b_val: .4f}')
    lines.append(f'  end velocity nu+ {_fmt(seating.nu_plus)}, sliding speeds v_t '
                 f'{_fmt(seating.tangential_velocity)}')
    for label, st in (('Stable seating set (conservative, S ∩ -cone(W_n))',
                       seating.stable_seating_set),
                      ('Stable seating set (frictional)', seating.frictional_stable_seating_set)):
        lines.append('')
        lines.append(label)
        if st is None:
            lines.append('  not computed (Planner(frictional_stability=False))')
            continue
        if st.empty:
            lines.append('  empty: no seating impulse keeps the part seated when held')
            continue
        if st is seating.frictional_stable_seating_set and seating.force_closure:
            lines.append('  force closure: the friction cones balance every wrench, '
                         'so this is the seating set itself')
        for v in st.vertices:
            lines.append(f'  {"vertex" if st.pointed else "point":<11} {_fmt(v)}')
        for g in st.generators:
            lines.append(f'  ray         {_fmt(g)}')
    effort = result.min_effort
    lines += ['', f'Least-effort seating impulse {_fmt(effort.impulse)}  '
              f'(p^T M^-1 p = {effort.cost:.4g}, OSQP {effort.iterations} iterations)']
    paper = seating.paper_form
    lines.append('')
    if paper is None:
        lines.append(f'Paper form: not available: {seating.paper_form_reason}')
    else:
        lines.append('Paper form (eq 27): K^-1 P p >= -K^-1 a')
        lines.append(f'  {"row":<12} {"K^-1 P":<30} {"-K^-1 a":>9}')
        for label, row, rhs in zip(paper.rows, paper.KinvP, paper.minus_Kinv_a):
            lines.append(f'  {label:<12} {_fmt(row):<30} {rhs: .4f}')
    region = result.push_region
    if region is not None:
        lines += ['', f'Push region (pusher friction {result.scenario.pusher.friction:g}): '
                  f'{region.in_length:.4g} m in, {region.out_length:.4g} m out, '
                  f'{region.partial_length:.4g} m partial, {region.cone_tests} cone tests']
        for piece in region.pieces:
            if piece.status != 'out':
                lines.append(f'  segment {piece.segment:3d}  tau [{piece.tau0:.4f}, '
                             f'{piece.tau1:.4f}]  {piece.status}')
        lines += ['', 'Ranked push points (best first; impulse magnitudes [N s], margins):',
                  f'  {"#":>2} {"position":<20} {"direction":<20} {"t_min":>8} {"t_max":>8} '
                  f'{"angle":>6} {"log":>6} {"length":>7} {"score":>6}']
        for k, p in enumerate(result.push_points):
            t_max = 'inf' if math.isinf(p.max_impulse) else f'{p.max_impulse:.4f}'
            log_tol = 'inf' if math.isinf(p.magnitude_tolerance) else \
                f'{p.magnitude_tolerance:.3f}'
            lines.append(f'  {k + 1:>2} {_fmt(p.position):<20} {_fmt(p.direction):<20} '
                         f'{p.min_impulse:8.4f} {t_max:>8} {p.angular_margin:6.3f} '
                         f'{log_tol:>6} {p.position_tolerance:7.3f} {p.score:6.3f}')
    if result.verified:
        lines += _verified_lines(result)
    lines.append('')
    lines.append('Timings: ' + ', '.join(
        f'{k} {v * 1e3:.3f} ms' for k, v in result.timings.items()))
    return '\n'.join(lines)


def _verified_lines(result: PlanResult) -> List[str]:
    """Return the verified pushes of ``format_summary``: what to do, and how reliably."""
    scenario = result.scenario
    v = scenario.verify
    mode = scenario.execution.mode
    tip = scenario.pusher.tip_for(mode).describe(float(scenario.problem.part.boundary.scale))
    lines = ['', f'Verified pushes ({mode}, {tip}; {v.rollouts} rollouts '
             f'per push, pose +-{_fmt(v.pose_uncertainty)}, fixel friction +-'
             f'{v.friction_uncertainty:.0%}, pusher friction +-'
             f'{v.pusher_friction_uncertainty:.0%}; best success_lower first):',
             f'  {"#":>2} {"source":<8} {"position":<18} {"direction":<18} {"force [N]":>9} '
             f'{"hold [s]":>8} {"rate":>5} {"lower":>5} {"n":>3}  outcome']
    for k, p in enumerate(result.push_points):
        if not p.rollouts:
            continue
        force = np.linalg.norm(p.force) if p.execution in FORCE_MODES else math.nan
        lines.append(f'  {k + 1:>2} {p.source:<8} {_fmt(p.position)[:18]:<18} '
                     f'{_fmt(p.direction)[:18]:<18} {force:9.4g} {p.hold_time:8.3f} '
                     f'{p.success_rate:5.2f} {p.success_lower:5.2f} {p.rollouts:>3}  '
                     f'{p.outcome}')
    return lines


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG, description='Plan sensorless part seating pushes (Egan, Berard, Trinkle).')
    sub = parser.add_subparsers(dest='command', required=True)
    plan_p = sub.add_parser('plan', help='plan a scenario file')
    plan_p.add_argument('scenario', help='scenario YAML file')
    plan_p.add_argument('--json', action='store_true', help='print one JSON document')
    plan_p.add_argument('--plot', metavar='FILE.png', help='write a picture of the plan')
    verify_p = sub.add_parser(
        'verify', help='simulate a ranked push in time-resolved physics (MuJoCo by default)')
    verify_p.add_argument('scenario', help='scenario YAML file (with a part boundary)')
    verify_p.add_argument('--push', type=int, default=1, metavar='K',
                          help='which ranked push (1 = best, default)')
    verify_p.add_argument('--substeps', type=int, default=200, metavar='N',
                          help='sub-steps of h/N (default 200)')
    verify_p.add_argument('--profile', choices=('constant', 'impulse'), default='constant',
                          help='multistep engine: the push as a constant force p/h over h '
                          '(default) or an impulse at the start of the step')
    verify_p.add_argument('--engine', choices=('mujoco', 'multistep'), default='mujoco',
                          help="mujoco (default): the push executed as the scenario's "
                          'execution.mode (hold or strike) from the start pose; multistep: '
                          "the project's Stewart-Trinkle sub-step simulator over one step h")
    verify_p.add_argument('--animate', metavar='FILE.gif', help='write the motion as a GIF')
    verify_p.add_argument('--replay', action='store_true',
                          help='mujoco engine, verified push: simulate the push again, one '
                          'rollout at a time, on each perturbed start its claimed rate was '
                          'measured on, and compare (exit code 4 when they differ)')
    from seating_planner.design.command import add_arguments
    add_arguments(sub.add_parser(
        'design', help='place the fixels: search a plate for fixtures that one verified '
        'push seats (doc/fixture_design.md)'))
    import_p = sub.add_parser(
        'import', help='read a part (and pins) from a DXF or SVG drawing and show what was read')
    import_p.add_argument('drawing', help='the .dxf or .svg file')
    import_p.add_argument('--layer', help='DXF layer or SVG id of the part (default: all)')
    import_p.add_argument('--units', help='drawing unit (mm, cm, m, in, ...): overrides the '
                          "file's")
    import_p.add_argument('--tolerance', type=float, metavar='M',
                          help='chord tolerance of flattened curves [m] (default 1e-4 of '
                          'the outline size)')
    import_p.add_argument('--pins', metavar='LAYER', help='layer (or SVG group id) of the pins')
    import_p.add_argument('--density', type=float, metavar='KG_M2',
                          help='areal density [kg/m^2]: print the mass and inertia')
    import_p.add_argument('--json', action='store_true', help='print one JSON document')
    import_p.add_argument('--plot', metavar='FILE.png',
                          help='draw the outline, holes, pins, centroid and part frame')
    return parser


def import_drawing(args: argparse.Namespace) -> int:
    """Run ``seating-planner import``: print what the drawing gives; returns the exit code."""
    from seating_planner.input.cad import read_outline, read_pins
    outline = read_outline(args.drawing, layer=args.layer, units=args.units,
                           tolerance=args.tolerance)
    pins = read_pins(args.drawing, args.pins, outline, units=args.units) if args.pins else []
    doc = drawing_to_dict(outline, pins, args.density)
    if args.plot:
        from seating_planner.plotting import plot_drawing
        plot_drawing(outline, pins, args.plot)
    if args.json:
        print(json.dumps(doc, indent=2, allow_nan=False))
        return 0
    b = outline.boundary
    what = f'{b.kind} of {b.n_segments} ' + ('vertices' if b.kind == 'polygon'
                                             else 'control points')
    how = ('exact: no curve flattened' if outline.exact else
           f'curves flattened within {outline.tolerance:.3g} m (chord tolerance)')
    origin = ', '.join(f'{v:.6g}' for v in outline.origin)
    lines = [f'{outline.path} (layer {outline.layer or "all"}, {outline.units}: '
             f'{outline.factor:g} m per unit)',
             f'  outline: {what}, {how}; {outline.entities} entities read'
             + (f', {len(outline.skipped)} skipped ({", ".join(outline.skipped[:3])})'
                if outline.skipped else ''),
             f'  holes: {len(outline.holes)} (subtracted from the mass properties, not '
             'used for contact)',
             f'  area {outline.area:.6g} m^2; part frame origin at the area centroid, '
             f'({origin}) in drawing units',
             f'  polar moment of area about the origin {outline.polar_moment:.6g} m^4']
    if args.density is not None:
        lines.append(f'  mass {doc["mass"]:.6g} kg (density {args.density:g} kg/m^2), '
                     f'inertia {doc["inertia"]:.6g} kg m^2')
    if args.pins:
        lines.append(f'  pins (layer {args.pins}): {len(pins)}, as fixels at the goal pose')
        for k, pin in enumerate(pins):
            lines.append(f'    {k + 1} {pin.name}: radius {pin.radius:.4g} m, fixel at '
                         f'{_fmt(pin.position)} normal {_fmt(pin.normal)}, gap '
                         f'{pin.gap:.3g} m')
    print('\n'.join(lines))
    return 0


def drawing_to_dict(outline, pins, density: Optional[float]) -> dict:
    """Return the JSON document of ``seating-planner import --json``."""
    doc = {
        'file': str(outline.path), 'layer': outline.layer, 'units': outline.units,
        'metres_per_unit': outline.factor, 'kind': outline.boundary.kind,
        'points': outline.boundary.points, 'exact': outline.exact,
        'tolerance': outline.tolerance, 'holes': [h for h in outline.holes],
        'area': outline.area, 'centroid': outline.centroid, 'origin': outline.origin,
        'polar_moment': outline.polar_moment, 'entities': outline.entities,
        'skipped': list(outline.skipped),
        'pins': [{'name': p.name, 'centre': p.centre, 'radius': p.radius,
                  'position': p.position, 'normal': p.normal, 'gap': p.gap} for p in pins]}
    if density is not None:
        doc['mass'] = density * outline.area
        doc['inertia'] = outline.inertia(doc['mass'])
    return _clean(doc)


def verify(args: argparse.Namespace) -> int:
    """Run ``seating-planner verify``; returns the exit code (0 seated, 3 not seated)."""
    from seating_planner.errors import InvalidInputError
    from seating_planner.dynamics.rigid_multistep import fixels_from_problem, simulate_multistep
    scenario = load_scenario(args.scenario)
    _warn(scenario)
    problem = scenario.problem
    if problem.part.boundary is None or problem.part.kind != 'body':
        raise InvalidInputError('verify needs a body part with a boundary', field='part.boundary')
    result = Planner().plan(scenario)
    if not result.push_points:
        print(f'{scenario.name}: {result.message}')
        return 3
    if not 1 <= args.push <= len(result.push_points):
        raise InvalidInputError(f'must be between 1 and {len(result.push_points)}',
                                field='--push')
    push = result.push_points[args.push - 1]
    fixels = scenario.fixels or fixels_from_problem(problem)
    if args.engine == 'mujoco':
        return _verify_mujoco(args, scenario, fixels, push)
    if args.replay:
        raise InvalidInputError('replays verification rollouts: needs --engine mujoco',
                                field='--replay')
    motion = simulate_multistep(problem.part, fixels, push.impulse, problem.time_step,
                                args.substeps, profile=args.profile)
    one_step = simulate_step(problem, push.impulse)
    print(f'{scenario.name}: push {args.push} at {_fmt(push.position)} along '
          f'{_fmt(push.direction)}, impulse {_fmt(push.impulse)}')
    print(f'  one-step model (eq 16): {"seated" if one_step.seated else "NOT seated"}, '
          f'end gaps {_fmt(one_step.gaps_next)}')
    print(f'  multi-step ({args.substeps} sub-steps, {args.profile} push): '
          f'{"seated" if motion.seated else "NOT seated"}, end gaps {_fmt(motion.final_gaps)} '
          f'(tolerance {motion.tol:.3g} m)')
    if args.animate:
        from seating_planner.plotting import animate_motion
        animate_motion(scenario, fixels, push, motion, args.animate)
        print(f'  animation written to {args.animate}')
    return 0 if motion.seated else 3


def _verify_mujoco(args: argparse.Namespace, scenario, fixels, push) -> int:
    """``seating-planner verify --engine mujoco``: one push from the start pose, in MuJoCo."""
    from seating_planner.errors import InvalidInputError
    from seating_planner.dynamics.rigid_multistep import fixel_state
    from seating_planner.execution.verification import describe_failure, simulate_push
    from seating_planner.execution.verified_plan import push_spec, scenario_tip
    part = scenario.problem.part
    mode = scenario.execution.mode
    size = float(part.boundary.scale)
    tol = scenario.execution.seat_tolerance * size
    spec = push_spec(scenario, push)
    tip = scenario_tip(scenario)
    outcome, poses, tips = simulate_push(part, fixels, spec, mode, tol, tip=tip,
                                         pusher_friction=scenario.pusher.friction,
                                         with_tip=True)
    what = f'{mode} {spec.magnitude:.4g} ' + ('N' if mode in FORCE_MODES else 'N s')
    print(f'{scenario.name}: push {args.push} ({push.source}) at {_fmt(push.position)} along '
          f'{_fmt(push.direction)}: {what}, '
          f'{scenario.pusher.tip_for(mode).describe(size)}'
          + ('' if tip is None else f' along the line from {_fmt(tips[0])}'))
    for line in _claim_lines(scenario, push) if push.rollouts else []:
        print(line)
    seated = outcome.kind == 'seated'
    words = describe_failure([outcome], tol).replace(' (1 of 1 rollouts)', '')
    state = 'seated and at rest' if seated else f'NOT seated: {words}'
    print(f'  MuJoCo ({mode}, from the start pose): {state}, after {outcome.time:.3f} s, '
          f'end gaps {_fmt(outcome.gaps)} (tolerance {tol:.3g} m)')
    if args.animate:
        from types import SimpleNamespace
        from seating_planner.plotting import animate_motion
        picks = np.unique(np.linspace(0, len(poses) - 1, 60).round().astype(int))
        gaps = np.array([fixel_state(part.boundary, poses[k], fixels).gaps for k in picks])
        motion = SimpleNamespace(poses=poses[picks], gaps=gaps, seated=seated)
        times = picks * 1e-3
        drawn_tip = None if tip is None else SimpleNamespace(
            shape=tip.shape, size=tip.size, positions=tips[picks],
            direction=np.asarray(push.direction, dtype=float))
        animate_motion(scenario, fixels, push, motion, args.animate, frames=len(picks),
                       times=times, title=f'{scenario.name}: {mode} push {args.push}, '
                       f'{"seated" if seated else "not seated"} (MuJoCo)', tip=drawn_tip)
        print(f'  animation written to {args.animate}')
    if args.replay:
        if not push.rollouts:
            raise InvalidInputError('push has no verification rollouts to replay '
                                    '(set verify.rollouts > 0)', field='--replay')
        same = _replay(scenario, fixels, spec, push.rollouts, tol)
        claim = round(push.success_rate * push.rollouts)
        agree = 'the same as claimed' if same == claim else f'NOT the claimed {claim}'
        print(f'  replayed on the same {push.rollouts} starts, one at a time: {same} of '
              f'{push.rollouts} seated, {agree}')
        if same != claim:
            return 4
    return 0 if seated else 3


def _claim_lines(scenario, push) -> List[str]:
    """Return what ``verify`` prints of a verified push's claim: its rate and its draws."""
    v = scenario.verify
    seated = round(push.success_rate * push.rollouts)
    return [f'  claimed: seats in {seated} of {push.rollouts} perturbed rollouts '
            f'({push.success_rate:.0%}, 95 % lower bound {push.success_lower:.2f}); '
            f'{push.outcome}',
            f'    on the first {push.rollouts} draws of verify.seed {v.seed}: start pose '
            f'+-{_fmt(v.pose_uncertainty)}, fixel friction +-{v.friction_uncertainty:.0%}, '
            f'pusher friction +-{v.pusher_friction_uncertainty:.0%} '
            f'(draw_perturbations; --replay runs them again)']


def _replay(scenario, fixels, spec, n: int, tol: float) -> int:
    """Return how many of the first ``n`` perturbed starts seat ``spec``, one run each."""
    from seating_planner.execution.verification import draw_perturbations, simulate_push
    from seating_planner.execution.verified_plan import scenario_tip
    part, v = scenario.problem.part, scenario.verify
    draws = draw_perturbations(part, fixels, n, v.pose_uncertainty, v.friction_uncertainty,
                               v.seed, scenario.pusher.friction, v.pusher_friction_uncertainty)
    tip = scenario_tip(scenario)
    return sum(simulate_push(part, fixels, spec, scenario.execution.mode, tol,
                             pose=pose, friction=mu, tip=tip, pusher_friction=pusher
                             )[0].kind == 'seated'
               for pose, mu, pusher in zip(draws.poses, draws.friction, draws.pusher_friction))


def _warn(scenario) -> None:
    """Print the scenario's warnings (a typed inertia the drawing contradicts) on stderr."""
    for text in scenario.warnings:
        print(f'{PROG}: warning: {text}', file=sys.stderr)


def main(argv: Optional[List[str]] = None) -> int:
    """Run the command line; returns the exit code."""
    try:
        return _main(argv)
    except BrokenPipeError:
        # The reader went away (``seating-planner plan ... | head``): stop quietly, and
        # point stdout at /dev/null so that the interpreter's final flush cannot fail too.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


def _main(argv: Optional[List[str]]) -> int:
    args = _build_parser().parse_args(argv)
    if args.command == 'design':
        from seating_planner.design.command import run
        return run(args)
    if args.command in ('verify', 'import'):
        try:
            return verify(args) if args.command == 'verify' else import_drawing(args)
        except SeatingPlannerError as exc:
            print(f'{PROG}: error: {exc}', file=sys.stderr)
            return 2
    try:
        scenario = load_scenario(args.scenario)
        _warn(scenario)
        result = Planner().plan(scenario)
        if args.plot:
            from seating_planner.plotting import plot_plan
            plot_plan(result, args.plot)
    except SeatingPlannerError as exc:
        if args.json:
            print(json.dumps({'status': exc.code, 'message': str(exc)}))
        print(f'{PROG}: error: {exc}', file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(plan_to_dict(result), indent=2, allow_nan=False))
    else:
        print(format_summary(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
