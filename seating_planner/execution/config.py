"""
How the robot executes a push: the pusher, the execution mode, the verification settings.

The ``pusher:``, ``execution:`` and ``verify:`` sections of a scenario
(:mod:`seating_planner.input.scenario` reads them); see doc/verification.md.
"""

from dataclasses import dataclass
from typing import Mapping, Optional, Tuple

import numpy as np
from seating_planner.checks import as_count, as_friction, as_scalar, check_keys, check_range, \
    MAX_MAGNITUDE
from seating_planner.errors import InvalidInputError
from seating_planner.execution.tip import TipConfig

TIP_KEYS = {'shape', 'radius', 'width'}
#: Execution models of a push (see :class:`ExecutionConfig`).
EXECUTION_MODES = ('hold', 'strike')
#: The modes whose push is a force held over time [N]; the others' is an impulse [N s].
FORCE_MODES = ('hold',)
#: Most rollouts per push accepted by ``verify.rollouts``.
MAX_ROLLOUTS = 10000
#: Most candidates accepted by ``verify.candidates``.
MAX_VERIFY_CANDIDATES = 1000
#: Most threads accepted by ``verify.threads``.
MAX_THREADS = 64
#: A verified push is robust (else the plan says ``'no_robust_push'``) when it seats in at
#: least ROBUST_RATE of its rollouts with a 95 % lower bound of at least ROBUST_LOWER.  A
#: rate of 0.86 on 64 rollouts (lower bound 0.75) is an honest figure, not a push a
#: sensorless cell can rely on; the bound keeps a rate on a handful of rollouts (2 of 2:
#: lower bound 0.34) from counting.
ROBUST_RATE = 0.9
ROBUST_LOWER = 0.5

#: Default time budget of a verified plan [s] (:class:`VerifyConfig`): the shipped
#: verified scenarios take well under a minute each on a 2-core machine.
DEFAULT_VERIFY_BUDGET = 300.0


@dataclass(frozen=True)
class PusherConfig:
    """
    The robot's pushing tool (section ``pusher:``).

    Parameters
    ----------
    friction : float
        Coulomb friction between the tip and the part (>= 0).
    tip : TipConfig or None
        The tip's shape (:class:`seating_planner.execution.tip.TipConfig`); None: the default,
        a round tip of radius 1 % of the part size for held pushes (strikes are
        modelled as an impulse on the part, ``applied_force``).
    approach_speed : float or None
        Speed limit of the tip along its line [m/s] (the force controller's damping is
        ``force / approach_speed``); None: a quarter of the part size per second.
    lateral_stiffness : float or None
        Stiffness of the robot across the line [N/m] (a compliant robot); None: the
        line is held rigidly.

    """

    friction: float = 0.0
    tip: Optional[TipConfig] = None
    approach_speed: Optional[float] = None
    lateral_stiffness: Optional[float] = None

    def __post_init__(self) -> None:
        """Validate the fields."""
        object.__setattr__(self, 'friction', as_friction(self.friction, 'pusher.friction'))
        tip = self.tip
        if isinstance(tip, Mapping):
            tip = TipConfig(**check_keys(tip, TIP_KEYS, 'pusher.tip'))
        elif tip is not None and not isinstance(tip, TipConfig):
            raise InvalidInputError(f'expected a mapping with shape, got {tip!r}',
                                    field='pusher.tip')
        object.__setattr__(self, 'tip', tip)
        for name in ('approach_speed', 'lateral_stiffness'):
            value = getattr(self, name)
            if value is not None:
                value = as_scalar(value, f'pusher.{name}', minimum=0.0, strict=True)
                check_range(value, f'pusher.{name}', 0.0, MAX_MAGNITUDE)
                object.__setattr__(self, name, value)

    def tip_for(self, mode: str) -> TipConfig:
        """
        Return the tip a push of this execution mode uses (the default resolved).

        Raises
        ------
        InvalidInputError
            A strike with a tip of a body (``pusher.tip.shape``): a strike is modelled as
            an impulse on the part only.

        """
        if self.tip is None:
            return TipConfig('round') if mode == 'hold' else TipConfig('applied_force')
        if mode == 'strike' and self.tip.physical:
            raise InvalidInputError('a strike is modelled as an impulse on the part: give '
                                    'applied_force, or execution.mode hold',
                                    field='pusher.tip.shape')
        return self.tip


@dataclass(frozen=True)
class ExecutionConfig:
    """
    How a robot executes a push (section ``execution:``).

    Parameters
    ----------
    mode : str
        ``'hold'`` (default): a constant force at the push point along the
        push direction, held until the part is seated and at rest;
        ``'strike'``: the impulse at once, then the part coasts.
    seat_tolerance : float
        Gaps within this fraction of the part size count as seated (> 0, < 1).

    """

    mode: str = 'hold'
    seat_tolerance: float = 1e-3

    def __post_init__(self) -> None:
        """Validate the fields."""
        if not isinstance(self.mode, str) or self.mode not in EXECUTION_MODES:
            raise InvalidInputError(f'must be one of {", ".join(EXECUTION_MODES)}, got '
                                    f'{self.mode!r}', field='execution.mode')
        tol = as_scalar(self.seat_tolerance, 'execution.seat_tolerance', minimum=0.0,
                        strict=True)
        check_range(tol, 'execution.seat_tolerance', 0.0, 0.5)
        object.__setattr__(self, 'seat_tolerance', tol)


@dataclass(frozen=True)
class VerifyConfig:
    """
    Time-resolved verification of the pushes under uncertainty (section ``verify:``).

    Parameters
    ----------
    rollouts : int
        Rollouts per push, N (0: verification off, the default).
    pose_uncertainty : tuple of float
        +- uniform start-pose error (dx [m], dy [m], dtheta [rad]), each >= 0.
    friction_uncertainty : float
        +- relative uniform error of every fixel's friction, from 0 to 1.
    pusher_friction_uncertainty : float
        +- relative uniform error of the pusher's friction, from 0 to 1.
    candidates : int
        Candidates verified with all N rollouts (the others are screened with a few).
    seed : int
        Seed of the perturbation draws: rollouts are deterministic for a seed.
    threads : int
        Threads of the batched MuJoCo rollouts (1 to :data:`MAX_THREADS`); the
        results do not depend on it.
    time_budget : float or None
        Time budget of the whole verified plan, planning and verification [s] (it
        replaces ``push_region.time_budget`` when ``rollouts > 0``; None: unlimited).

    """

    rollouts: int = 0
    pose_uncertainty: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    friction_uncertainty: float = 0.0
    candidates: int = 10
    seed: int = 0
    threads: int = 2
    pusher_friction_uncertainty: float = 0.0
    time_budget: Optional[float] = DEFAULT_VERIFY_BUDGET

    def __post_init__(self) -> None:
        """Validate the fields."""
        object.__setattr__(self, 'threads', as_count(self.threads, 'verify.threads', 1,
                                                     MAX_THREADS))
        object.__setattr__(self, 'rollouts', as_count(
            self.rollouts, 'verify.rollouts', 0, MAX_ROLLOUTS))
        object.__setattr__(self, 'candidates', as_count(
            self.candidates, 'verify.candidates', 1, MAX_VERIFY_CANDIDATES))
        object.__setattr__(self, 'seed', as_count(self.seed, 'verify.seed', 0, 2 ** 63 - 1))
        values = self.pose_uncertainty
        if isinstance(values, (str, bytes, Mapping)) or np.ndim(values) != 1 or \
                np.size(values) != 3:
            raise InvalidInputError(f'expected [dx, dy, dtheta], got {values!r}',
                                    field='verify.pose_uncertainty')
        pose = tuple(as_scalar(v, f'verify.pose_uncertainty[{i}]', minimum=0.0)
                     for i, v in enumerate(values))
        check_range(max(pose[:2]), 'verify.pose_uncertainty', 0.0, MAX_MAGNITUDE)
        check_range(pose[2], 'verify.pose_uncertainty[2]', 0.0, 1.0)
        object.__setattr__(self, 'pose_uncertainty', pose)
        for name in ('friction_uncertainty', 'pusher_friction_uncertainty'):
            friction = as_scalar(getattr(self, name), f'verify.{name}', minimum=0.0)
            check_range(friction, f'verify.{name}', 0.0, 1.0)
            object.__setattr__(self, name, friction)
        if self.time_budget is not None:
            object.__setattr__(self, 'time_budget', as_scalar(
                self.time_budget, 'verify.time_budget', minimum=0.0, strict=True))
