r"""
Verified pushes for a plan: candidates over the whole boundary, screened and rolled out.

The planner's ranked one-step pushes seed :func:`seating_planner.candidates.generate_candidates`
(whole boundary, polygon vertices, friction-cone directions); candidates that
cannot stay seated under their held wrench are dropped and those with a
predicted jam (:mod:`seating_planner.jamming`) go last; the rest are verified
in MuJoCo under uncertainty (:mod:`seating_planner.verification`) and ranked
by the Wilson lower bound of their seat rate.  See ``doc/verification.md``.
"""

from dataclasses import dataclass, replace
import math
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import nnls

from seating_planner.candidates import Candidate, generate_candidates
from seating_planner.geometry import pose_matrix, to_fixture
from seating_planner.jamming import contacts_at, friction_cone_generators, jamming_subset
from seating_planner.ranking import PushPoint
from seating_planner.verification import (
    hold_force, HOLD_TIME_SCALE, PushSpec, summarize, verify_pushes, VerifyProgress)

#: A held wrench is balanced by all the contacts when the NNLS residual is below this
#: (wrench scaled to unit length, moments divided by the largest lever arm).
BALANCE_RTOL = 1e-7


@dataclass(frozen=True)
class VerifiedPushes:
    """
    What :func:`verify_plan` returns.

    Attributes
    ----------
    points : tuple of PushPoint
        Verified pushes, best ``success_lower`` first (then unverified ones).
    cancelled, budget_reached : bool
        How the verification ended.
    candidates : int
        Candidates generated; ``screened``: how many were rolled out.
    rollouts : int
        Rollouts run.

    """

    points: Tuple[PushPoint, ...]
    cancelled: bool
    budget_reached: bool
    candidates: int
    screened: int
    rollouts: int


def seated_balance(boundary, fixels, candidate: Candidate) -> Tuple[bool, bool]:
    r"""
    Return (stays seated, may jam) for a held candidate at the seated pose.

    Stays seated: :math:`-w \in \mathrm{cone}` of all contacts' friction cones
    (NNLS residual below :data:`BALANCE_RTOL`), with :math:`w` the held wrench
    at the goal pose; may jam: a proper subset balances it
    (:func:`seating_planner.jamming.jamming_subset`).
    """
    points, normals, friction = contacts_at(boundary, fixels)
    d = np.asarray(candidate.direction, dtype=float)
    p = np.asarray(candidate.position, dtype=float)
    wrench = np.array([d[0], d[1], p[0] * d[1] - p[1] * d[0]])
    lever = max(float(np.max(np.linalg.norm(points, axis=1))), 1e-300)
    scale = np.array([1.0, 1.0, 1.0 / lever])
    generators, _ = friction_cone_generators(points, normals, friction)
    target = -wrench * scale
    target /= np.linalg.norm(target)
    _, residual = nnls(generators * scale[:, None], target)
    stays = residual <= BALANCE_RTOL
    jams = stays and jamming_subset(points, normals, friction, wrench) is not None
    return bool(stays), bool(jams)


def order_candidates(boundary, fixels, candidates: Sequence[Candidate]) -> List[int]:
    """Return the candidates to verify: held-stable without a predicted jam, then with one."""
    clean, jamming = [], []
    for i, cand in enumerate(candidates):
        stays, jams = seated_balance(boundary, fixels, cand)
        if stays:
            (jamming if jams else clean).append(i)
    return clean + jamming


def _push_point(cand: Candidate, seed: Optional[PushPoint], pose: np.ndarray, mode: str,
                magnitude: float, h: float) -> PushPoint:
    rot, _ = pose_matrix(pose)
    position = to_fixture(pose, cand.position)
    direction = rot @ cand.direction
    r = position - pose[:2]
    unit = np.array([direction[0], direction[1], r[0] * direction[1] - r[1] * direction[0]])
    force = magnitude * direction if mode == 'hold' else np.full(2, math.nan)
    if seed is not None:
        return replace(seed, execution=mode, force=force, source='region')
    impulse = magnitude * unit * (h if mode == 'hold' else 1.0)
    nan = math.nan
    return PushPoint(position=position, direction=direction, segment=cand.segment,
                     tau=cand.tau, min_impulse=nan, max_impulse=nan, impulse=impulse,
                     angular_margin=nan, magnitude_tolerance=nan, position_tolerance=nan,
                     score=nan, execution=mode, force=force, source=cand.source)


def verify_plan(scenario, points: Sequence[PushPoint], fixels,
                progress: Optional[Callable[[VerifyProgress], None]] = None,
                should_stop: Optional[Callable[[], bool]] = None,
                deadline: Optional[float] = None) -> VerifiedPushes:
    """
    Generate, order and verify candidate pushes for a planned scenario.

    Parameters
    ----------
    scenario : Scenario
        With ``verify.rollouts > 0`` and a body part with a boundary.
    points : sequence of PushPoint
        The planner's ranked one-step pushes (seeds, fixture frame).
    fixels : sequence of Fixel
        The scenario's fixels.
    progress, should_stop, deadline
        See :meth:`seating_planner.planner.Planner.plan`.

    Returns
    -------
    VerifiedPushes

    """
    part = scenario.problem.part
    boundary = part.boundary
    pose = np.asarray(part.pose, dtype=float)
    mode = scenario.execution.mode
    verify = scenario.verify
    cands = generate_candidates(boundary, pose, scenario.pusher.friction, seeds=points)
    seeds: List[Optional[PushPoint]] = [None] * len(cands)
    for i, cand in enumerate(cands):
        if cand.source == 'region':
            seeds[i] = _match_seed(cand, points, pose)
    order = order_candidates(boundary, fixels, cands)
    region_sizes = [float(np.linalg.norm(p.impulse[:2])) for p in points]
    strike_default = float(np.median(region_sizes)) if region_sizes else \
        float(part.mass) * float(boundary.scale) / HOLD_TIME_SCALE
    specs, made = [], []
    for i in order:
        cand = cands[i]
        if mode == 'hold':
            magnitude = hold_force(part)
        elif seeds[i] is not None:
            magnitude = float(np.linalg.norm(seeds[i].impulse[:2]))
        else:
            magnitude = strike_default
        specs.append(PushSpec(np.asarray(cand.position), np.asarray(cand.direction),
                              magnitude))
        made.append(_push_point(cand, seeds[i], pose, mode, magnitude,
                                scenario.problem.time_step))
    tol = scenario.execution.seat_tolerance * float(boundary.scale)

    def report(checked, total, done, planned, stats):
        if progress is None:
            return
        best = _ranked(made, stats, tol)
        progress(VerifyProgress(candidates_checked=checked, candidates_total=total,
                                rollouts_done=done, rollouts_total=planned,
                                best=best[0] if best and best[0].rollouts else None))

    run = verify_pushes(part, fixels, specs, verify.rollouts, verify.pose_uncertainty,
                        verify.friction_uncertainty, mode, tol, verify.candidates,
                        seed=verify.seed, progress=report, should_stop=should_stop,
                        deadline=deadline)
    ranked = _ranked(made, run.stats, tol)
    return VerifiedPushes(points=tuple(ranked), cancelled=run.cancelled,
                          budget_reached=run.budget_reached, candidates=len(cands),
                          screened=len(run.stats), rollouts=run.rollouts_done)


def _match_seed(cand: Candidate, points: Sequence[PushPoint], pose: np.ndarray
                ) -> Optional[PushPoint]:
    position = to_fixture(pose, cand.position)
    for point in points:
        if np.allclose(point.position, position, atol=1e-9, rtol=0.0):
            return point
    return None


def _ranked(made: Sequence[PushPoint], stats, tol: float) -> List[PushPoint]:
    out = []
    for k, point in enumerate(made):
        if k < len(stats) and stats[k].n:
            out.append(replace(point, **summarize(stats[k], tol)))
        else:
            out.append(point)

    def key(p: PushPoint):
        lower = -1.0 if math.isnan(p.success_lower) else p.success_lower
        rate = -1.0 if math.isnan(p.success_rate) else p.success_rate
        return (-lower, -rate, -p.rollouts)
    return sorted(out, key=key)
