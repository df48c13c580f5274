"""
Pictures of a plan (matplotlib, Agg backend; imported only when a picture is asked for).

Three panels: the part at its current pose with the fixels, their gaps, the
boundary coloured by push-region status and the ranked pushes as numbered
arrows; the seating set as a truncated 3-D cone in impulse space; and the
pushes' wrench directions against the cone of the seating set, on the unit
sphere of impulse directions (longitude = force direction, latitude = the
moment's share).
"""

from pathlib import Path
from typing import Optional, Union

import numpy as np
from seating_planner.geometry import to_fixture
from seating_planner.planner import PlanResult

STATUS_COLOURS = {'in': '#2ca02c', 'out': '#d62728', 'partial': '#ff7f0e'}

#: Pushes numbered in the pictures (the others are drawn without a number).
LABELLED_PUSHES = 5


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _draw_part(ax, result: PlanResult) -> None:
    scenario = result.scenario
    part = scenario.problem.part
    boundary = part.boundary
    pose = np.asarray(part.pose, dtype=float)
    if boundary is not None:
        goal = boundary.polyline(48)
        ax.plot(*np.vstack([goal, goal[:1]]).T, color='0.75', ls='--', lw=1,
                label='goal pose')
        region = result.push_region
        if region is None:
            now = to_fixture(pose, boundary.polyline(48))
            ax.plot(*np.vstack([now, now[:1]]).T, color='k', lw=1.5, label='part')
        else:
            for piece in region.pieces:
                taus = np.linspace(piece.tau0, piece.tau1, 16)
                pts = to_fixture(pose, boundary.evaluate(piece.segment, taus))
                ax.plot(*pts.T, color=STATUS_COLOURS[piece.status], lw=3,
                        solid_capstyle='butt')
            for status, colour in STATUS_COLOURS.items():
                ax.plot([], [], color=colour, lw=3, label=f'push region: {status}')
    com = pose[:2]
    ax.plot(*com, 'k+', ms=10, label='centre of mass')
    size = 0.15
    if boundary is not None:
        size = 0.08 * float(np.ptp(boundary.points, axis=0).max())
    # Labels stand outside the part, along each fixel's and push's normal; their places
    # enter the data limits so that no label is cut off or runs into the title.
    placed = []
    for i, contact in enumerate(scenario.problem.contacts):
        point = com + contact.point
        fixel = point - contact.gap * contact.normal
        ax.plot(*fixel, 'b^', ms=9)
        ax.annotate('', xy=fixel + size * contact.normal, xytext=fixel,
                    arrowprops={'arrowstyle': '->', 'color': 'b'})
        label = fixel - 1.1 * size * contact.normal
        ax.text(*label, f'F{i + 1}  \u03a8={contact.gap:.2g}', color='b', fontsize=9,
                ha='center', va='center',
                bbox={'boxstyle': 'round,pad=0.15', 'fc': 'white', 'ec': 'none', 'alpha': 0.8})
        placed.append(label)
    _draw_tip_lines(ax, result, placed)
    for k, push in enumerate(result.push_points):
        # Alternate two arrow lengths so that neighbouring numbers do not overlap.
        length = (1.5 if k % 2 == 0 else 2.4) * size
        start = np.asarray(push.position) - length * np.asarray(push.direction)
        ax.annotate('', xy=push.position, xytext=start,
                    arrowprops={'arrowstyle': '-|>', 'color': 'purple', 'lw': 1.3})
        tag = start - 0.35 * size * np.asarray(push.direction)
        if k < LABELLED_PUSHES:
            ax.text(*tag, str(k + 1), color='purple', fontsize=9, ha='center', va='center')
        placed.extend([start, tag])
    if placed:
        ax.update_datalim(np.asarray(placed))
        ax.autoscale_view()
    ax.margins(0.08)
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x [m] (fixture frame)')
    ax.set_ylabel('y [m]')
    ax.set_title(f'{scenario.name}: push region, ranked pushes (best {LABELLED_PUSHES} '
                 'numbered) and fixels')
    ax.legend(fontsize=9, loc='center left', bbox_to_anchor=(1.01, 0.5), frameon=False)


def _draw_cone(ax, result: PlanResult) -> None:
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    s = result.seating.seating_set
    apex = s.apex
    gens = s.generators / np.linalg.norm(s.generators, axis=1)[:, None]
    # The view spans the apex, the least-effort impulse and the numbered pushes (the
    # others can lie far out along the cone and would shrink the interesting part).
    impulses = [result.min_effort.impulse] + [
        p.impulse for p in result.push_points[:LABELLED_PUSHES]]
    reach = max(float(np.linalg.norm(np.asarray(p) - apex)) for p in impulses)
    tips = apex + 1.15 * max(reach, 1e-3) * gens
    if len(tips) > 2:
        # Order the tips around the cone axis so that the faces go round it.
        axis = gens.mean(axis=0)
        axis /= np.linalg.norm(axis)
        ref = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
        ref /= np.linalg.norm(ref)
        other = np.cross(axis, ref)
        tips = tips[np.argsort(np.arctan2(gens @ other, gens @ ref))]
    faces = [[apex, tips[i], tips[(i + 1) % len(tips)]] for i in range(len(tips))]
    ax.add_collection3d(Poly3DCollection(faces, facecolor='#9ecae1', edgecolor='tab:blue',
                                         alpha=0.35, lw=1))
    ax.scatter(*apex, color='k', s=20, label='apex p\u2080')
    ax.scatter(*result.min_effort.impulse, color='tab:red', s=40, label='least-effort impulse',
               depthshade=False)
    for k, push in enumerate(result.push_points[:LABELLED_PUSHES]):
        ax.scatter(*push.impulse, color='purple', s=14, depthshade=False)
        ax.text(*push.impulse, f' {k + 1}', color='purple', fontsize=9)
    points = np.vstack([apex[None, :], tips, np.asarray(impulses)])
    low, high = points.min(axis=0), points.max(axis=0)
    pad = 0.05 * (high - low).max()
    ax.set_xlim(low[0] - pad, high[0] + pad)
    ax.set_ylim(low[1] - pad, high[1] + pad)
    ax.set_zlim(low[2] - pad, high[2] + pad)
    for axis_ in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis_.set_major_locator(MaxNLocator(4))
    ax.tick_params(labelsize=8)
    ax.view_init(elev=22, azim=-50)
    ax.set_xlabel('p_x [N s]')
    ax.set_ylabel('p_y [N s]')
    ax.set_zlabel('p_\u03b8 [N m s]')
    ax.set_box_aspect(None, zoom=0.85)
    ax.set_title(f'seating set S = p\u2080 + cone(g), best {LABELLED_PUSHES} pushes')
    ax.legend(fontsize=9, loc='upper left')


def _draw_cone_2d(ax, result: PlanResult) -> None:
    s = result.seating.seating_set
    apex = s.apex
    gens = s.generators / np.linalg.norm(s.generators, axis=1)[:, None]
    length = 1.0 + float(np.linalg.norm(apex))
    ax.fill(*np.vstack([apex, apex + length * gens[0], apex + length * gens[-1]]).T,
            color='#c6dbef', label='seating set')
    for g in gens:
        ax.plot(*np.vstack([apex, apex + length * g]).T, color='tab:blue')
    ax.plot(*result.min_effort.impulse, 'o', color='tab:red', label='least-effort impulse')
    ax.set_aspect('equal')
    ax.set_xlabel('p_x [N s]')
    ax.set_ylabel('p_y [N s]')
    ax.set_title('seating set: apex + cone(generators) (eq 26)')
    ax.legend(fontsize=6)


def _sphere(v: np.ndarray) -> np.ndarray:
    v = np.atleast_2d(v)
    v = v / np.linalg.norm(v, axis=1)[:, None]
    return np.column_stack([np.degrees(np.arctan2(v[:, 1], v[:, 0])),
                            np.degrees(np.arcsin(np.clip(v[:, 2], -1.0, 1.0)))])


def _draw_directions(ax, result: PlanResult) -> None:
    s = result.seating.seating_set
    lon = np.linspace(-np.pi, np.pi, 181)
    lat = np.linspace(-np.pi / 2, np.pi / 2, 91)
    lon_g, lat_g = np.meshgrid(lon, lat)
    dirs = np.stack([np.cos(lat_g) * np.cos(lon_g), np.cos(lat_g) * np.sin(lon_g),
                     np.sin(lat_g)], axis=-1)
    t_min, t_max = s.ray_intervals(dirs)
    hits = (t_min <= t_max).astype(float)
    ax.contourf(np.degrees(lon_g), np.degrees(lat_g), hits, levels=[0.5, 1.5],
                colors=['#c6dbef'])
    ax.plot([], [], color='#c6dbef', lw=6, label='directions whose ray meets S')
    for k, push in enumerate(result.push_points):
        d = np.asarray(push.direction, dtype=float)
        r = np.asarray(push.position, dtype=float) - np.asarray(
            result.scenario.problem.part.pose, dtype=float)[:2]
        wrench = np.array([d[0], d[1], r[0] * d[1] - r[1] * d[0]])
        lon_lat = _sphere(wrench)[0]
        ax.plot(*lon_lat, 'o', color='purple', ms=5)
        if k < LABELLED_PUSHES:
            ax.text(*lon_lat, f' {k + 1}', color='purple', fontsize=9)
    ax.set_xlim(-180, 180)
    ax.set_ylim(-90, 90)
    ax.set_xlabel('force direction [deg]')
    ax.set_ylabel('moment share asin(X/|w|) [deg]')
    ax.set_title('push wrench directions against the cone of S')
    ax.legend(fontsize=9, loc='lower left')


def plot_plan(result: PlanResult, path: Union[str, Path]) -> Path:
    """
    Write a picture of ``result`` to ``path`` (PNG).

    Parameters
    ----------
    result : PlanResult
        A plan from :class:`seating_planner.planner.Planner`.
    path : str or pathlib.Path
        Output file; its folder is created when missing.

    Returns
    -------
    pathlib.Path
        The file written.

    """
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    planar = result.seating.seating_set.dim == 3
    # Two rows for a body: the part on top, the two impulse-space views below, so
    # that each panel stays legible at the width of a README (about 900 px).
    fig = plt.figure(figsize=(11, 10) if planar else (11, 5))
    try:
        if planar:
            _draw_part(fig.add_subplot(2, 1, 1), result)
            _draw_cone(fig.add_subplot(2, 2, 3, projection='3d'), result)
            _draw_directions(fig.add_subplot(2, 2, 4), result)
        else:
            _draw_part(fig.add_subplot(1, 2, 1), result)
            _draw_cone_2d(fig.add_subplot(1, 2, 2), result)
        fig.tight_layout()
        if planar:
            fig.subplots_adjust(wspace=0.3)  # room for the 3-D panel's z label
        fig.savefig(path, dpi=100)
    finally:
        plt.close(fig)
    return path


def _tip_artist(ax, shape: str, size: float, direction: np.ndarray, colour: str = 'purple',
                label: Optional[str] = None):
    """Return an artist for the tip (a circle, or the plate's face) and its mover."""
    if shape == 'round':
        from matplotlib.patches import Circle
        patch = Circle((0.0, 0.0), size, fc='none', ec=colour, lw=1.5, label=label)
        ax.add_patch(patch)

        def move(position):
            patch.center = tuple(position)
        return patch, move
    across = 0.5 * size * np.array([-direction[1], direction[0]])
    (plate,) = ax.plot([], [], color=colour, lw=3, solid_capstyle='butt', label=label)

    def move_plate(position):
        ends = np.array([position - across, position + across])
        plate.set_data(ends[:, 0], ends[:, 1])
    return plate, move_plate


def _draw_tip_lines(ax, result: PlanResult, placed: list) -> None:
    """Draw the robot's tip at its start and its line, for the best verified pushes."""
    if not result.verified or result.scenario.problem.part.boundary is None:
        return
    from seating_planner.execution.verified_plan import push_line, scenario_tip
    tip = scenario_tip(result.scenario)
    if tip is None:
        return
    drawn = False
    for push in [p for p in result.push_points if p.rollouts][:LABELLED_PUSHES]:
        line = push_line(result.scenario, push)
        ends = np.array([line.start, np.asarray(push.position)])
        ax.plot(*ends.T, color='purple', ls=':', lw=1,
                label=None if drawn else f'push line, tip ({tip.shape}) at its start')
        _, move = _tip_artist(ax, tip.shape, tip.size, line.direction)
        move(line.start)
        placed.append(line.start)
        drawn = True


def animate_motion(scenario, fixels, push, motion, path: Union[str, Path],
                   frames: int = 60, times=None, title: Optional[str] = None,
                   tip=None) -> Path:
    """
    Write the time-resolved motion of a push as an animated GIF.

    Parameters
    ----------
    scenario : Scenario
        The scenario (part boundary, goal pose).
    fixels : sequence of Fixel
        The fixels, drawn as triangles.
    push : PushPoint
        The push, drawn as an arrow at the part's current pose.
    motion : MultiStepResult
        From :func:`seating_planner.dynamics.rigid_multistep.simulate_multistep`.
    path : str or pathlib.Path
        Output file (GIF, written with Pillow).
    frames : int
        Number of frames sampled from the sub-steps.
    times : array_like, optional
        Time [s] of each pose (labels in seconds instead of fractions of h).
    title : str, optional
        Replaces the default title.
    tip : object, optional
        The robot's tip, drawn at each frame: ``shape`` (``'round'`` or ``'flat'``),
        ``size`` (radius or width [m]), ``positions`` (one per frame, fixture frame)
        and ``direction`` (its line, fixed in the fixture frame, is drawn dotted).

    Returns
    -------
    pathlib.Path
        The file written.

    """
    plt = _pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    boundary = scenario.problem.part.boundary
    outline = boundary.polyline(48)
    outline = np.vstack([outline, outline[:1]])
    poses = motion.poses
    picks = np.unique(np.linspace(0, len(poses) - 1, frames).round().astype(int))
    fig, ax = plt.subplots(figsize=(6, 5))
    try:
        ax.plot(*outline.T, color='0.75', ls='--', lw=1, label='goal pose')
        for fixel in fixels:
            ax.plot(*fixel.position, 'b^', ms=8)
        (line,) = ax.plot([], [], color='k', lw=1.5, label='part')
        move_tip = None
        if tip is None:
            arrow_start = np.asarray(push.position) - 0.3 * np.asarray(push.direction)
            ax.annotate('', xy=push.position, xytext=arrow_start,
                        arrowprops={'arrowstyle': '-|>', 'color': 'purple', 'lw': 1.5})
        else:
            ends = np.array([tip.positions[0], np.asarray(push.position)
                             + 0.5 * float(np.ptp(outline, axis=0).max()) * tip.direction])
            ax.plot(*ends.T, color='purple', ls=':', lw=1, label='push line')
            _, move_tip = _tip_artist(ax, tip.shape, tip.size, tip.direction, label='tip')
        text = ax.text(0.02, 0.95, '', transform=ax.transAxes, fontsize=8, va='top')
        pad = 0.2 * float(np.ptp(outline, axis=0).max())
        lo, hi = outline.min(axis=0) - pad, outline.max(axis=0) + pad
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect('equal')
        ax.set_title(title or f'{scenario.name}: '
                     f'{"seated" if motion.seated else "not seated"} at t = h')
        ax.legend(fontsize=7, loc='lower right')
        n = len(poses) - 1

        def draw(k):
            idx = picks[k]
            pts = to_fixture(poses[idx], outline)
            line.set_data(pts[:, 0], pts[:, 1])
            gaps = ', '.join(f'{g:.4f}' for g in motion.gaps[idx])
            when = f'{idx / n:.2f} h' if times is None else f'{times[idx]:.3f} s'
            text.set_text(f't = {when}\ngaps [m]: {gaps}')
            if move_tip is not None:
                move_tip(tip.positions[k])
            return line, text

        anim = FuncAnimation(fig, draw, frames=len(picks), blit=False)
        anim.save(path, writer=PillowWriter(fps=15))
    finally:
        plt.close(fig)
    return path


def plot_drawing(outline, pins, path: Union[str, Path]) -> Path:
    """
    Write a picture of what a drawing gave (``seating-planner import --plot``).

    The outline as the planner sees it (part frame, metres), the holes, the pins with
    their fixels' normals, the centroid and the part frame's axes.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 6))
    ring = outline.boundary.polyline(48)
    b = outline.boundary
    how = 'exact' if outline.exact else f'within {outline.tolerance:.2g} m'
    ax.plot(*ring.T, color='k', lw=1.5,
            label=f'outline ({b.kind}, {b.n_segments} {"vertices" if b.kind == "polygon" else "control points"}, {how})')  # noqa: E501
    for k, hole in enumerate(outline.holes):
        closed = np.vstack([hole, hole[:1]])
        ax.plot(*closed.T, color='tab:gray', lw=1.2, ls='--',
                label='holes (mass only)' if k == 0 else None)
    size = float(np.ptp(ring, axis=0).max())
    for k, pin in enumerate(pins):
        if pin.radius > 0:
            ax.add_patch(plt.Circle(tuple(pin.centre), pin.radius, fc='#9ecae1', ec='tab:blue',
                                    label='pins' if k == 0 else None))
        ax.plot(*pin.position, 'b^', ms=8, label='fixels' if k == 0 else None)
        ax.annotate('', xy=pin.position + 0.08 * size * pin.normal, xytext=pin.position,
                    arrowprops={'arrowstyle': '->', 'color': 'b'})
        ax.text(*(pin.position - 0.06 * size * pin.normal), f'F{k + 1}', color='b',
                ha='center', va='center', fontsize=9)
    ax.plot(*outline.centroid, 'r+', ms=12, mew=2, label='area centroid')
    axis = 0.15 * size
    ax.annotate('', xy=(axis, 0.0), xytext=(0.0, 0.0),
                arrowprops={'arrowstyle': '-|>', 'color': 'tab:red'})
    ax.annotate('', xy=(0.0, axis), xytext=(0.0, 0.0),
                arrowprops={'arrowstyle': '-|>', 'color': 'tab:green'})
    ax.plot([], [], color='tab:red', label='part frame x (= fixture frame at the goal)')
    ax.plot([], [], color='tab:green', label='part frame y')
    ax.set_aspect('equal', adjustable='datalim')
    ax.margins(0.1)
    ax.set_xlabel('x [m] (part frame)')
    ax.set_ylabel('y [m]')
    ax.set_title(f'{outline.path.name}: area {outline.area:.4g} m^2')
    ax.legend(fontsize=8, loc='upper center', bbox_to_anchor=(0.5, -0.12), ncol=2,
              frameon=False)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
