"""
An independent MuJoCo oracle for held pushes, written for the tests only.

It shares no code with seating_planner: it reads the scenario YAML itself,
evaluates the B-spline itself, builds its own MJCF (the part's outline as
capsules, not the library's boxes), draws its own perturbations, and measures
the gaps by its own ray casting against the outline.
"""

import math

import mujoco
from mujoco import rollout
import numpy as np
import yaml

#: Outline samples per B-spline segment.
SAMPLES = 48
#: Capsule radius and fixel sphere radius, times the part size.
CAPSULE_RTOL = 2e-3
SPHERE_RTOL = 1e-3
#: Simulated time of a held push [s] and the 1 ms step.
HORIZON = 8.0
DT = 1e-3
#: At rest: every point within the part size slower than this times size per second.
REST_RTOL = 5e-4


def read(path):
    """Return the raw scenario mapping."""
    with open(path, encoding='utf-8') as handle:
        return yaml.safe_load(handle)


def outline(doc):
    """Return the closed outline of the part, part frame, counter-clockwise, (n, 2)."""
    boundary = doc['part']['boundary']
    pts = np.array(boundary['points'], dtype=float)
    if boundary['kind'] == 'polygon':
        return pts
    n = len(pts)
    t = np.arange(SAMPLES) / SAMPLES
    basis = np.stack([(1 - t) ** 3, 3 * t ** 3 - 6 * t ** 2 + 4,
                      -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1, t ** 3], axis=1) / 6.0
    rows = []
    for i in range(n):
        ctrl = pts[[(i + k) % n for k in range(4)]]
        rows.append(basis @ ctrl)
    return np.vstack(rows)


def size_of(doc):
    """Part size: the largest control-point coordinate (as the scenario format defines it)."""
    return float(np.max(np.abs(np.array(doc['part']['boundary']['points'], dtype=float))))


def _f(value):
    return f'{float(value):.17g}'


def model_xml(doc, friction):
    """Return MJCF text: capsules along the outline, fixel spheres, the planar joints."""
    poly = outline(doc)
    size = size_of(doc)
    rho = CAPSULE_RTOL * size
    parts = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        edge = b - a
        inward = np.array([-edge[1], edge[0]]) / np.hypot(*edge)
        p, q = a + rho * inward, b + rho * inward
        parts.append(f'<geom type="capsule" size="{_f(rho)}" fromto="{_f(p[0])} {_f(p[1])} 0 '
                     f'{_f(q[0])} {_f(q[1])} 0" friction="0 0 0" contype="1" '
                     f'conaffinity="0"/>')
    radius = SPHERE_RTOL * size
    spheres = []
    for fixel, mu in zip(doc['fixels'], friction):
        n = np.array(fixel['normal'], dtype=float)
        c = np.array(fixel['position'], dtype=float) - radius * n
        spheres.append(f'<geom type="sphere" size="{_f(radius)}" pos="{_f(c[0])} {_f(c[1])} 0" '
                       f'friction="{_f(mu)} 0 0" priority="1" contype="0" conaffinity="1"/>')
    mass, inertia = float(doc['part']['mass']), float(doc['part']['inertia'])
    return f"""<mujoco>
  <option timestep="{DT}" gravity="0 0 0" integrator="Euler" cone="elliptic"
          tolerance="1e-10" iterations="100"/>
  <default><geom condim="3" solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"/></default>
  <worldbody>
    {''.join(spheres)}
    <body>
      <joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>
      <joint type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{_f(mass)}"
                diaginertia="{_f(inertia / 2)} {_f(inertia / 2)} {_f(inertia)}"/>
      {''.join(parts)}
    </body>
  </worldbody>
</mujoco>"""


def _place(pose, pts):
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return pts @ np.array([[c, s], [-s, c]]) + np.asarray(pose[:2])


def _inside(poly, p):
    """Even-odd rule, horizontal ray to +x."""
    x, y = p
    a, b = poly, np.roll(poly, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide='ignore', invalid='ignore'):
        xs = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.sum(crosses & (xs > x)) % 2)


def _ray(poly, origin, direction):
    """Smallest s >= 0 with origin + s direction on the closed polyline (inf: none)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    e = b - a
    w = a - origin
    den = direction[0] * e[:, 1] - direction[1] * e[:, 0]
    with np.errstate(divide='ignore', invalid='ignore'):
        s = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den
        u = (w[:, 0] * direction[1] - w[:, 1] * direction[0]) / den
    ok = (np.abs(den) > 1e-15) & (u >= 0) & (u <= 1) & (s >= 0)
    return float(np.min(s[ok])) if np.any(ok) else math.inf


def gaps(doc, pose):
    """Gap of each fixel along its normal to the placed outline (negative: inside)."""
    poly = _place(pose, outline(doc))
    out = []
    for fixel in doc['fixels']:
        o = np.array(fixel['position'], dtype=float)
        n = np.array(fixel['normal'], dtype=float)
        n = n / np.hypot(*n)
        if _inside(poly, o):
            out.append(-_ray(poly, o, -n))
        else:
            out.append(_ray(poly, o, n))
    return np.array(out)


def seat_rate(path, point, direction, force, rollouts=64, seed=20261215):
    """
    Return the fraction of perturbed held pushes that end seated and at rest.

    ``point`` and ``direction`` are the planned push at the scenario's start pose,
    fixture frame; ``force`` the magnitude [N].  Start poses and fixel frictions are
    drawn uniformly within the scenario's ``verify`` bounds; the push acts at the
    planned point of the part along the planned direction relative to it.
    """
    doc = read(path)
    verify = doc['verify']
    size = size_of(doc)
    tol = float(doc.get('execution', {}).get('seat_tolerance', 1e-3)) * size
    pose0 = np.array(doc['part']['pose'], dtype=float)
    du = np.array(verify['pose_uncertainty'], dtype=float)
    df = float(verify['friction_uncertainty'])
    c, s = math.cos(pose0[2]), math.sin(pose0[2])
    rot0 = np.array([[c, -s], [s, c]])
    local_point = rot0.T @ (np.asarray(point, dtype=float) - pose0[:2])
    local_dir = rot0.T @ np.asarray(direction, dtype=float)
    poly = outline(doc)
    rng = np.random.default_rng(seed)
    mu0 = np.array([f.get('friction', 0.0) for f in doc['fixels']], dtype=float)
    fixel_points = np.array([f['position'] for f in doc['fixels']], dtype=float)
    models, states, pushes = [], [], []
    for _ in range(rollouts):
        while True:
            pose = pose0 + rng.uniform(-du, du)
            placed = _place(pose, poly)
            if not any(_inside(placed, p) for p in fixel_points):
                break
        mu = mu0 * (1 + rng.uniform(-df, df, len(mu0)))
        models.append(mujoco.MjModel.from_xml_string(model_xml(doc, mu)))
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rot = np.array([[c, -s], [s, c]])
        r, f = rot @ local_point, force * (rot @ local_dir)
        state = np.zeros(mujoco.mj_stateSize(models[-1], mujoco.mjtState.mjSTATE_FULLPHYSICS))
        state[1:4] = pose
        states.append(state)
        pushes.append([f[0], f[1], r[0] * f[1] - r[1] * f[0]])
    datas = [mujoco.MjData(models[0]) for _ in range(2)]
    nstep = int(HORIZON / DT)
    traj, _ = rollout.rollout(models, datas, np.array(states),
                              np.array(pushes)[:, None, :],
                              control_spec=mujoco.mjtState.mjSTATE_QFRC_APPLIED, nstep=nstep)
    seated = 0
    for k in range(rollouts):
        tail = traj[k, -200:]
        speed = np.hypot(tail[:, 4], tail[:, 5]) + np.abs(tail[:, 6]) * size
        g = gaps(doc, traj[k, -1, 1:4])
        if np.all(speed < REST_RTOL * size) and np.all(np.isfinite(g)) and np.all(g <= tol):
            seated += 1
    return seated / rollouts
