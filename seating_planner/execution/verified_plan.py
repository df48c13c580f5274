r"""
Verified pushes for a plan: candidates over the whole boundary, screened and rolled out.

The planner's ranked one-step pushes seed
:func:`seating_planner.pushing.candidates.generate_candidates` (whole boundary,
polygon vertices, friction-cone directions); candidates that cannot stay seated
under their held wrench are dropped and those with a predicted jam (:mod:`.jamming`)
go last; the rest are verified in MuJoCo under uncertainty (:mod:`.verification`) and
ranked by the Wilson lower bound of their seat rate.  See ``doc/verification.md``.
"""

from dataclasses import dataclass, replace
import math
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from seating_planner.execution.jamming import can_hold, contacts_at, held_wrench, jamming_subset
from seating_planner.execution.mujoco_model import BSPLINE_SAMPLES, outline
from seating_planner.execution.tip import plan_line, tip_execution, TipExecution
from seating_planner.execution.verification import (
    hold_force, HOLD_TIME_SCALE, PushSpec, PushTrial, summarize, verify_pushes, VerifyProgress)
from seating_planner.geometry import pose_matrix, to_fixture
from seating_planner.pushing.candidates import (
    Candidate, generate_candidates, reflex_vertices, spread_order, vertex_directions)
from seating_planner.pushing.plate_candidates import plate_candidates
from seating_planner.pushing.ranking import PushPoint

#: Refinement steps: round k moves a push by REFINE_STEPS[k] times the candidate spacing
#: (perimeter / 64) along the boundary each way, or turns a vertex push by that fraction
#: of its normal cone.
REFINE_STEPS = ((0.25, 0.5), (0.125,), (0.0625,))

#: Neighbourhood of the tie-break between equally verified pushes, times the spacing.
POOL_SPACING = 0.25

#: With a tip, boundary candidates every perimeter / TIP_SAMPLES (robust stretches of a
#: curved part are a few centimetres long: perimeter / 64 stepped over one).
TIP_SAMPLES = 128

#: With a tip, directions are fanned this far [rad] each side of a face's normal and beyond
#: a vertex's normal cone (wider than the pusher's friction cone: a tip may slide).
TIP_FAN = 0.35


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
        Candidates generated; ``screened``: how many got at least one rollout (fewer than
        were scheduled when the verification was stopped or ran out of time).
    rollouts : int
        Rollouts run.

    """

    points: Tuple[PushPoint, ...]
    cancelled: bool
    budget_reached: bool
    candidates: int
    screened: int
    rollouts: int


def seated_balance(seated, candidate: Candidate, wrench_pose: np.ndarray) -> Tuple[bool, bool]:
    r"""
    Return (stays seated, may jam) for a held candidate at the seated pose.

    The wrench :math:`w` is the one the rollouts hold: the push at the start
    pose ``wrench_pose``, fixed in the fixture frame
    (:func:`seating_planner.execution.jamming.held_wrench`).  Stays seated: all the seated
    contacts can balance it (:func:`seating_planner.execution.jamming.can_hold`); may
    jam: a proper subset can (:func:`seating_planner.execution.jamming.jamming_subset`).
    ``seated`` is ``contacts_at(boundary, fixels)``: the contacts at the goal pose.
    """
    points, normals, friction = seated
    wrench = held_wrench(candidate, wrench_pose)
    stays = can_hold(points, normals, friction, wrench)
    jams = stays and jamming_subset(points, normals, friction, wrench) is not None
    return bool(stays), bool(jams)


def order_candidates(seated, candidates: Sequence[Candidate],
                     wrench_pose: np.ndarray, jams_last: bool = True) -> List[int]:
    """
    Return the candidates to verify: held-stable without a predicted jam, then with one.

    With ``jams_last`` false, the held-stable ones in their given order.
    """
    clean, jamming = [], []
    points, normals, friction = seated
    for i, cand in enumerate(candidates):
        if not jams_last:       # the jam test is not used: its LPs are not solved either
            if can_hold(points, normals, friction, held_wrench(cand, wrench_pose)):
                clean.append(i)
            continue
        stays, jams = seated_balance(seated, cand, wrench_pose)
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
    tip = scenario_tip(scenario)
    spread = scenario.pusher.friction if tip is None else \
        max(scenario.pusher.friction, math.tan(TIP_FAN))
    spacing = None if tip is None else boundary.perimeter / TIP_SAMPLES
    generated = spread_order(generate_candidates(boundary, pose, spread, seeds=points,
                                                 spacing=spacing))
    if tip is not None and tip.shape == 'flat':
        generated = list(plate_candidates(
            outline(boundary), pose, tip.size,
            1 if boundary.kind == 'polygon' else BSPLINE_SAMPLES,
            float(boundary.scale))) + generated
    reaches = _Reaches(scenario, tip, fixels)
    cands = tuple(reaches.label(c) for c in generated if reaches(c))
    seeds: List[Optional[PushPoint]] = [None] * len(cands)
    for i, cand in enumerate(cands):
        if cand.source == 'region':
            seeds[i] = _match_seed(cand, points, pose)
    seated = contacts_at(boundary, fixels)     # the same for every candidate
    # With a tip the jam test's order is not used: it predicts jams of a force fixed to
    # the part, and sent the curved part's one robust plate push past the screening cap.
    order = order_candidates(seated, cands, pose, jams_last=tip is None)
    region_sizes = [float(np.linalg.norm(p.impulse[:2])) for p in points]
    strike_default = float(np.median(region_sizes)) if region_sizes else \
        float(part.mass) * float(boundary.scale) / HOLD_TIME_SCALE
    tried: List[Candidate] = []

    def trial(cand: Candidate, seed: Optional[PushPoint]) -> PushTrial:
        """Return the trial of ``cand``: its PushSpec, labelled with it and its PushPoint."""
        if mode == 'hold':
            magnitude = hold_force(part)
        elif seed is not None:
            magnitude = float(np.linalg.norm(seed.impulse[:2]))
        else:
            magnitude = strike_default
        tried.append(cand)
        point = _push_point(cand, seed, pose, mode, magnitude, scenario.problem.time_step)
        # The push simulated is the one reported, as a user gets it back from the point
        # (push_spec): a spec kept from the candidate differs from it by round-off, which
        # can flip a marginal rollout.
        return PushTrial(spec=push_spec(scenario, point), label=(cand, point))

    trials = [trial(cands[i], seeds[i]) for i in order]
    cones = {v: (d[0], d[-1]) for v, d in vertex_directions(
        boundary, spread, 2)} if boundary.kind == 'polygon' else {}

    dedup = 1e-9 * float(boundary.scale)

    def known(cand: Candidate) -> bool:
        return any(np.linalg.norm(c.position - cand.position) <= dedup and
                   float(np.dot(c.direction, cand.direction)) >= 1.0 - 1e-12 for c in tried)

    def neighbours(near_of: PushTrial, round_: int) -> List[PushTrial]:
        out = []
        for near in _nearby(boundary, near_of.label[0], REFINE_STEPS[round_], cones):
            if not known(near) and reaches(near) and can_hold(
                    *seated, held_wrench(near, pose)):
                out.append(trial(reaches.label(near), None))
        return out

    tol = scenario.execution.seat_tolerance * float(boundary.scale)

    def report(checked, total, done, planned, so_far):
        if progress is None:
            return
        best = _ranked(so_far, tol)
        progress(VerifyProgress(candidates_checked=checked, candidates_total=total,
                                rollouts_done=done, rollouts_total=planned,
                                best=best[0] if best and best[0].rollouts else None))

    run = verify_pushes(part, fixels, trials, verify.rollouts, verify.pose_uncertainty,
                        verify.friction_uncertainty, mode, tol, verify.candidates,
                        seed=verify.seed, progress=report, should_stop=should_stop,
                        deadline=deadline, neighbours=neighbours,
                        pool_radius=POOL_SPACING * boundary.perimeter / 64,
                        threads=verify.threads, tip=tip,
                        pusher_friction=scenario.pusher.friction,
                        pusher_uncertainty=verify.pusher_friction_uncertainty)
    return VerifiedPushes(points=tuple(_ranked(run.trials, tol, verify.rollouts)),
                          cancelled=run.cancelled,
                          budget_reached=run.budget_reached,
                          candidates=len(generated) - len(order) + len(run.trials),
                          screened=sum(1 for t in run.trials if t.stats.n),
                          rollouts=run.rollouts_done)


def scenario_tip(scenario) -> Optional[TipExecution]:
    """Return the scenario's tip resolved for its part and uncertainty (None: applied force)."""
    boundary = scenario.problem.part.boundary
    return tip_execution(scenario.pusher, scenario.execution.mode, float(boundary.scale),
                         outline(boundary), scenario.verify.pose_uncertainty)


def push_line(scenario, point: PushPoint):
    """
    Return the tip's line of a push of ``scenario`` (:class:`seating_planner.execution.tip.Line`).

    None for an applied force.  The line is planned at the part's start pose and
    fixed in the fixture frame: where the tip starts (``start``), its direction,
    and why it would not reach the point (``blocked``, ``''`` when it does).
    """
    tip = scenario_tip(scenario)
    if tip is None:
        return None
    return _Reaches(scenario, tip, scenario.fixels).line(
        np.asarray(point.position, dtype=float), np.asarray(point.direction, dtype=float))


class _Reaches:
    """Whether the tip reaches a candidate's point along its line (at the nominal pose)."""

    def __init__(self, scenario, tip: Optional[TipExecution], fixels) -> None:
        part = scenario.problem.part
        self.tip = tip
        self.pose = np.asarray(part.pose, dtype=float)
        self.size = float(part.boundary.scale)
        self.fixels = fixels
        rot, _ = pose_matrix(self.pose)
        self.rot = rot
        self.outline = outline(part.boundary) @ rot.T + self.pose[:2]
        self.reflex = set(reflex_vertices(part.boundary)) if part.boundary.kind == 'polygon' \
            else set()

    def __call__(self, cand: Candidate) -> bool:
        """Return True when nothing blocks the candidate's line (always, without a tip)."""
        if self.tip is None:
            return True
        return not self.line(to_fixture(self.pose, cand.position),
                             self.rot @ np.asarray(cand.direction, dtype=float)).blocked

    def line(self, position: np.ndarray, direction: np.ndarray):
        """Return the tip's line through ``position`` along ``direction`` (fixture frame)."""
        return plan_line(self.tip, self.size, position, direction, self.outline, self.fixels)

    def label(self, cand: Candidate) -> Candidate:
        """Return the candidate, a vertex push into a notch labelled ``'notch'``."""
        if cand.source == 'vertex' and cand.segment in self.reflex:
            return replace(cand, source='notch')
        return cand


def push_spec(scenario, point: PushPoint) -> PushSpec:
    """Return the :class:`PushSpec` of a (ranked or verified) push of ``scenario``."""
    part = scenario.problem.part
    pose = np.asarray(part.pose, dtype=float)
    rot, _ = pose_matrix(pose)
    local = rot.T @ (np.asarray(point.position, dtype=float) - pose[:2])
    direction = rot.T @ np.asarray(point.direction, dtype=float)
    if scenario.execution.mode == 'hold':
        magnitude = hold_force(part)
    else:
        magnitude = float(np.linalg.norm(np.asarray(point.impulse)[:2]))
    return PushSpec(local, direction / np.linalg.norm(direction), magnitude)


def _nearby(boundary, cand: Candidate, steps: Sequence[float], cones: dict
            ) -> List[Candidate]:
    """Candidates near ``cand``: moved along the boundary, or a vertex push turned."""
    out = []
    if cand.source in ('flush', 'straddle'):
        return out
    if cand.source in ('vertex', 'notch'):
        lo, hi = cones.get(cand.segment, (None, None))
        if lo is None:
            return out
        a_lo, a_hi = math.atan2(lo[1], lo[0]), math.atan2(hi[1], hi[0])
        width = (a_hi - a_lo + math.pi) % (2 * math.pi) - math.pi
        base = math.atan2(cand.direction[1], cand.direction[0])
        for step in steps:
            for sign in (-1.0, 1.0):
                angle = base + sign * step * width
                offset = (angle - a_lo + math.pi) % (2 * math.pi) - math.pi
                if 0.0 <= offset / width <= 1.0 if width else False:
                    out.append(Candidate(cand.position, (math.cos(angle), math.sin(angle)),
                                         cand.segment, cand.tau, 'vertex'))
        return out
    spacing = boundary.perimeter / 64
    lengths = boundary.segment_lengths()
    normal = boundary.inward_normal(cand.segment, cand.tau)[0]
    turn = math.atan2(float(normal[0] * cand.direction[1] - normal[1] * cand.direction[0]),
                      float(np.dot(normal, cand.direction)))
    for step in steps:
        for sign in (-1.0, 1.0):
            seg, tau = cand.segment, cand.tau + sign * step * spacing / lengths[cand.segment]
            if tau > 1.0:
                seg, tau = (seg + 1) % boundary.n_segments, tau - 1.0
            elif tau < 0.0:
                seg, tau = (seg - 1) % boundary.n_segments, tau + 1.0
            tau = min(max(tau, 0.0), 1.0)
            point = boundary.evaluate(seg, tau)[0]
            n = boundary.inward_normal(seg, tau)[0]
            if not np.all(np.isfinite(n)):
                continue
            c, s = math.cos(turn), math.sin(turn)
            direction = (c * n[0] - s * n[1], s * n[0] + c * n[1])
            out.append(Candidate(point, direction, seg, tau, 'boundary'))
    return out


def _match_seed(cand: Candidate, points: Sequence[PushPoint], pose: np.ndarray
                ) -> Optional[PushPoint]:
    position = to_fixture(pose, cand.position)
    for point in points:
        if np.allclose(point.position, position, atol=1e-9, rtol=0.0):
            return point
    return None


def _ranked(trials: Sequence[PushTrial], tol: float, full: int = 0) -> List[PushPoint]:
    """
    Return the trials' push points with their own rollouts, best ``success_lower`` first.

    Pushes with at least ``full`` rollouts come before the others (a rate on a few
    screening draws, picked as the best of many, is not a claim to put first).
    """
    out, keys = [], []
    for trial in trials:
        point = trial.label[1]
        if trial.stats.n:
            point = replace(point, **summarize(trial.stats, tol))
        out.append(point)
        lower = -1.0 if math.isnan(point.success_lower) else point.success_lower
        near = -1.0 if math.isnan(trial.pooled) else trial.pooled
        keys.append((point.rollouts < full, -lower, -near, -point.rollouts))
    order = sorted(range(len(out)), key=lambda k: keys[k])
    return [out[k] for k in order]
