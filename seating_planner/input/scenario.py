"""
Scenario files: the YAML format read by ``seating-planner plan`` (documented in the README).

A scenario is a part, either its contacts (as the paper states them, at the
current configuration) or the fixture's fixels (positions and normals from
which the gaps follow with the part's boundary and pose), the time step, and
the pusher and push-region settings.  Unknown keys are rejected so that a
typing mistake does not silently fall back to a default.
"""

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Tuple, Union

import numpy as np
# The limits and checks, and the execution settings, live in seating_planner.checks,
# seating_planner.input.validation and seating_planner.execution.config; re-exported
# here for the importers of seating_planner.input.scenario.
from seating_planner.checks import (  # noqa: F401
    as_count, as_friction, as_scalar, check_keys, check_magnitude, check_range, INERTIA_RANGE,
    MASS_RANGE, MAX_FRICTION, MAX_MAGNITUDE, TIME_STEP_RANGE)
from seating_planner.dynamics.model import Contact, Fixel, Part, Problem, problem_from_fixels
from seating_planner.errors import GeometryError, InvalidInputError, ScenarioError
from seating_planner.execution.config import (  # noqa: F401
    DEFAULT_VERIFY_BUDGET, EXECUTION_MODES, ExecutionConfig, MAX_ROLLOUTS, MAX_THREADS,
    MAX_VERIFY_CANDIDATES, PusherConfig, TIP_KEYS, VerifyConfig)
from seating_planner.execution.tip import TipConfig  # noqa: F401
from seating_planner.geometry import Boundary
from seating_planner.input.cad import read_outline, read_pins
from seating_planner.input.validation import check_fixels, check_limits, check_part  # noqa: F401
import yaml

TOP_KEYS = {'name', 'description', 'time_step', 'part', 'contacts', 'fixels', 'pusher',
            'push_region', 'execution', 'verify'}
PART_KEYS = {'kind', 'mass', 'density', 'inertia', 'velocity', 'pose', 'boundary'}
BOUNDARY_KEYS = {'kind', 'points'}
#: Keys of a boundary read from a drawing (``part.boundary.file``).
BOUNDARY_FILE_KEYS = {'file', 'layer', 'units', 'tolerance', 'origin'}
#: Keys of fixels read from the pins of a drawing (``fixels: {file: ...}``).
FIXEL_FILE_KEYS = {'file', 'layer', 'units', 'tolerance', 'friction'}
#: A hand-typed inertia beside a drawing that differs from the outline's by more than
#: this share gives a warning (:attr:`Scenario.warnings`).
INERTIA_CHECK = 0.01
CONTACT_KEYS = {'point', 'normal', 'gap', 'friction'}
FIXEL_KEYS = {'position', 'normal', 'friction'}
PUSHER_KEYS = {'friction', 'tip', 'approach_speed', 'lateral_stiffness'}
REGION_KEYS = {'resolution', 'max_push_points', 'require_stability', 'check_certainty',
               'simulate_substeps', 'time_budget'}
EXECUTION_KEYS = {'mode', 'seat_tolerance'}
VERIFY_KEYS = {'rollouts', 'pose_uncertainty', 'friction_uncertainty',
               'pusher_friction_uncertainty', 'candidates', 'seed', 'threads', 'time_budget'}

#: Default planning time budget of :class:`PushRegionConfig` [s].
DEFAULT_TIME_BUDGET = 2.0


@dataclass(frozen=True)
class PushRegionConfig:
    """
    Settings of the pushing-region search.

    Parameters
    ----------
    resolution : float
        Pieces shorter than this arc length [m] are not split further.
    max_push_points : int
        How many ranked push points to report (>= 1).
    require_stability : bool
        Classify against the conservative stable seating set instead of the
        seating set, so that a push held after contact does not unseat the part.
    check_certainty : bool
        Check every ranked push against all solutions of the one-step LCP
        (paper §6, nonuniqueness) and rank certain pushes first; costs about
        0.1 s per push point.
    simulate_substeps : int
        When > 0, run every ranked push through the multi-step simulator with
        this many sub-steps (a constant push force over h, contacts recomputed
        from the geometry), try 1, 2 and 4 times its magnitude, and rank the
        pushes that seat first; about 0.1 s per simulation.  0: off.
    time_budget : float or None
        Planning time budget [s] of :meth:`seating_planner.planner.Planner.plan`
        (None: unlimited).  When it runs out, the plan stops refining the push
        region and checking further pushes, and returns what it has found, with
        ``PlanResult.time_budget_reached`` set (see the planner).

    """

    resolution: float = 0.01
    max_push_points: int = 10
    require_stability: bool = False
    check_certainty: bool = False
    simulate_substeps: int = 0
    time_budget: Optional[float] = DEFAULT_TIME_BUDGET

    def __post_init__(self) -> None:
        """Validate the fields."""
        object.__setattr__(self, 'resolution', as_scalar(
            self.resolution, 'push_region.resolution', minimum=0.0, strict=True))
        if self.time_budget is not None:
            object.__setattr__(self, 'time_budget', as_scalar(
                self.time_budget, 'push_region.time_budget', minimum=0.0, strict=True))
        object.__setattr__(self, 'max_push_points', as_count(
            self.max_push_points, 'push_region.max_push_points', 1))
        object.__setattr__(self, 'simulate_substeps', as_count(
            self.simulate_substeps, 'push_region.simulate_substeps', 0, 100000))
        for name in ('require_stability', 'check_certainty'):
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                raise InvalidInputError(f'must be true or false, got {value!r}',
                                        field=f'push_region.{name}')


@dataclass(frozen=True)
class Scenario:
    """
    A loaded scenario.

    Attributes
    ----------
    problem : Problem
        Part, contacts (given, or computed from the fixels) and time step.
    pusher : PusherConfig
    push_region : PushRegionConfig
    fixels : tuple of Fixel
        The fixels when the scenario gave them (empty otherwise).
    name : str
    execution : ExecutionConfig
        How the pushes are executed (default: held).
    verify : VerifyConfig
        Time-resolved verification under uncertainty (default: off).

    """

    problem: Problem
    pusher: PusherConfig = PusherConfig()
    push_region: PushRegionConfig = PushRegionConfig()
    fixels: Tuple[Fixel, ...] = ()
    name: str = field(default='scenario')
    execution: ExecutionConfig = ExecutionConfig()
    verify: VerifyConfig = VerifyConfig()
    #: What the front ends should tell the user (e.g. a typed inertia that the drawing
    #: contradicts); the library never prints them.
    warnings: Tuple[str, ...] = ()
    #: The part's drawing when ``part.boundary.file`` gave it
    #: (:class:`seating_planner.input.cad.Outline`), else None.
    outline: Optional[Any] = None


def _require(data: Mapping, key: str, where: str) -> Any:
    if key not in data:
        prefix = f'{where}.' if where else ''
        raise ScenarioError('is required', field=f'{prefix}{key}')
    return data[key]


def _boundary(data: Any):
    data = check_keys(data, BOUNDARY_KEYS, 'part.boundary')
    kind = _require(data, 'kind', 'part.boundary')
    points = _require(data, 'points', 'part.boundary')
    try:
        pts = np.array(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ScenarioError('expected a list of [x, y] pairs',
                            field='part.boundary.points') from exc
    check_magnitude(pts[np.isfinite(pts)], 'part.boundary.points')  # before any arithmetic
    return Boundary(kind=kind, points=pts)


def _outline(data: Any, base: Optional[Path]):
    """Return the :class:`seating_planner.input.cad.Outline` of a ``part.boundary`` with a file."""
    data = check_keys(data, BOUNDARY_FILE_KEYS, 'part.boundary')
    return read_outline(data['file'], layer=data.get('layer'), units=data.get('units'),
                        tolerance=data.get('tolerance'), origin=data.get('origin'), base=base)


def _part(data: Any, base: Optional[Path] = None) -> Tuple[Part, Any, Tuple[str, ...]]:
    """Return the part, its drawing (or None) and the warnings about it."""
    data = check_keys(data, PART_KEYS, 'part')
    kind = data.get('kind', 'body')
    if kind == 'point':
        velocity = data.get('velocity', [0.0, 0.0])
        pose = data.get('pose', [0.0, 0.0])
        inertia = data.get('inertia')
    else:
        velocity = data.get('velocity', [0.0, 0.0, 0.0])
        pose = data.get('pose', [0.0, 0.0, 0.0])
        inertia = data.get('inertia')
    for key, value in (('velocity', velocity), ('pose', pose)):
        if value is not None and (not isinstance(value, (list, tuple)) or any(
                isinstance(v, (list, tuple, Mapping)) for v in value)):
            raise ScenarioError(f'expected a list of numbers, got {value!r}', field=f'part.{key}')
    raw = data.get('boundary')
    outline = None
    if isinstance(raw, Mapping) and 'file' in raw:
        outline = _outline(raw, base)
        boundary = outline.boundary
    else:
        boundary = _boundary(raw) if raw is not None else None
    mass, notes = _mass(data, outline)
    if inertia is None and outline is not None and kind != 'point':
        inertia = outline.inertia(as_scalar(mass, 'part.mass', minimum=0.0, strict=True))
    elif outline is not None and kind != 'point':
        typed = as_scalar(inertia, 'part.inertia', minimum=0.0, strict=True)
        drawn = outline.inertia(as_scalar(mass, 'part.mass', minimum=0.0, strict=True))
        if abs(typed - drawn) > INERTIA_CHECK * drawn:
            notes += (f"part.inertia: {typed:.6g} kg m^2 differs from the outline's "
                      f'{drawn:.6g} (uniform density) by {abs(typed - drawn) / drawn:.1%}; '
                      f'using the typed value',)
    if inertia is None and kind != 'point':
        _require(data, 'inertia', 'part')
    return Part(mass=mass, inertia=inertia, velocity=velocity, kind=kind, pose=pose,
                boundary=boundary), outline, notes


def _mass(data: Mapping, outline) -> Tuple[Any, Tuple[str, ...]]:
    """Return ``part.mass``, or the mass of ``part.density`` [kg/m^2] over the outline."""
    if 'density' not in data:
        if 'mass' not in data and outline is not None:
            raise ScenarioError('is required (or part.density [kg/m^2] with a drawing)',
                                field='part.mass')
        return _require(data, 'mass', 'part'), ()
    if outline is None:
        raise ScenarioError('needs the outline of a drawing (part.boundary.file); give '
                            'part.mass', field='part.density')
    if 'mass' in data:
        raise ScenarioError('give part.mass or part.density, not both', field='part.density')
    density = as_scalar(data['density'], 'part.density', minimum=0.0, strict=True)
    check_range(density, 'part.density', 0.0, MAX_MAGNITUDE)
    return density * outline.area, ()


def _file_fixels(data: Mapping, outline, base: Optional[Path]) -> Tuple[Fixel, ...]:
    """Return the fixels of the pins of a drawing (``fixels: {file: ..., layer: ...}``)."""
    data = check_keys(data, FIXEL_FILE_KEYS, 'fixels')
    if outline is None:
        raise ScenarioError('fixels from a drawing need the part from a drawing '
                            '(part.boundary.file): the pins touch its outline',
                            field='fixels.file')
    friction = data.get('friction', 0.0)
    pins = read_pins(_require(data, 'file', 'fixels'), _require(data, 'layer', 'fixels'),
                     outline, units=data.get('units'), tolerance=data.get('tolerance'),
                     base=base)
    return tuple(Fixel(position=pin.position, normal=pin.normal, friction=friction,
                       name=f'fixels[{i}] ({pin.name})') for i, pin in enumerate(pins))


def _contacts(items: Any) -> Tuple[Contact, ...]:
    if not isinstance(items, list):
        raise ScenarioError('expected a list', field='contacts')
    contacts = []
    for i, item in enumerate(items):
        where = f'contacts[{i}]'
        item = check_keys(item, CONTACT_KEYS, where)
        contacts.append(Contact(
            point=_require(item, 'point', where), normal=_require(item, 'normal', where),
            gap=_require(item, 'gap', where), friction=item.get('friction', 0.0), name=where))
    return tuple(contacts)


def _fixels(items: Any) -> Tuple[Fixel, ...]:
    if not isinstance(items, list):
        raise ScenarioError('expected a list', field='fixels')
    fixels = []
    for i, item in enumerate(items):
        where = f'fixels[{i}]'
        item = check_keys(item, FIXEL_KEYS, where)
        fixels.append(Fixel(position=_require(item, 'position', where),
                            normal=_require(item, 'normal', where),
                            friction=item.get('friction', 0.0), name=where))
    return tuple(fixels)


def scenario_from_dict(data: Any, name: str = 'scenario',
                       base: Optional[Path] = None) -> Scenario:
    """
    Build a :class:`Scenario` from the parsed YAML mapping.

    Parameters
    ----------
    data : mapping
        The document (see the README for the format).
    name : str
        Default name when the document has none.
    base : pathlib.Path, optional
        The folder that relative drawing files (``part.boundary.file``) are in.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError, InvalidInputError, GeometryError, DegenerateFixtureError
        One error naming the field at fault.

    """
    if data is None:
        raise ScenarioError('the scenario is empty')
    data = check_keys(data, TOP_KEYS, '')
    part, outline, notes = _part(_require(data, 'part', ''), base)
    check_part(part)
    time_step = data.get('time_step', 1.0)
    if ('contacts' in data) == ('fixels' in data):
        raise ScenarioError('give exactly one of contacts or fixels', field='contacts')
    fixels: Tuple[Fixel, ...] = ()
    if 'contacts' in data:
        problem = Problem(part, _contacts(data['contacts']), time_step)
    else:
        if isinstance(data['fixels'], Mapping):
            fixels = _file_fixels(data['fixels'], outline, base)
        else:
            fixels = _fixels(data['fixels'])
        if part.boundary is None:
            raise GeometryError('fixels need the part boundary to compute the gaps',
                                field='part.boundary')
        check_fixels(part, fixels)
        problem = problem_from_fixels(part, fixels, time_step)
    pusher = PusherConfig(**check_keys(data.get('pusher') or {}, PUSHER_KEYS, 'pusher'))
    region = PushRegionConfig(**check_keys(
        data.get('push_region') or {}, REGION_KEYS, 'push_region'))
    execution = ExecutionConfig(**check_keys(
        data.get('execution') or {}, EXECUTION_KEYS, 'execution'))
    verify = VerifyConfig(**check_keys(data.get('verify') or {}, VERIFY_KEYS, 'verify'))
    if verify.rollouts > 0 and (part.boundary is None or part.kind != 'body'):
        raise ScenarioError('verification needs a body part with a boundary',
                            field='verify.rollouts')
    pusher.tip_for(execution.mode)      # a strike with a tip of a body is refused here
    label = data.get('name', name)
    scenario = Scenario(problem=problem, pusher=pusher, push_region=region, fixels=fixels,
                        name=str(label), execution=execution, verify=verify,
                        warnings=notes, outline=outline)
    check_limits(scenario)
    return scenario


def load_scenario(path: Union[str, Path]) -> Scenario:
    """
    Read and validate a scenario YAML file.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        The file cannot be read, is not YAML, is empty, or has unknown keys.
    InvalidInputError, GeometryError, DegenerateFixtureError
        A value is invalid.

    """
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        raise ScenarioError(f'cannot read {path}: {exc.strerror}', field='scenario') from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f'{path} is not UTF-8 text', field='scenario') from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}' if mark is not None else ''
        raise ScenarioError(f'{path} is not valid YAML{where}', field='scenario') from exc
    if data is None:
        raise ScenarioError(f'{path} is empty', field='scenario')
    return scenario_from_dict(data, name=path.stem, base=path.parent)
