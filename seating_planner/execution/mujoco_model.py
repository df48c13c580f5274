r"""
A planar MuJoCo model of a part among its fixels, for time-resolved verification.

The recipe of ``../shared/notes/held-pushes.md`` (see ``doc/verification.md``):
one body with joints slide x, slide y, hinge z at the centre of mass and the
exact mass matrix diag(m, m, I); the part as a shell of thin boxes, one along
each edge of its polygon (or of a dense polygon through a B-spline), each
inside the part with its outer face on the edge; each fixel a small
fixed sphere whose surface passes through the fixel point, carrying the
fixel's friction; elliptic cones, 1 ms Euler steps, stiff contacts.
This module imports :mod:`mujoco` only inside :func:`build_mujoco_model`.
"""

from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from seating_planner.dynamics.model import Fixel
# The fixel radius is shared with the tip sweep (seating_planner.execution.tip).
from seating_planner.execution.tip import FIXEL_RADIUS_RTOL, PLATE_THICKNESS_RTOL
#: Samples per segment of the dense polygon through a B-spline boundary.
BSPLINE_SAMPLES = 32
#: Extent of the boxes along z, times the part size (the model is planar).
THICKNESS_RTOL = 0.5
#: Width of the boxes into the part, times the part size (capped at a quarter of the
#: shortest edge): far beyond the penetration of the stiff contacts, so that a fixel
#: cannot enter the hollow shell.
SHELL_RTOL = 0.02
#: Simulation time step [s].
TIMESTEP = 1e-3
#: Contact parameters (stiff contacts: penetration of a few micrometres at rest).
SOLREF = '0.002 1'
SOLIMP = '0.99 0.99 0.001 0.5 2'


#: Mass of the tip body, times the part's mass.
TIP_MASS_RATIO = 0.2


@dataclass(frozen=True)
class TipBody:
    """
    The robot's tip in the model: what a push sets on a copy of the model.

    Attributes
    ----------
    body, geom : int
        Body and geom ids.  The body's frame is the line's: x along the push, y across.
    dof : int
        The slide along the line (the force acts here; its damping bounds the speed).
    lateral_dof : int or None
        The slide across the line (a spring; None: the line is held rigidly).

    """

    body: int
    geom: int
    dof: int
    lateral_dof: Optional[int]


@dataclass(frozen=True)
class PartModel:
    """
    A compiled MuJoCo model of one part and its fixels.

    Attributes
    ----------
    model : mujoco.MjModel
        Joints ``x``, ``y``, ``theta`` (qpos = the pose relative to the part's
        pose at build time is *not* used: qpos is the pose itself), then the tip's.
    fixel_geoms : tuple of int
        Geom id of each fixel sphere, in fixel order.
    outline : numpy.ndarray
        ``(n, 2)`` the polygon modelled, part frame.
    tip : TipBody or None
        The tip, when the model has one.

    """

    model: object
    fixel_geoms: Tuple[int, ...]
    outline: np.ndarray
    tip: Optional[TipBody] = None


def outline(boundary) -> np.ndarray:
    """Return the polygon modelled: the vertices, or a dense polygon through a B-spline."""
    if boundary.kind == 'polygon':
        return np.asarray(boundary.points, dtype=float)
    return boundary.polyline(BSPLINE_SAMPLES)[:-1]


def _fmt(values: Sequence[float]) -> str:
    return ' '.join(f'{float(v):.17g}' for v in values)


def tip_xml(shape: str, size: float, part_size: float, mass: float,
            lateral_stiffness: Optional[float]) -> str:
    """
    Return the MJCF of the tip body: a sphere (round) or a thin box (flat) on a slide.

    The body's frame is the push line's (x along the push): a push sets its
    position and yaw on a copy of the model.  The round tip's centre and the
    plate's front face are at the frame's origin.  The tip collides with the part
    and with the fixels; its friction (priority 2) is the one used against both.
    """
    half_z = 0.5 * THICKNESS_RTOL * part_size
    if shape == 'round':
        geom = f'<geom name="tip" type="sphere" size="{size:.17g}"'
    else:
        half = 0.5 * PLATE_THICKNESS_RTOL * part_size
        geom = (f'<geom name="tip" type="box" size="{half:.17g} {0.5 * size:.17g} '
                f'{half_z:.17g}" pos="{-half:.17g} 0 0"')
    lateral = '' if lateral_stiffness is None else (
        f'<joint name="tip_lateral" type="slide" axis="0 1 0" '
        f'stiffness="{float(lateral_stiffness):.17g}" damping="0" armature="0"/>')
    tip_mass = TIP_MASS_RATIO * float(mass)
    inertia = tip_mass * (0.1 * part_size) ** 2
    return f"""<body name="tip">
      <joint name="tip" type="slide" axis="1 0 0" damping="0" armature="0"/>
      {lateral}
      <inertial pos="0 0 0" mass="{tip_mass:.17g}"
                diaginertia="{inertia:.17g} {inertia:.17g} {inertia:.17g}"/>
      {geom} friction="0 0 0" priority="2" contype="1" conaffinity="1"/>
    </body>"""


def mjcf(boundary, mass: float, inertia: float, fixels: Sequence[Fixel], tip: str = ''
         ) -> Tuple[str, np.ndarray]:
    r"""
    Return the MJCF text of the model and the polygon modelled (part frame).

    Edge :math:`(a, b)` of the outline, with unit tangent :math:`\hat t`, inward
    normal :math:`\hat n` and length L, becomes a box of half sizes
    :math:`(L/2, w/2, h/2)` centred at :math:`(a + b)/2 + (w/2)\hat n`, turned
    by :math:`\mathrm{atan2}(\hat t_y, \hat t_x)`: its outer face is the edge
    and it lies inside the part (at a convex vertex inside both neighbouring
    half-planes, at a reflex vertex inside its own), so the union of the boxes
    has the outline as its outer surface.

    Parameters
    ----------
    boundary : seating_planner.geometry.Boundary
        Part frame (origin at the centre of mass).
    mass, inertia : float
        [kg], [kg m^2] about the centre of mass.
    fixels : sequence of Fixel
        Fixture frame.
    tip : str
        The tip body's MJCF (:func:`tip_xml`), or ``''`` for none.

    Returns
    -------
    (str, numpy.ndarray)

    """
    size = float(boundary.scale)
    poly = outline(boundary)
    nxt = np.roll(poly, -1, axis=0)
    edges = nxt - poly
    lengths = np.linalg.norm(edges, axis=1)
    tangents = edges / lengths[:, None]
    normals = np.stack([-tangents[:, 1], tangents[:, 0]], axis=1)
    width = min(SHELL_RTOL * size, 0.25 * float(lengths.min()) if boundary.kind == 'polygon'
                else SHELL_RTOL * size)
    half_z = 0.5 * THICKNESS_RTOL * size
    radius = FIXEL_RADIUS_RTOL * size
    geoms = []
    for a, b, n, t, length in zip(poly, nxt, normals, tangents, lengths):
        centre = 0.5 * (a + b) + 0.5 * width * n
        angle = float(np.arctan2(t[1], t[0]))
        geoms.append(f'<geom type="box" size="{0.5 * length:.17g} {0.5 * width:.17g} '
                     f'{half_z:.17g}" pos="{_fmt(centre)} 0" euler="0 0 {angle:.17g}" '
                     f'friction="0 0 0" contype="1" conaffinity="0"/>')
    fixel_xml = []
    for k, fixel in enumerate(fixels):
        centre = np.asarray(fixel.position) - radius * np.asarray(fixel.normal)
        fixel_xml.append(
            f'<geom name="fixel{k}" type="sphere" size="{radius:.17g}" '
            f'pos="{_fmt(centre)} 0" friction="{float(fixel.friction):.17g} 0 0" '
            f'priority="1" contype="0" conaffinity="1"/>')
    xml = f"""<mujoco model="seating_part">
  <compiler angle="radian" boundmass="0" boundinertia="0"/>
  <option timestep="{TIMESTEP:g}" gravity="0 0 0" integrator="Euler" cone="elliptic"
          tolerance="1e-10" iterations="100"/>
  <default><geom condim="3" solref="{SOLREF}" solimp="{SOLIMP}" margin="0"/></default>
  <worldbody>
    {''.join(fixel_xml)}
    <body name="part">
      <joint name="x" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <joint name="y" type="slide" axis="0 1 0" damping="0" armature="0"/>
      <joint name="theta" type="hinge" axis="0 0 1" damping="0" armature="0"/>
      <inertial pos="0 0 0" mass="{float(mass):.17g}"
                diaginertia="{0.5 * inertia:.17g} {0.5 * inertia:.17g} {float(inertia):.17g}"/>
      {''.join(geoms)}
    </body>
    {tip}
  </worldbody>
</mujoco>"""
    return xml, poly


def build_mujoco_model(boundary, mass: float, inertia: float,
                       fixels: Sequence[Fixel], tip: Optional[Tuple[str, float]] = None,
                       lateral_stiffness: Optional[float] = None) -> PartModel:
    """
    Compile the planar model of :func:`mjcf` (imports :mod:`mujoco`).

    Parameters
    ----------
    boundary, mass, inertia, fixels
        As for :func:`mjcf`.
    tip : (str, float) or None
        ``(shape, radius or width)`` of a tip body (:func:`tip_xml`); None: no tip.
    lateral_stiffness : float or None
        [N/m] of the tip across its line (None: rigid).

    Returns
    -------
    PartModel

    """
    import mujoco
    body = '' if tip is None else tip_xml(tip[0], tip[1], float(boundary.scale), mass,
                                          lateral_stiffness)
    xml, poly = mjcf(boundary, mass, inertia, fixels, body)
    model = mujoco.MjModel.from_xml_string(xml)
    geoms = tuple(int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f'fixel{k}'))
                  for k in range(len(fixels)))
    tip_body = None
    if tip is not None:
        def find(kind, name):
            return int(mujoco.mj_name2id(model, kind, name))
        lateral = find(mujoco.mjtObj.mjOBJ_JOINT, 'tip_lateral')
        tip_body = TipBody(
            body=find(mujoco.mjtObj.mjOBJ_BODY, 'tip'), geom=find(mujoco.mjtObj.mjOBJ_GEOM, 'tip'),
            dof=int(model.jnt_dofadr[find(mujoco.mjtObj.mjOBJ_JOINT, 'tip')]),
            lateral_dof=None if lateral < 0 else int(model.jnt_dofadr[lateral]))
    return PartModel(model=model, fixel_geoms=geoms, outline=poly, tip=tip_body)


def outline_gaps(poly: np.ndarray, pose: Sequence[float], positions: np.ndarray,
                 normals: np.ndarray) -> np.ndarray:
    r"""
    Return the fixels' gaps to the modelled outline placed at ``pose``.

    The gap of fixel i is the smallest :math:`s \ge 0` with
    :math:`o_i + s \hat n_i` on the outline, or, when :math:`o_i` is inside
    it (odd crossing number), minus the smallest :math:`s \ge 0` with
    :math:`o_i - s \hat n_i` on it (the penetration).  NaN when the ray
    misses.  The outline is the polygon the physics sees, so the gaps are
    those of the simulated contacts (a B-spline's chord error included).

    Parameters
    ----------
    poly : numpy.ndarray
        ``(e, 2)`` closed outline, part frame.
    pose : sequence of float
        ``(x, y, theta)``.
    positions, normals : numpy.ndarray
        ``(k, 2)`` fixels, fixture frame.

    Returns
    -------
    numpy.ndarray
        ``(k,)`` [m].

    """
    c, s = float(np.cos(pose[2])), float(np.sin(pose[2]))
    rot = np.array([[c, -s], [s, c]])
    origin = (positions - np.asarray(pose[:2], dtype=float)) @ rot
    direction = normals @ rot
    a = poly[None, :, :]
    e = (np.roll(poly, -1, axis=0) - poly)[None, :, :]
    w = a - origin[:, None, :]
    inside = _crossings(poly, origin) % 2 == 1
    sign = np.where(inside, -1.0, 1.0)
    d = direction[:, None, :] * sign[:, None, None]
    den = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
    with np.errstate(divide='ignore', invalid='ignore'):
        dist = (w[..., 0] * e[..., 1] - w[..., 1] * e[..., 0]) / den
        u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / den
    ok = (den != 0.0) & (u >= 0.0) & (u <= 1.0) & (dist >= 0.0)
    best = np.where(ok, dist, np.inf).min(axis=1)
    best[~np.isfinite(best)] = np.nan
    return sign * best


def _crossings(poly: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Crossings of the ray from each point along +x with the closed polygon, ``(k,)``."""
    a, b = poly[None, :, :], np.roll(poly, -1, axis=0)[None, :, :]
    y = points[:, None, 1]
    straddle = (a[..., 1] > y) != (b[..., 1] > y)
    with np.errstate(divide='ignore', invalid='ignore'):
        x = a[..., 0] + (y - a[..., 1]) * (b[..., 0] - a[..., 0]) / (b[..., 1] - a[..., 1])
    return np.sum(straddle & (x > points[:, None, 0]), axis=1)
