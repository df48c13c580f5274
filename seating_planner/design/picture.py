"""
A picture per design: the part at the goal, the plate's holes, the pins, the push and tip.

One panel per verified design (at most :data:`MAX_PANELS`), best first.  Each shows the
outline at the goal pose (the fixture frame, filled) and at the start pose (dashed: the
push point lies on it), the plate's holes near the part as dots, the
admissible sites as rings, the design's pins as discs of the radius that touches with
their contact normals, the top push's line with the tip where it first touches the part at
the goal (a disc, or the plate's face), and in the title the push's seat rate.  Drawn by
matplotlib with the Agg backend (imported only here).
"""

from pathlib import Path
from typing import Union

import numpy as np

#: Panels drawn (the best designs).
MAX_PANELS = 3
#: Default tip sizes, times the part size (as the library's tips).
ROUND_RADIUS = 0.01
FLAT_WIDTH = 0.25


def _tip(doc: dict, scale: float):
    tip = ((doc.get('pusher') or {}).get('tip') or {})
    shape = tip.get('shape', 'round')
    if shape == 'flat':
        return shape, float(tip.get('width') or FLAT_WIDTH * scale)
    if shape == 'round':
        return shape, float(tip.get('radius') or ROUND_RADIUS * scale)
    return shape, 0.0


def _panel(ax, result, design, scale: float) -> None:
    from matplotlib.patches import Circle
    outline = result.boundary.polyline(64)
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    margin = 0.25 * scale
    holes = result.spec.holes
    near = np.all((holes >= lo - margin) & (holes <= hi + margin), axis=1)
    if np.count_nonzero(near) <= 5000:
        ax.plot(holes[near, 0], holes[near, 1], '.', color='0.75', ms=2, zorder=1)
    ax.fill(outline[:, 0], outline[:, 1], color='#c6dbef', zorder=2)
    ax.plot(outline[:, 0], outline[:, 1], color='#08519c', lw=1.2, zorder=3)
    pose = np.asarray(design['scenario']['part']['pose'], dtype=float)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    start = outline @ np.array([[c, s], [-s, c]]) + pose[:2]
    ax.plot(start[:, 0], start[:, 1], '--', color='#6baed6', lw=0.8, zorder=3)
    for site in result.sites:
        ax.add_patch(Circle(site.hole, site.radius, fill=False, color='0.55', lw=0.5,
                            zorder=3))
    for i in design['sites']:
        site = result.sites[i]
        ax.add_patch(Circle(site.hole, site.radius, color='#444444', zorder=4))
        n = np.asarray(site.normal)
        ax.annotate('', xy=np.asarray(site.contact) + 0.08 * scale * n, xytext=site.contact,
                    arrowprops=dict(arrowstyle='->', color='k', lw=0.8), zorder=5)
    title = f'#{design["rank"]} fixture {design["fixture"]}: '
    if design['push_points']:
        top = design['push_points'][0]
        p, d = np.asarray(top['position']), np.asarray(top['direction'])
        shape, size = _tip(design['scenario'], scale)
        start = p - 0.2 * scale * d
        ax.annotate('', xy=p, xytext=start, zorder=6,
                    arrowprops=dict(arrowstyle='-|>', color='purple', lw=1.5))
        if shape == 'round':
            ax.add_patch(Circle(p - size * d, size, color='purple', alpha=0.7, zorder=6))
        elif shape == 'flat':
            across = np.array([-d[1], d[0]]) * size / 2
            face = np.array([p - across, p + across])
            ax.plot(face[:, 0], face[:, 1], color='purple', lw=3, zorder=6)
        title += (f'{shape} tip seats {top["success_rate"]:.0%} of {top["rollouts"]} '
                  f'(lower {top["success_lower"]:.2f})')
    else:
        title += 'no verified push'
    ax.set_title(title, fontsize=8)
    ax.set_aspect('equal')
    ax.set_xlim(lo[0] - margin, hi[0] + margin)
    ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.tick_params(labelsize=7)


def plot_design(result, path: Union[str, Path]) -> Path:
    """
    Write the picture of a design search (module docstring) to ``path`` (PNG).

    Returns
    -------
    pathlib.Path
        The file written.

    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    designs = result.designs[:MAX_PANELS]
    n = max(1, len(designs))
    fig, axes = plt.subplots(1, n, figsize=(4.5 * n, 4.2), squeeze=False)
    scale = float(result.boundary.scale)
    for ax, design in zip(axes[0], designs):
        _panel(ax, result, design, scale)
    if not designs:
        axes[0][0].set_title(f'{result.name}: no fixture verified', fontsize=9)
    fig.suptitle(f'{result.name}: {len(result.sites)} pin sites, '
                 f'{result.stages["fixel_sets"]} fixel sets', fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
