"""
The ``seating_planner`` node's parameters: declarations, descriptors and their validation.

:data:`PARAMETERS` declares each parameter (name, default, type, description,
descriptor range); :class:`NodeConfig` validates a full set of values with the
library's own types, and :func:`goal_config` applies a ``PlanVerifiedPushes``
goal's overrides on top.  The ranges are applied exactly, not with rclpy's
tolerance (:func:`outside_range`).  The parameters themselves are documented
in doc/ros_interface.md; the node is :mod:`seating_planner.ros.node`.

Imports ROS message types (``rcl_interfaces``) but not rclpy, so a client or a
benchmark can build the node's configuration without a node.
"""

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from seating_planner.dynamics.model import as_scalar, Part, problem_from_fixels
from seating_planner.errors import InvalidInputError
from seating_planner.execution.tip import TIP_SHAPES, TipConfig
from seating_planner.geometry import Boundary, KIND_DEGREES
from seating_planner.input.cad import read_outline
from seating_planner.input.scenario import (
    check_fixels, check_magnitude, EXECUTION_MODES, ExecutionConfig, INERTIA_RANGE, MASS_RANGE,
    MAX_FRICTION, MAX_ROLLOUTS, MAX_THREADS, MAX_VERIFY_CANDIDATES, PusherConfig,
    PushRegionConfig, Scenario, TIME_STEP_RANGE, VerifyConfig)
import yaml

#: The node's default name (and the key of its params file).
NODE_NAME = 'seating_planner'

#: Smallest accepted ``push_region.resolution`` [m] (finer ones are refused: out of range).
MIN_RESOLUTION = 1e-6

#: Range of ``execution.seat_tolerance`` [-]: the library's (0, 0.5]
#: (:class:`seating_planner.input.scenario.ExecutionConfig`), closed at a tolerance far below any
#: contact resolution so that the descriptor states it exactly.
SEAT_TOLERANCE_RANGE = (1e-6, 0.5)
#: Largest ``verify.seed``: the goal's seed is a uint32 (the library accepts up to 2**63 - 1).
MAX_SEED = 2 ** 32 - 1


def _range(low: float, high: float) -> Dict[str, list]:
    return {'floating_point_range': [FloatingPointRange(from_value=low, to_value=high,
                                                        step=0.0)]}


def _integers(low: int, high: int) -> Dict[str, list]:
    return {'integer_range': [IntegerRange(from_value=low, to_value=high, step=1)]}


#: (name, default, type, description, descriptor extras).  The defaults are the paper's
#: Example 2 and equal config/seating_planner.yaml (checked by test/test_ros_node.py).
PARAMETERS: Tuple[Tuple[str, Any, int, str, dict], ...] = (
    ('part.mass', 1.0, ParameterType.PARAMETER_DOUBLE,
     'Mass of the part [kg], > 0.', _range(*MASS_RANGE)),
    ('part.inertia', 1.0, ParameterType.PARAMETER_DOUBLE,
     'Moment of inertia of the part about its centre of mass [kg m^2], > 0.',
     _range(*INERTIA_RANGE)),
    ('part.boundary.kind', 'polygon', ParameterType.PARAMETER_STRING,
     "Kind of the part boundary: 'polygon' or 'bspline' (closed uniform cubic B-spline).",
     {'additional_constraints': 'one of ' + ', '.join(repr(k) for k in KIND_DEGREES)}),
    ('part.boundary.points', [-1.0, -1.0, 1.5, -1.0, 1.5, 1.0, -1.0, 1.0],
     ParameterType.PARAMETER_DOUBLE_ARRAY,
     'Boundary vertices (polygon) or control points (bspline) in the part frame (origin at '
     'the centre of mass), counter-clockwise, flat x0, y0, x1, y1, ... [m].',
     {'additional_constraints': 'an even number of finite values; a simple, '
                                'counter-clockwise boundary (at least 3 points for a '
                                'polygon, 4 for a bspline)'}),
    ('part.boundary.file', '', ParameterType.PARAMETER_STRING,
     'DXF or SVG drawing of the part (empty: part.boundary.kind and points). Its outer '
     'contour is the boundary (curves flattened within part.boundary.tolerance), the part '
     'frame its area centroid, and the inertia is derived from it (part.inertia is then '
     'not used); the mass is part.mass, or part.density times the area.',
     {'additional_constraints': 'an existing .dxf or .svg file (absolute, or relative to '
                                "the node's working directory)"}),
    ('part.boundary.layer', '', ParameterType.PARAMETER_STRING,
     'DXF layer, or SVG id of a path or group, of the part in part.boundary.file '
     '(empty: every curve of the drawing).', {}),
    ('part.boundary.units', '', ParameterType.PARAMETER_STRING,
     "Unit of part.boundary.file (m, cm, mm, um, in, ft, ...); empty: the file's own "
     '(DXF $INSUNITS, SVG root width).', {}),
    ('part.boundary.tolerance', 0.0, ParameterType.PARAMETER_DOUBLE,
     'Chord tolerance of the curves of part.boundary.file flattened into the polygon '
     '[m]; 0: 1e-4 of the outline size.', _range(0.0, 1e3)),
    ('part.density', 0.0, ParameterType.PARAMETER_DOUBLE,
     'Areal density of the part [kg/m^2] with part.boundary.file: mass = density x net '
     'area; 0: part.mass.', _range(0.0, 1e9)),
    ('part.boundary.max_segments', 1000, ParameterType.PARAMETER_INTEGER,
     'Largest accepted number of boundary segments (points of part.boundary.points): the '
     'checks of a boundary and the casting of the fixel rays grow with it.',
     _integers(3, 100000)),
    ('time_step', 1.0, ParameterType.PARAMETER_DOUBLE,
     'Time step h of the seating model [s], > 0.', _range(*TIME_STEP_RANGE)),
    ('default_fixel_friction', 0.1, ParameterType.PARAMETER_DOUBLE,
     'Coulomb friction used for a fixel whose friction is NaN [-].',
     _range(0.0, MAX_FRICTION)),
    ('pusher.friction', 0.0, ParameterType.PARAMETER_DOUBLE,
     'Coulomb friction between the pusher and the part [-].',
     _range(0.0, MAX_FRICTION)),
    ('pusher.tip.shape', '', ParameterType.PARAMETER_STRING,
     "The robot's tip in verified plans: 'round' (a disc of pusher.tip.radius), 'flat' (a "
     "plate of pusher.tip.width, its face normal to the push), or 'applied_force' (a "
     "force fixed to a point of the part, for comparison); '': round for held pushes, "
     'applied_force for strikes.',
     {'additional_constraints': "one of '', " + ', '.join(repr(t) for t in TIP_SHAPES)}),
    ('pusher.tip.radius', 0.0, ParameterType.PARAMETER_DOUBLE,
     'Radius of a round tip [m]; 0: 1 % of the part size.', _range(0.0, 1e3)),
    ('pusher.tip.width', 0.0, ParameterType.PARAMETER_DOUBLE,
     'Width of a flat tip across its line [m]; 0: 25 % of the part size.', _range(0.0, 1e3)),
    ('pusher.approach_speed', 0.0, ParameterType.PARAMETER_DOUBLE,
     'Speed limit of the tip along its line [m/s]; 0: a quarter of the part size per second.',
     _range(0.0, 1e6)),
    ('pusher.lateral_stiffness', 0.0, ParameterType.PARAMETER_DOUBLE,
     'Stiffness of the robot across the push line [N/m] (a compliant robot); 0: the line '
     'is held rigidly.', _range(0.0, 1e12)),
    ('push_region.resolution', 0.01, ParameterType.PARAMETER_DOUBLE,
     'Boundary pieces shorter than this arc length are not split further [m], at least '
     f'{MIN_RESOLUTION:g}.', _range(MIN_RESOLUTION, 1e6)),
    ('push_region.max_push_points', 10, ParameterType.PARAMETER_INTEGER,
     'How many ranked push points to report (a request with max_push_points 0 uses this).',
     _integers(1, 10000)),
    ('push_region.require_stability', False, ParameterType.PARAMETER_BOOL,
     'Classify the boundary against the conservative stable seating set instead of the '
     'seating set (a push held after contact must not unseat the part).', {}),
    ('push_region.check_certainty', False, ParameterType.PARAMETER_BOOL,
     'Check every ranked push against all solutions of the one-step LCP and rank certain '
     'pushes first (slower: see doc/benchmarks.md).', {}),
    ('push_region.time_budget', 1.0, ParameterType.PARAMETER_DOUBLE,
     'Planning time budget of one plan [s]: when it runs out, the push region is refined no '
     'further (undecided pieces are reported partial) and the pushes not checked by then '
     'stay unchecked; the answer says so in its message.', _range(1e-3, 3600.0)),
    ('fixture_frame', 'fixture', ParameterType.PARAMETER_STRING,
     'Frame of every vector; part_pose and fixels must carry this header.frame_id.',
     {'additional_constraints': 'non-empty'}),
    ('max_input_age', 1.0, ParameterType.PARAMETER_DOUBLE,
     'Largest accepted age of a part pose, node clock now() minus header.stamp (receipt '
     'time when the stamp is zero) [s]; older poses give STATUS_STALE_INPUT; 0 disables.',
     _range(0.0, 1e9)),
    # Execution and verification: the defaults of a PlanVerifiedPushes goal (~/plan_verified);
    # ~/plan and the topic-driven replanning never verify.
    ('execution.mode', 'hold', ParameterType.PARAMETER_STRING,
     "How the robot executes a push: 'hold' (press along the push direction with a constant "
     "force until the part is seated and at rest) or 'strike' (apply the impulse, let go).",
     {'additional_constraints': 'one of ' + ', '.join(repr(m) for m in EXECUTION_MODES)}),
    ('execution.seat_tolerance', 1e-3, ParameterType.PARAMETER_DOUBLE,
     'Gaps within this fraction of the part size count as seated [-].',
     _range(*SEAT_TOLERANCE_RANGE)),
    ('verify.rollouts', 32, ParameterType.PARAMETER_INTEGER,
     'Rollouts (time-resolved simulations under sampled pose and friction errors) per fully '
     'verified candidate push.', _integers(1, MAX_ROLLOUTS)),
    ('verify.pose_uncertainty', [0.003, 0.003, 0.003], ParameterType.PARAMETER_DOUBLE_ARRAY,
     'Error of the part pose sampled in the rollouts, +- uniform: dx [m], dy [m], '
     'dtheta [rad].', {'additional_constraints': '3 finite values >= 0 (dtheta at most 1)'}),
    ('verify.friction_uncertainty', 0.2, ParameterType.PARAMETER_DOUBLE,
     'Relative error of every fixel friction sampled in the rollouts, +- uniform [-].',
     _range(0.0, 1.0)),
    ('verify.pusher_friction_uncertainty', 0.0, ParameterType.PARAMETER_DOUBLE,
     'Relative error of the pusher friction sampled in the rollouts, +- uniform [-].',
     _range(0.0, 1.0)),
    ('verify.candidates', 10, ParameterType.PARAMETER_INTEGER,
     'Candidate pushes verified with all verify.rollouts (the others are screened with a few).',
     _integers(1, MAX_VERIFY_CANDIDATES)),
    ('verify.seed', 0, ParameterType.PARAMETER_INTEGER,
     'Seed of the sampled errors: equal seeds give equal verified plans.',
     _integers(0, MAX_SEED)),
    ('verify.threads', 1, ParameterType.PARAMETER_INTEGER,
     'Threads of the MuJoCo rollouts of a verified goal; 1 leaves the other core of a '
     'two-core machine to ~/plan and the topics (results do not depend on it).',
     _integers(1, MAX_THREADS)),
    ('verify.time_budget', 60.0, ParameterType.PARAMETER_DOUBLE,
     'Time budget of a verified plan (planning and verification) [s]: at the deadline the '
     'goal returns what it has verified, marked partial.', _range(1e-3, 3600.0)),
)
PARAMETER_NAMES = tuple(p[0] for p in PARAMETERS)
DEFAULTS = {p[0]: p[1] for p in PARAMETERS}


def read_params_file(path: Union[str, Path]) -> Dict[str, Any]:
    """
    Return the node's parameters in a ROS params file, flattened to dotted names.

    Reads the standard ``seating_planner: ros__parameters:`` layout
    (``config/seating_planner.yaml``); nested mappings become dotted names
    (``push_region.resolution``).  Only the file's values, no defaults.

    """
    data = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    flat: Dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                walk(f'{prefix}.{key}' if prefix else key, item)
        else:
            flat[prefix] = value

    walk('', data[NODE_NAME]['ros__parameters'])
    return flat


def outside_range(name: str, value: Any) -> Optional[str]:
    """
    Return why ``value`` lies outside the descriptor range of parameter ``name``, or None.

    rclpy's own check of a ``FloatingPointRange`` accepts values within a small
    tolerance beyond its bounds (``time_step`` = 1e6 + 0.001 passed, and every
    plan then refused it); the node applies the bounds exactly, with rclpy's wording.
    """
    for pname, _, _, _, extra in PARAMETERS:
        if pname != name:
            continue
        for bound in extra.get('floating_point_range', []) + extra.get('integer_range', []):
            if isinstance(value, (int, float)) and not isinstance(value, bool) and \
                    not bound.from_value <= value <= bound.to_value:
                return (f'Parameter {name} out of range. Min: {bound.from_value}, '
                        f'Max: {bound.to_value}, value: {value!r}')
    return None


def descriptor(name: str) -> ParameterDescriptor:
    """Return the ``ParameterDescriptor`` of parameter ``name``."""
    for pname, _, ptype, description, extra in PARAMETERS:
        if pname == name:
            return ParameterDescriptor(name=pname, type=ptype, description=description,
                                       read_only=False, **extra)
    raise KeyError(name)


@dataclass(frozen=True)
class NodeConfig:
    """The node's parameters, validated by the library's own types."""

    mass: float
    inertia: float
    boundary: Boundary
    time_step: float
    default_fixel_friction: float
    pusher: PusherConfig
    push_region: PushRegionConfig
    fixture_frame: str
    max_input_age: float
    execution: ExecutionConfig
    verify: VerifyConfig
    verify_time_budget: float

    @classmethod
    def from_values(cls, values: Dict[str, Any]) -> 'NodeConfig':
        """
        Validate parameter values (by name) and return the configuration.

        Raises
        ------
        InvalidInputError
            A value is invalid; ``field`` is the parameter name.

        """
        # The descriptor ranges are the plan's own (scenario.MASS_RANGE, TIME_STEP_RANGE,
        # MAX_FRICTION, ...), applied exactly: rclpy's check lets a value through within a
        # relative 1e-9 or so of a bound (time_step 1e6 + 0.001 was accepted, and every
        # plan then refused it).
        for name, value in values.items():
            reason = outside_range(name, value)
            if reason is not None:
                raise InvalidInputError(reason, field=name)
        max_segments = int(values['part.boundary.max_segments'])
        if values.get('part.boundary.file'):
            part = _drawn_part(values, max_segments)
            boundary = part.boundary
        else:
            if values.get('part.density', 0.0):
                raise InvalidInputError('needs part.boundary.file (a drawing of the part)',
                                        field='part.density')
            points = np.asarray(values['part.boundary.points'], dtype=float)
            if points.ndim != 1 or points.size % 2:
                raise InvalidInputError(
                    f'needs an even number of values (x0, y0, x1, y1, ...), got {points.size}',
                    field='part.boundary.points')
            if points.size // 2 > max_segments:
                raise InvalidInputError(
                    f'has {points.size // 2} points (segments), more than '
                    f'part.boundary.max_segments ({max_segments})',
                    field='part.boundary.points')
            check_magnitude(points[np.isfinite(points)], 'part.boundary.points')
            boundary = Boundary(kind=values['part.boundary.kind'],
                                points=points.reshape(-1, 2))
            part = Part(mass=values['part.mass'], inertia=values['part.inertia'],
                        boundary=boundary)
        time_step = as_scalar(values['time_step'], 'time_step', minimum=0.0, strict=True)
        default_friction = as_scalar(values['default_fixel_friction'], 'default_fixel_friction',
                                     minimum=0.0)
        pusher = _pusher(values)
        frame = values['fixture_frame']
        if not isinstance(frame, str) or not frame:
            raise InvalidInputError('must be a non-empty frame name', field='fixture_frame')
        return cls(
            mass=part.mass, inertia=part.inertia, boundary=boundary,
            time_step=time_step,
            default_fixel_friction=default_friction,
            pusher=pusher,
            push_region=PushRegionConfig(
                resolution=values['push_region.resolution'],
                max_push_points=values['push_region.max_push_points'],
                require_stability=values['push_region.require_stability'],
                check_certainty=values['push_region.check_certainty'],
                time_budget=values['push_region.time_budget']),
            fixture_frame=frame,
            max_input_age=as_scalar(values['max_input_age'], 'max_input_age', minimum=0.0),
            execution=ExecutionConfig(mode=values['execution.mode'],
                                      seat_tolerance=values['execution.seat_tolerance']),
            verify=VerifyConfig(rollouts=values['verify.rollouts'],
                                pose_uncertainty=tuple(values['verify.pose_uncertainty']),
                                friction_uncertainty=values['verify.friction_uncertainty'],
                                candidates=values['verify.candidates'],
                                seed=values['verify.seed'],
                                threads=values['verify.threads'],
                                pusher_friction_uncertainty=values[
                                    'verify.pusher_friction_uncertainty']),
            verify_time_budget=values['verify.time_budget'])

    def scenario(self, pose, fixels, max_push_points: int = 0,
                 verified: bool = False) -> Scenario:
        """
        Return the scenario of the part at ``pose`` (at rest) against ``fixels``.

        With ``verified`` the scenario carries the execution and verification
        settings and the time budget ``verify_time_budget``; otherwise
        verification is off (the fast plan of ``~/plan`` and the topics).
        """
        part = Part(mass=self.mass, inertia=self.inertia, velocity=(0.0, 0.0, 0.0), pose=pose,
                    boundary=self.boundary)
        check_fixels(part, fixels)
        problem = problem_from_fixels(part, fixels, self.time_step)
        region = self.push_region
        if max_push_points:
            region = replace(region, max_push_points=int(max_push_points))
        if not verified:
            return Scenario(problem=problem, pusher=self.pusher, push_region=region,
                            fixels=tuple(fixels), name=NODE_NAME)
        region = replace(region, time_budget=self.verify_time_budget)
        return Scenario(problem=problem, pusher=self.pusher, push_region=region,
                        fixels=tuple(fixels), name=NODE_NAME, execution=self.execution,
                        verify=replace(self.verify, time_budget=self.verify_time_budget))


def _drawn_part(values: Dict[str, Any], max_segments: int) -> Part:
    """Return the part of ``part.boundary.file``: its outline, mass and derived inertia."""
    outline = read_outline(values['part.boundary.file'],
                           layer=values.get('part.boundary.layer') or None,
                           units=values.get('part.boundary.units') or None,
                           tolerance=values.get('part.boundary.tolerance') or None)
    if outline.boundary.n_segments > max_segments:
        raise InvalidInputError(
            f'its outline has {outline.boundary.n_segments} segments, more than '
            f'part.boundary.max_segments ({max_segments}); give a coarser '
            'part.boundary.tolerance', field='part.boundary.file')
    density = float(values.get('part.density', 0.0))
    mass = density * outline.area if density > 0 else values['part.mass']
    mass = as_scalar(mass, 'part.density' if density > 0 else 'part.mass', minimum=0.0,
                     strict=True)
    return Part(mass=mass, inertia=outline.inertia(mass), boundary=outline.boundary)


def _pusher(values: Dict[str, Any]) -> PusherConfig:
    """Return the pusher of the parameters (a zero size, speed or stiffness: the default)."""
    shape = values['pusher.tip.shape']
    if not isinstance(shape, str):
        raise InvalidInputError(f'must be a string, got {shape!r}', field='pusher.tip.shape')
    tip = None
    if shape.strip():
        shape = shape.strip()
        radius = values['pusher.tip.radius'] or None
        width = values['pusher.tip.width'] or None
        tip = TipConfig(shape=shape, radius=radius if shape == 'round' else None,
                        width=width if shape == 'flat' else None)
    return PusherConfig(friction=values['pusher.friction'], tip=tip,
                        approach_speed=values['pusher.approach_speed'] or None,
                        lateral_stiffness=values['pusher.lateral_stiffness'] or None)


#: Goal fields of PlanVerifiedPushes that override a parameter when set (non-zero, non-empty).
GOAL_PARAMETERS = (
    ('max_push_points', 'push_region.max_push_points'),
    ('time_budget', 'verify.time_budget'),
    ('execution_mode', 'execution.mode'),
    ('seat_tolerance', 'execution.seat_tolerance'),
    ('rollouts', 'verify.rollouts'),
    ('pose_uncertainty', 'verify.pose_uncertainty'),
    ('friction_uncertainty', 'verify.friction_uncertainty'),
    ('candidates', 'verify.candidates'),
    ('seed', 'verify.seed'),
    ('tip_shape', 'pusher.tip.shape'),
    ('tip_radius', 'pusher.tip.radius'),
    ('tip_width', 'pusher.tip.width'),
    ('pusher_friction_uncertainty', 'verify.pusher_friction_uncertainty'),
)


def goal_config(values: Dict[str, Any], goal) -> NodeConfig:
    """
    Return the configuration of a PlanVerifiedPushes goal: ``values`` overridden by the goal.

    A goal field that is zero, empty ('') or an empty array leaves its parameter
    (:data:`GOAL_PARAMETERS`) in force; any other value replaces it and is checked
    exactly like the parameter (its range, then the library's own check).

    Raises
    ------
    InvalidInputError
        A goal value is invalid; ``field`` is the goal's field name.

    """
    values = dict(values)
    given = {}
    for goal_field, name in GOAL_PARAMETERS:
        raw = getattr(goal, goal_field)
        if isinstance(raw, str):
            value = raw.strip()
            if not value:
                continue
        elif isinstance(raw, (int, float)):
            if raw == 0:
                continue
            value = raw
        else:  # a float64[] field: empty means the parameter
            items = [float(v) for v in raw]
            if not items:
                continue
            size = 3 if goal_field == 'pose_uncertainty' else 1
            if len(items) != size:
                raise InvalidInputError(
                    f'expected {size} value{"s" if size > 1 else ""} (or none for the '
                    f'parameter {name}), got {len(items)}', field=goal_field)
            value = items[0] if size == 1 else items
        given[name] = goal_field
        values[name] = value
    try:
        return NodeConfig.from_values(values)
    except InvalidInputError as exc:
        for name, goal_field in given.items():
            if exc.field == name or (exc.field or '').startswith(name + '['):
                raise InvalidInputError(
                    exc.message.replace(f'Parameter {name} ', ''),
                    field=goal_field + exc.field[len(name):]) from None
        raise
