"""
The ``design:`` section of a design file, validated once; every error names its field.

.. code-block:: yaml

    design:
      fixels: 3                 # fixels per fixture (3: one per degree of freedom, as the
                                # planner's body part needs)
      friction: 0.15            # Coulomb friction of every pin (default 0.1)
      plate:                    # a modular plate: holes on a square lattice ...
        pitch: 0.25             # [m] hole spacing
        pin_radius: 0.05        # [m]
        extent: [[-1.05, -0.8], [1.55, 1.3]]   # holes at xmin + i pitch, ymin + j pitch
        tolerance: 0.025        # [m] see sites.py (default pitch / 10)
      # sites: {pin_radius: 0.05, tolerance: 0.001, points: [[x, y], ...]}   # ... or a list
      screen: 4                 # fixtures screened in MuJoCo, best one-step score first
                                # (0: stop after the one-step model, no MuJoCo)
      screen_rollouts: 8        # rollouts per push in the screen
      verify_top: 2             # fixtures verified in full (verify: of the file)
      max_fixtures: 20000       # refuse a search with more fixel sets than this
"""

from dataclasses import dataclass
import math
from typing import Any, Mapping, Optional, Tuple

import numpy as np
from seating_planner import ScenarioError

DESIGN_KEYS = {'fixels', 'friction', 'plate', 'sites', 'screen', 'screen_rollouts',
               'verify_top', 'max_fixtures'}
PLATE_KEYS = {'pitch', 'pin_radius', 'extent', 'tolerance'}
SITES_KEYS = {'pin_radius', 'tolerance', 'points'}

#: A plate with more holes than this is refused (design.plate.pitch).
MAX_HOLES = 1_000_000

#: Default tangency tolerance of a plate, times its pitch.
PLATE_TOLERANCE = 0.1
#: Default tangency tolerance of a list of sites, times the part size.
SITES_TOLERANCE = 1e-3


@dataclass(frozen=True)
class DesignSpec:
    """
    Where fixels may go and how hard to search.

    Attributes
    ----------
    n_fixels : int
        Fixels per fixture.
    friction : float
        Friction of every pin.
    holes : numpy.ndarray
        ``(n, 2)`` candidate pin centres, fixture frame (= the part frame at the goal).
    pin_radius, tolerance : float
        A pin touches when its centre is within ``[pin_radius, pin_radius + tolerance]``
        of the outline (:mod:`seating_planner.design.sites`).
    source : str
        ``'plate'`` or ``'sites'``.
    pitch : float or None
        The plate's pitch (None for sites).
    extent : tuple or None
        ``((xmin, ymin), (xmax, ymax))`` of the plate (None for sites).
    screen, screen_rollouts, verify_top, max_fixtures : int
        Search effort (module docstring).

    """

    n_fixels: int
    friction: float
    holes: np.ndarray
    pin_radius: float
    tolerance: float
    source: str
    pitch: Optional[float] = None
    extent: Optional[Tuple[Tuple[float, float], Tuple[float, float]]] = None
    screen: int = 4
    screen_rollouts: int = 8
    verify_top: int = 2
    max_fixtures: int = 20000

    def to_dict(self) -> dict:
        """Return the section as given, with the defaults filled in."""
        doc = {'fixels': self.n_fixels, 'friction': self.friction, 'screen': self.screen,
               'screen_rollouts': self.screen_rollouts, 'verify_top': self.verify_top,
               'max_fixtures': self.max_fixtures}
        if self.source == 'plate':
            doc['plate'] = {'pitch': self.pitch, 'pin_radius': self.pin_radius,
                            'extent': [list(self.extent[0]), list(self.extent[1])],
                            'tolerance': self.tolerance}
        else:
            doc['sites'] = {'pin_radius': self.pin_radius, 'tolerance': self.tolerance,
                            'points': self.holes.tolist()}
        return doc


def _keys(data: Any, allowed: set, where: str) -> Mapping:
    if not isinstance(data, Mapping):
        raise ScenarioError(f'expected a mapping, got {data!r}', field=where)
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ScenarioError(f'unknown key {unknown[0]!r} (allowed: '
                            f'{", ".join(sorted(allowed))})', field=f'{where}.{unknown[0]}')
    return data


def _number(value: Any, where: str, minimum: float = -math.inf, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ScenarioError(f'expected a number, got {value!r}', field=where)
    value = float(value)
    if not math.isfinite(value) or value < minimum or (strict and value == minimum):
        bound = f'> {minimum:g}' if strict else f'>= {minimum:g}'
        raise ScenarioError(f'must be a finite number {bound}, got {value!r}', field=where)
    return value


def _count(value: Any, where: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or \
            not low <= int(value) <= high:
        raise ScenarioError(f'must be an integer from {low} to {high}, got {value!r}',
                            field=where)
    return int(value)


def _point(value: Any, where: str) -> Tuple[float, float]:
    if isinstance(value, (str, bytes, Mapping)) or np.ndim(value) != 1 or np.size(value) != 2:
        raise ScenarioError(f'expected [x, y], got {value!r}', field=where)
    return (_number(value[0], f'{where}[0]'), _number(value[1], f'{where}[1]'))


def _plate(data: Any, size: float) -> dict:
    data = _keys(data, PLATE_KEYS, 'design.plate')
    for key in ('pitch', 'pin_radius', 'extent'):
        if key not in data:
            raise ScenarioError('missing', field=f'design.plate.{key}')
    pitch = _number(data['pitch'], 'design.plate.pitch', 0.0, strict=True)
    radius = _number(data['pin_radius'], 'design.plate.pin_radius', 0.0)
    if 2.0 * radius >= pitch:
        raise ScenarioError(f'pins of radius {radius:g} do not fit a pitch of {pitch:g} '
                            f'(need 2 pin_radius < pitch)', field='design.plate.pin_radius')
    extent = data['extent']
    if not isinstance(extent, (list, tuple)) or len(extent) != 2:
        raise ScenarioError(f'expected [[xmin, ymin], [xmax, ymax]], got {extent!r}',
                            field='design.plate.extent')
    low = _point(extent[0], 'design.plate.extent[0]')
    high = _point(extent[1], 'design.plate.extent[1]')
    if not (low[0] < high[0] and low[1] < high[1]):
        raise ScenarioError(f'needs xmin < xmax and ymin < ymax, got {extent!r}',
                            field='design.plate.extent')
    counts = [math.floor((high[i] - low[i]) / pitch + 1e-9) + 1 for i in range(2)]
    if counts[0] * counts[1] > MAX_HOLES:
        raise ScenarioError(f'{counts[0]} x {counts[1]} holes: more than {MAX_HOLES}; use a '
                            f'coarser pitch or a smaller extent', field='design.plate.pitch')
    xs = low[0] + pitch * np.arange(counts[0])
    ys = low[1] + pitch * np.arange(counts[1])
    holes = np.stack(np.meshgrid(xs, ys, indexing='xy'), axis=-1).reshape(-1, 2)
    tol = data.get('tolerance', PLATE_TOLERANCE * pitch)
    tol = _number(tol, 'design.plate.tolerance', 0.0)
    return dict(holes=holes, pin_radius=radius, tolerance=tol, source='plate', pitch=pitch,
                extent=(low, high))


def _sites(data: Any, size: float) -> dict:
    if isinstance(data, list):
        data = {'points': data}
    data = _keys(data, SITES_KEYS, 'design.sites')
    if 'points' not in data:
        raise ScenarioError('missing', field='design.sites.points')
    points = data['points']
    if not isinstance(points, list) or not points:
        raise ScenarioError(f'expected a non-empty list of [x, y], got {points!r}',
                            field='design.sites.points')
    holes = np.array([_point(p, f'design.sites.points[{i}]') for i, p in enumerate(points)])
    radius = _number(data.get('pin_radius', 0.0), 'design.sites.pin_radius', 0.0)
    tol = _number(data.get('tolerance', SITES_TOLERANCE * size), 'design.sites.tolerance', 0.0)
    return dict(holes=holes, pin_radius=radius, tolerance=tol, source='sites')


def parse_design(data: Any, size: float) -> DesignSpec:
    """
    Validate the ``design:`` section.

    Parameters
    ----------
    data : mapping
        The section.
    size : float
        The part size (its boundary's scale), for the default tolerance of sites.

    Returns
    -------
    DesignSpec

    Raises
    ------
    ScenarioError
        One error naming the field at fault (``design.plate.pitch``, ...).

    """
    if data is None:
        raise ScenarioError('a design file needs a design: section', field='design')
    data = _keys(data, DESIGN_KEYS, 'design')
    if ('plate' in data) == ('sites' in data):
        raise ScenarioError('give exactly one of plate or sites', field='design.plate')
    where = _plate(data['plate'], size) if 'plate' in data else _sites(data['sites'], size)
    friction = _number(data.get('friction', 0.1), 'design.friction', 0.0)
    return DesignSpec(
        n_fixels=_count(data.get('fixels', 3), 'design.fixels', 3, 3),
        friction=friction,
        screen=_count(data.get('screen', 4), 'design.screen', 0, 1000),
        screen_rollouts=_count(data.get('screen_rollouts', 8), 'design.screen_rollouts', 1,
                               10000),
        verify_top=_count(data.get('verify_top', 2), 'design.verify_top', 1, 1000),
        max_fixtures=_count(data.get('max_fixtures', 20000), 'design.max_fixtures', 1,
                            10_000_000),
        **where)
