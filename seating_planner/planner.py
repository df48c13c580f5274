"""
The whole plan for one scenario: seating set, stable set, least-effort impulse, push region.

:class:`Planner` keeps warm-start state between calls (the OSQP workspace of the
least-effort problem, and the last push-region subdivision, which is
re-certified in one batch at the next pose before the level-by-level search
runs: see :func:`seating_planner.pushing.push_region.compute_push_region`), so a node
that replans on every new pose reuses it.  Warm and cold plans are equal.
Logging is injected: pass any object with ``debug``/``info``/``warning``
methods (a :mod:`logging` logger, or an rclpy logger); the library never
imports rclpy.

Time budget: ``scenario.push_region.time_budget`` [s] (None: unlimited) bounds
a plan.  The seating set and the least-effort impulse always complete (a few
milliseconds); the push region is refined level by level until the next level
would end past the deadline (a level has at most twice the pieces of the one
before, so it is predicted to take at most twice as long); the undecided
pieces are then reported partial, which keeps every *in* and *out* piece
certified.  The optional checks of ranked pushes (certainty, simulation) stop
at the deadline and leave the remaining pushes unchecked.  Such a plan has
``time_budget_reached`` set and says so in its message.
"""

from dataclasses import dataclass, field, replace
import time
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

import numpy as np
from seating_planner.dynamics.model import build_model, DiscreteModel, Problem
from seating_planner.dynamics.rigid_multistep import fixels_from_problem, simulate_pushes
from seating_planner.execution.config import FORCE_MODES, ROBUST_LOWER, ROBUST_RATE
from seating_planner.input.scenario import check_limits, Scenario
from seating_planner.pushing.push_region import compute_push_region, PushRegionResult, target_cone
from seating_planner.pushing.ranking import PushPoint, rank_push_points
from seating_planner.sets.nonuniqueness import certain_intervals, certain_range, classify_impulse
from seating_planner.sets.seating_set import (
    compute_seating_set, MinEffortResult, MinEffortSolver, SeatingSetResult)


@dataclass(frozen=True)
class PlanResult:
    """
    Everything the planner found for one scenario.

    Attributes
    ----------
    scenario : Scenario
        The input.
    seating : SeatingSetResult
        Seating set and stable seating sets.
    min_effort : MinEffortResult
        Least-effort seating impulse.
    push_region : PushRegionResult or None
        The classified boundary (None when the part has no boundary).
    push_points : tuple of PushPoint
        Ranked push points, best first (empty without a boundary).
    timings : dict
        Wall time per stage [s] (``'seating_set'``, ``'min_effort'``,
        ``'push_region'``, ``'ranking'``, ``'total'``).
    status : str
        ``'ok'``; ``'no_push_region'`` when the part has a boundary but no
        point of it can seat the part (the impulse sets are still valid);
        ``'no_robust_push'`` when verification ran and the best push does not
        seat in at least 90 % of its rollouts with ``success_lower >= 0.5``
        (the pushes are still listed, best first).
    message : str
        One-line summary.
    time_budget_reached : bool
        The planning time budget ran out (module docstring): the push region
        may have partial pieces longer than the resolution, and some pushes
        may be unchecked.
    verified : bool
        The pushes were verified in time-resolved physics under uncertainty
        (``scenario.verify.rollouts > 0``; :mod:`seating_planner.execution.verified_plan`).
    verification_cancelled : bool
        ``should_stop`` returned True during verification: a partial result.

    """

    scenario: Scenario
    seating: SeatingSetResult
    min_effort: MinEffortResult
    push_region: Optional[PushRegionResult] = None
    push_points: Tuple[PushPoint, ...] = ()
    timings: Dict[str, float] = field(default_factory=dict)
    status: str = 'ok'
    message: str = ''
    time_budget_reached: bool = False
    verified: bool = False
    verification_cancelled: bool = False


def _deadline_passed(deadline: Optional[float]) -> bool:
    return deadline is not None and time.perf_counter() > deadline


class Planner:
    """
    Plans scenarios, reusing solver state across calls.

    A planner's warm-start state makes it unsafe to share between threads:
    use one per thread.  The memoised pose-independent data (per boundary and
    fixture, module-level) are shared and safe.

    Parameters
    ----------
    logger : object, optional
        Receives ``debug(msg)`` calls with per-stage timings.
    frictional_stability : bool
        Also compute the frictional stable seating set (otherwise
        ``seating.frictional_stable_seating_set`` is None; the push region
        never uses it).

    """

    def __init__(self, logger: Optional[Any] = None, frictional_stability: bool = True) -> None:
        """Create a planner with an empty warm-start cache."""
        self._logger = logger
        self._frictional = bool(frictional_stability)
        self._min_effort = MinEffortSolver()
        self._last_region: Optional[PushRegionResult] = None

    def plan(self, scenario: Scenario, progress: Optional[Callable[[Any], None]] = None,
             should_stop: Optional[Callable[[], bool]] = None) -> PlanResult:
        """
        Plan ``scenario``.

        Parameters
        ----------
        scenario : Scenario
            A validated scenario.
        progress : callable, optional
            With verification (``scenario.verify.rollouts > 0``), called with a
            :class:`seating_planner.execution.verification.VerifyProgress` after every
            batch of rollouts, in the calling thread.
        should_stop : callable, optional
            Polled between batches of rollouts; True stops the verification at
            once and returns the partial result (``verification_cancelled``).

        Returns
        -------
        PlanResult

        Raises
        ------
        SeatingPlannerError
            A subclass naming what is wrong (degenerate fixture, solver failure,
            values out of the ranges of :func:`seating_planner.input.scenario.check_limits`...).

        """
        start = time.perf_counter()
        check_limits(scenario)
        budget = scenario.verify.time_budget if scenario.verify.rollouts > 0 else \
            scenario.push_region.time_budget
        deadline = None if budget is None else start + budget
        reached = False
        problem = scenario.problem
        model = build_model(problem)
        seating = compute_seating_set(problem, model, frictional=self._frictional)
        t_set = time.perf_counter()
        effort = self._min_effort.solve(seating.seating_set, model.M)
        t_effort = time.perf_counter()
        timings = {'seating_set': t_set - start, 'min_effort': t_effort - t_set}
        region, points = None, ()
        part = problem.part
        status = 'ok'
        verified = cancelled = False
        verify_note = ''
        message = (f'seating set with {len(seating.seating_set.A)} facets; least-effort '
                   f'impulse cost {effort.cost:.4g}')
        if part.boundary is not None and part.kind == 'body':
            config = scenario.push_region
            target = seating.stable_seating_set if config.require_stability \
                else seating.seating_set
            friction = scenario.pusher.friction
            cone = target_cone(target)
            region = compute_push_region(part.boundary, part.pose, target, friction,
                                         config.resolution, deadline=deadline,
                                         warm_start=self._last_region, cone=cone)
            self._last_region = region
            reached = region.budget_reached
            t_region = time.perf_counter()
            points = rank_push_points(part.boundary, part.pose, target, region, friction,
                                      config.max_push_points, cone=cone)
            t_rank = time.perf_counter()
            timings.update(push_region=t_region - t_effort, ranking=t_rank - t_region)
            if config.check_certainty and points:
                points = check_certainty(problem, points, model, deadline=deadline)
                reached |= any(p.certainty == 'unchecked' for p in points)
                timings['certainty'] = time.perf_counter() - t_rank
            if config.simulate_substeps and points:
                t_sim = time.perf_counter()
                fixels = scenario.fixels or fixels_from_problem(problem)
                if deadline is None:
                    points = simulate_pushes(part, fixels, points, problem.time_step,
                                             config.simulate_substeps)
                else:  # one push at a time, as long as the budget lasts
                    done = []
                    for point in points:
                        if not _deadline_passed(deadline):
                            point, = simulate_pushes(part, fixels, [point], problem.time_step,
                                                     config.simulate_substeps)
                        done.append(point)
                    reached |= any(p.simulated == 'unchecked' for p in done)
                    points = tuple(sorted(done, key=lambda p: p.simulated != 'seats'))
                timings['simulation'] = time.perf_counter() - t_sim
            if scenario.verify.rollouts > 0 and not _deadline_passed(deadline):
                verified = True
                t_verify = time.perf_counter()
                from seating_planner.execution.verified_plan import verify_plan
                fixels = scenario.fixels or fixels_from_problem(problem)
                outcome = verify_plan(scenario, points, fixels, progress=progress,
                                      should_stop=should_stop, deadline=deadline)
                points = outcome.points[:config.max_push_points]
                cancelled = outcome.cancelled
                reached |= outcome.budget_reached
                timings['verification'] = time.perf_counter() - t_verify
                verify_note = (f'; verified {outcome.screened} of {outcome.candidates} '
                               f'candidate pushes with {outcome.rollouts} MuJoCo rollouts '
                               f'({scenario.execution.mode}, {scenario.verify.rollouts} per '
                               f'push under uncertainty)')
                if cancelled:
                    verify_note += '; verification cancelled: partial result'
            elif scenario.verify.rollouts > 0:
                reached = True
                verify_note = '; verification not run: the time budget ran out first'
            which = 'stable seating set' if config.require_stability else 'seating set'
            if region.in_length <= 0.0:
                status = 'no_push_region'
                message += (f'; no boundary point seats the part with one push into the {which}'
                            f' ({region.partial_length:.3g} m undecided at resolution '
                            f'{config.resolution:g} m)')
            else:
                message += (f'; push region {region.in_length:.3g} m in, '
                            f'{region.partial_length:.3g} m partial of '
                            f'{part.boundary.perimeter:.3g} m; {len(points)} ranked pushes')
            message += verify_note
            if verified:
                best = points[0] if points else None
                if best is None or not best.rollouts or \
                        not (best.success_rate >= ROBUST_RATE and
                             best.success_lower >= ROBUST_LOWER):
                    status = 'no_robust_push'
                    if best is None or not best.rollouts:
                        message += '; no push was verified'
                    else:
                        short = f' < {ROBUST_LOWER:g}' if not \
                            best.success_lower >= ROBUST_LOWER else \
                            f'; a robust push seats in at least {ROBUST_RATE:.0%}'
                        message += (f'; no robust push: the best seats in '
                                    f'{best.success_rate:.0%} of {best.rollouts} rollouts '
                                    f'(95 % lower bound {best.success_lower:.2f}{short})'
                                    f': {best.outcome}')
                else:
                    status = 'ok'       # a verified push seats, one-step region or not
                    message += (f'; best push seats in {best.success_rate:.0%} of '
                                f'{best.rollouts} rollouts (95 % lower bound '
                                f'{best.success_lower:.2f}), hold '
                                f'{np.linalg.norm(best.force):.3g} N for '
                                f'{best.hold_time:.3g} s' if best.execution in FORCE_MODES else
                                f'; best push seats in {best.success_rate:.0%} of '
                                f'{best.rollouts} rollouts (95 % lower bound '
                                f'{best.success_lower:.2f})')
            if reached:
                message += (f'; planning time budget of {budget:g} s reached: partial result '
                            f'(push region refined to {region.levels} levels, partial pieces may '
                            f'be longer than the resolution; pushes not checked by then are '
                            f'unchecked)')
        timings['total'] = time.perf_counter() - start
        if self._logger is not None:
            self._logger.debug(
                f'planned {scenario.name}: ' + ', '.join(
                    f'{k} {v * 1e3:.3f} ms' for k, v in timings.items()))
        return PlanResult(scenario=scenario, seating=seating, min_effort=effort,
                          push_region=region, push_points=tuple(points), timings=timings,
                          status=status, message=message, time_budget_reached=reached,
                          verified=verified, verification_cancelled=cancelled)


def check_certainty(problem: Problem, points: Sequence[PushPoint],
                    model: Optional[DiscreteModel] = None, n_grid: int = 17,
                    deadline: Optional[float] = None) -> Tuple[PushPoint, ...]:
    """
    Check ranked pushes against every LCP solution; certain pushes first.

    For each push the recommended impulse is classified
    (:func:`seating_planner.sets.nonuniqueness.classify_impulse`) and the
    magnitudes at which the push is certain are found on
    ``[min_impulse, max_impulse]`` (:func:`certain_intervals`, grid of
    ``n_grid`` values and bisection).  The order is: certain pushes by score,
    then the others by score.

    Parameters
    ----------
    problem : Problem
        The problem the pushes were ranked for.
    points : sequence of PushPoint
        Ranked pushes.
    model : DiscreteModel, optional
        ``build_model(problem)``.
    n_grid : int
        Grid values of the magnitude scan.
    deadline : float, optional
        A ``time.perf_counter()`` value: pushes not checked by then stay
        ``'unchecked'`` (ordered with the uncertain ones).

    Returns
    -------
    tuple of PushPoint
        With ``certainty``, ``certain_min_impulse`` and ``certain_max_impulse`` set.

    """
    if model is None:
        model = build_model(problem)
    checked = []
    for point in points:
        if _deadline_passed(deadline):
            checked.append(point)
            continue
        r = np.asarray(point.position) - np.asarray(problem.part.pose)[:2]
        d = np.asarray(point.direction)
        wrench = np.array([d[0], d[1], r[0] * d[1] - r[1] * d[0]])
        label = classify_impulse(problem, point.impulse, model=model).label
        intervals = certain_intervals(problem, wrench, point.min_impulse, point.max_impulse,
                                      n_grid=n_grid, model=model)
        low, high = certain_range(intervals)
        checked.append(replace(point, certainty=label, certain_min_impulse=low,
                               certain_max_impulse=high))
    order = sorted(range(len(checked)),
                   key=lambda i: (checked[i].certainty != 'certain', -checked[i].score))
    return tuple(checked[i] for i in order)


def plan(scenario: Scenario, logger: Optional[Any] = None) -> PlanResult:
    """Plan one scenario with a fresh :class:`Planner`."""
    return Planner(logger).plan(scenario)
