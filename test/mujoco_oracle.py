"""
An independent MuJoCo oracle for held pushes, written for the tests only.

It shares no code with seating_planner: it reads the scenario YAML itself,
evaluates the B-spline itself, builds its own MJCF (the part's outline as
capsules, not the library's boxes), draws its own perturbations, and measures
the gaps by its own ray casting against the outline.
"""

import copy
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


# --- A robot's tip executing the push sensorlessly ----------------------------------------
#
# The tip is a body of its own on one slide joint along the planned push line, fixed in the
# fixture frame (the robot holds the line rigidly; it never learns the perturbed start pose).
# A constant generalized force on that joint is the robot's force control along the line and
# a viscous damping on the joint bounds the approach speed.  The tip collides with the part
# and with the fixels.  Its geom has priority 2, so the pusher's friction (and, frictionless,
# condim 1) is the one used in both: against the part (the fixels keep priority 1 against the
# part) and against a fixel (the robot's tool rubbing on the fixture: a line whose tip reaches
# a fixel is a bad line anyway, and the search discards lines blocked by a fixel).

#: Tip mass, times the part's mass.
TIP_MASS_RATIO = 0.2
#: Terminal free speed of the tip, times the part size per second (sets the joint damping).
TIP_SPEED_RTOL = 0.25
#: Flat plate: thickness and height, times the part size.  Its ``width`` (the tip dict) is
#: the whole width across the line: the MJCF box gets half of it as its half-size.
PLATE_THICK_RTOL = 0.01
PLATE_HEIGHT_RTOL = 0.05
#: Tip start: clearance = 2 x (max position error + size x angle error) + this x size.
CLEAR_RTOL = 0.01
#: Early stop of the tip rollouts: checked every CHUNK steps on the last REST_STEPS steps.
CHUNK = 250
REST_STEPS = 200
#: A part farther than this times its size from the goal, or turned by more than LOST_ANGLE
#: [rad], has failed for good (the starts are within a few percent and a few degrees).
LOST_RTOL = 0.25
LOST_ANGLE = 0.3


def tip_xml(doc, friction, point, direction, force, tip, offset, pusher_friction, speed=None):
    """
    Return MJCF text of the part, the fixels and a robot's tip on a slide joint.

    The tip's front (sphere: its leading point, plate: its face) starts at
    ``point - offset * direction`` and moves along ``direction``; joint position 0 is
    the start.  The part's three joints come first (qpos[0:3] = its pose), the tip's last.
    The part and the fixels are those of ``model_xml``.  The joint's damping makes the tip's free
    speed ``speed`` x size per second (default ``TIP_SPEED_RTOL``).
    """
    base = model_xml(doc, friction)
    size = size_of(doc)
    mass = float(doc['part']['mass'])
    d = np.asarray(direction, dtype=float)
    d = d / np.hypot(*d)
    start = np.asarray(point, dtype=float) - offset * d
    angle = math.atan2(d[1], d[0])
    tip_mass = TIP_MASS_RATIO * mass
    damping = float(force) / ((TIP_SPEED_RTOL if speed is None else speed) * size)
    condim = 3 if pusher_friction > 0 else 1
    common = (f'friction="{_f(pusher_friction)} 0 0" priority="2" condim="{condim}" '
              f'contype="1" conaffinity="1"')
    if tip['shape'] == 'round':
        radius = float(tip['radius'])
        geom = f'<geom type="sphere" size="{_f(radius)}" pos="{_f(-radius)} 0 0" {common}/>'
        inert = 0.4 * tip_mass * radius ** 2
    elif tip['shape'] == 'flat':
        half = 0.5 * PLATE_THICK_RTOL * size
        width = float(tip['width'])
        height = PLATE_HEIGHT_RTOL * size
        geom = (f'<geom type="box" size="{_f(half)} {_f(width / 2)} {_f(height)}" '
                f'pos="{_f(-half)} 0 0" {common}/>')
        inert = tip_mass * (width ** 2 + height ** 2) / 12
    else:
        raise ValueError(f'unknown tip shape {tip["shape"]!r}')
    body = f"""<body pos="{_f(start[0])} {_f(start[1])} 0" euler="0 0 {_f(angle)}">
      <joint type="slide" axis="1 0 0" damping="{_f(damping)}"/>
      <inertial pos="0 0 0" mass="{_f(tip_mass)}"
                diaginertia="{_f(inert)} {_f(inert)} {_f(inert)}"/>
      {geom}
    </body>
  </worldbody>"""
    return base.replace('<mujoco>', '<mujoco>\n  <compiler angle="radian"/>', 1).replace(
        '</worldbody>', body, 1)


def clearance_of(doc, pose_uncertainty):
    """Return the tip's start clearance [m]: twice the worst boundary shift plus a margin."""
    size = size_of(doc)
    du = np.abs(np.asarray(pose_uncertainty, dtype=float))
    return 2 * (max(du[0], du[1]) + size * du[2]) + CLEAR_RTOL * size


def _uncertainty(doc, pose_uncertainty, friction_uncertainty):
    verify = doc.get('verify', {})
    du = np.array(verify['pose_uncertainty'] if pose_uncertainty is None else pose_uncertainty,
                  dtype=float)
    df = float(verify['friction_uncertainty'] if friction_uncertainty is None
               else friction_uncertainty)
    return du, df


def _draws(doc, rollouts, seed, du, df, dp):
    """Perturbed start poses (no fixel inside the part), fixel frictions, pusher factors."""
    pose0 = np.array(doc['part']['pose'], dtype=float)
    poly = outline(doc)
    mu0 = np.array([f.get('friction', 0.0) for f in doc['fixels']], dtype=float)
    fixel_points = np.array([f['position'] for f in doc['fixels']], dtype=float)
    rng = np.random.default_rng(seed)
    poses, mus, pusher = [], [], []
    for _ in range(rollouts):
        while True:
            pose = pose0 + rng.uniform(-du, du)
            placed = _place(pose, poly)
            if not any(_inside(placed, p) for p in fixel_points):
                break
        poses.append(pose)
        mus.append(mu0 * (1 + rng.uniform(-df, df, len(mu0))))
        pusher.append(1 + rng.uniform(-dp, dp))
    return np.array(poses), np.array(mus), np.array(pusher)


def _run_tip(doc, jobs, force, tip, clearance, horizon, early_stop, depth_every=0,
             speed=None):
    """
    Roll out ``jobs`` = [(point, direction, pose, fixel frictions, pusher friction)].

    Return a dict of per-job arrays: final state, whether at rest, the stop time, and
    the largest penetration over the sampled states (see ``penetration``): the state at
    the end of every chunk and, with ``depth_every`` > 0, every ``depth_every``-th step.
    """
    size = size_of(doc)
    models, cache = [], {}
    for point, direction, _, mu, mu_p in jobs:
        key = (tuple(point), tuple(direction))
        if key not in cache:
            offset = tip_offset(doc, point, direction, tip, clearance)
            cache[key] = mujoco.MjModel.from_xml_string(
                tip_xml(doc, mu, point, direction, force, tip, offset, mu_p, speed))
        model = copy.copy(cache[key])
        nf = len(mu)
        # Fixel spheres are the first geoms of the world body; the tip's geom is the last.
        model.geom_friction[:nf, 0] = mu
        model.geom_friction[-1, 0] = mu_p
        models.append(model)
    n = len(jobs)
    nq = models[0].nq
    nstate = mujoco.mj_stateSize(models[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.zeros((n, nstate))
    for k, job in enumerate(jobs):
        state[k, 1:4] = job[2]
    control = np.zeros((1, 1, nq))
    control[0, 0, nq - 1] = force
    rest = np.zeros(n, dtype=bool)
    stop = np.full(n, horizon)
    depth = np.zeros(n)
    live = np.arange(n)
    datas = [mujoco.MjData(models[0]) for _ in range(2)]
    nchunk = max(1, int(round(horizon / (CHUNK * DT))))
    pose0 = np.zeros(3)
    for c in range(nchunk):
        if live.size == 0:
            break
        traj, _ = rollout.rollout([models[k] for k in live], datas, state[live], control,
                                  control_spec=mujoco.mjtState.mjSTATE_QFRC_APPLIED,
                                  nstep=CHUNK)
        state[live] = traj[:, -1]
        for j, k in enumerate(live):
            rows = traj[j, depth_every - 1::depth_every] if depth_every > 0 else traj[j, -1:]
            for row in rows:
                depth[k] = max(depth[k], penetration(models[k], datas[0], row))
        tail = traj[:, -REST_STEPS:]
        v = tail[:, :, 1 + nq:1 + 2 * nq]
        speed = np.hypot(v[..., 0], v[..., 1]) + np.abs(v[..., 2]) * size + np.abs(v[..., 3])
        at_rest = np.all(speed < REST_RTOL * size, axis=1)
        rest[live] = at_rest
        far = ((np.hypot(*(traj[:, -1, 1:3] - pose0[:2]).T) > LOST_RTOL * size)
               | (np.abs(traj[:, -1, 3] - pose0[2]) > LOST_ANGLE))
        if early_stop:
            done = at_rest | far
            stop[live[done]] = (c + 1) * CHUNK * DT
            live = live[~done]
    end = np.array([penetration(models[k], datas[0], state[k]) for k in range(n)])
    return {'state': state, 'rest': rest, 'stop': stop, 'penetration': depth,
            'penetration_end': end, 'nq': nq}


def penetration(model, data, state):
    """Return the largest contact penetration [m] (>= 0) of the full-physics ``state``."""
    mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    if data.ncon == 0:
        return 0.0
    return max(0.0, -float(np.min(data.contact.dist[:data.ncon])))


def _tip_front(tip):
    """Return (half width, advance profile) of the tip's front, relative to the front point."""
    if tip['shape'] == 'round':
        r = float(tip['radius'])
        return r, lambda u: r - np.sqrt(np.maximum(r * r - u * u, 0.0))
    return 0.5 * float(tip['width']), lambda u: np.zeros_like(u)


def _densify(poly, step):
    a, b = poly, np.roll(poly, -1, axis=0)
    rows = []
    for p, q in zip(a, b):
        k = max(1, int(math.ceil(np.hypot(*(q - p)) / step)))
        t = np.arange(k)[:, None] / k
        rows.append(p + t * (q - p))
    return np.vstack(rows)


def first_contact(doc, point, direction, tip, pose=None):
    """
    Return ``(s, contact)``: where a tip coming along the line first touches the part.

    The line passes through ``point`` along ``direction`` (fixture frame) and the part is
    at ``pose`` (default: the nominal ``part.pose``).  ``s`` is the signed travel of the
    tip's front from ``point`` to the first touch (negative: before ``point``, as in a
    notch narrower than the tip), ``contact`` the outline point touched (None: no touch).
    """
    size = size_of(doc)
    pose = np.array(doc['part']['pose'] if pose is None else pose, dtype=float)
    d = np.asarray(direction, dtype=float)
    d = d / np.hypot(*d)
    lat = np.array([-d[1], d[0]])
    half, profile = _tip_front(tip)
    dense = _densify(_place(pose, outline(doc)), 1e-3 * size)
    rel = dense - np.asarray(point, dtype=float)
    along, side = rel @ d, rel @ lat
    hit = np.abs(side) <= half
    if not np.any(hit):
        return math.inf, None
    s_part = along[hit] + profile(side[hit])
    first = int(np.argmin(s_part))
    return float(s_part[first]), dense[hit][first]


def tip_offset(doc, point, direction, tip, clearance):
    """Return the tip's start: its front's distance before ``point`` along the line [m]."""
    s, _ = first_contact(doc, point, direction, tip)
    return clearance - (s if math.isfinite(s) else 0.0)


def line_blocked(doc, point, direction, tip, clearance):
    """
    Return whether the tip's swept path misses the planned contact at the nominal pose.

    The tip comes along the line from afar and starts ``clearance`` before its first
    touch.  Blocked: it first touches the part farther than its width plus 2 % of the
    part size from ``point`` (another edge, or the walls of a notch narrower than the
    tip), or a fixel lies on its path before the part.
    """
    size = size_of(doc)
    d = np.asarray(direction, dtype=float)
    d = d / np.hypot(*d)
    lat = np.array([-d[1], d[0]])
    half, profile = _tip_front(tip)
    s_part, contact = first_contact(doc, point, d, tip)
    if contact is None or np.hypot(*(contact - np.asarray(point))) > 2 * half + 0.02 * size:
        return True
    start = np.asarray(point, dtype=float) + (s_part - clearance) * d
    radius = SPHERE_RTOL * size
    back = 2 * half if tip['shape'] == 'round' else PLATE_THICK_RTOL * size
    for fixel in doc['fixels']:
        n = np.array(fixel['normal'], dtype=float)
        c = np.array(fixel['position'], dtype=float) - radius * n - start
        u, x = abs(c @ lat), c @ d
        if u > half + radius or x + radius < -back:
            continue
        if tip['shape'] == 'round':
            s_fix = x + half - math.sqrt((half + radius) ** 2 - u * u)
        else:
            s_fix = x - math.sqrt(radius ** 2 - max(0.0, u - half) ** 2)
        if s_fix < clearance:
            return True
    return False


def seat_rate_tip(path, point, direction, force, tip, rollouts=64, seed=20261222,
                  pose_uncertainty=None, friction_uncertainty=None,
                  pusher_friction_uncertainty=0.0, pusher_friction=None,
                  return_outcomes=False, horizon=HORIZON, early_stop=True, clearance=None,
                  depth_every=0, tip_speed=None):
    """
    Return the fraction of perturbed pushes by a robot's tip that end seated and at rest.

    ``point`` and ``direction`` (fixture frame) are the planned push line at the nominal
    start pose (``part.pose``); ``force`` [N] is held along it by the tip's force control.
    ``tip`` is ``{'shape': 'round', 'radius': R}`` or ``{'shape': 'flat', 'width': W}``.
    Start poses, fixel frictions and the pusher's friction are perturbed uniformly
    (defaults: the scenario's ``verify`` bounds, the pusher's friction unperturbed); the
    tip's line does not follow the perturbation.  ``tip_speed``: the tip's free speed
    [part size / s] (default ``TIP_SPEED_RTOL``).  With ``early_stop`` a rollout ends once
    the part and the tip are at rest (or the part is lost); otherwise after ``horizon``.
    With ``return_outcomes`` return ``(rate, outcomes)``, ``outcomes`` a dict of arrays:
    ``seated``, ``rest``, ``pose`` (final), ``gaps``, ``tip`` (travel of the tip),
    ``stop`` [s], ``penetration`` [m] (largest over the states sampled every
    ``depth_every`` steps, or at the chunk ends), ``penetration_end`` [m] (at the end),
    ``start`` (perturbed start poses), ``front`` (the tip's front point at the end) and
    ``tip_inside`` (that point inside the part: tunnelled).
    """
    doc = read(path)
    du, df = _uncertainty(doc, pose_uncertainty, friction_uncertainty)
    mu_p = float(doc.get('pusher', {}).get('friction', 0.0) if pusher_friction is None
                 else pusher_friction)
    clear = clearance_of(doc, du) if clearance is None else float(clearance)
    poses, mus, factors = _draws(doc, rollouts, seed, du, df, pusher_friction_uncertainty)
    point = tuple(float(x) for x in point)
    direction = np.asarray(direction, dtype=float)
    direction = tuple(direction / np.hypot(*direction))
    jobs = [(point, direction, poses[k], mus[k], mu_p * factors[k]) for k in range(rollouts)]
    out = _run_tip(doc, jobs, force, tip, clear, horizon, early_stop, depth_every,
                   speed=tip_speed)
    outcomes = _judge(doc, out)
    outcomes['start'] = poses
    # Tunnelling: the tip's front at the end inside the part or beyond a fixel's surface.
    offset = tip_offset(doc, point, direction, tip, clear)
    d = np.asarray(direction)
    front = np.asarray(point) + (outcomes['tip'][:, None] - offset) * d
    outcomes['front'] = front
    outcomes['tip_inside'] = np.array([
        _inside(_place(pose, outline(doc)), f) for pose, f in zip(outcomes['pose'], front)])
    rate = float(np.mean(outcomes['seated']))
    return (rate, outcomes) if return_outcomes else rate


def _judge(doc, out):
    size = size_of(doc)
    tol = float(doc.get('execution', {}).get('seat_tolerance', 1e-3)) * size
    final = out['state'][:, 1:4]
    g = np.array([gaps(doc, pose) for pose in final])
    # A fixel deeper than the tolerance inside the part has tunnelled: not seated.
    seated = (out['rest'] & np.all(np.isfinite(g), axis=1) & np.all(g <= tol, axis=1)
              & np.all(g >= -tol, axis=1))
    return {'seated': seated, 'rest': out['rest'], 'pose': final, 'gaps': g,
            'tip': out['state'][:, out['nq']], 'stop': out['stop'],
            'penetration': out['penetration'], 'penetration_end': out['penetration_end']}


def push_lines(doc, tip, points=120, vertex_directions=5):
    """
    Return candidate push lines [(point, direction)] in the fixture frame at the nominal pose.

    ``points`` evenly spaced along the outline (by arc length, half a step off the start)
    pushed along the inward normal, and, for a polygon, at each vertex
    ``vertex_directions`` directions strictly inside the angle between the inward normals
    of its two edges.  A flat plate's face is always normal to the push direction.
    """
    pose = np.array(doc['part']['pose'], dtype=float)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rot = np.array([[c, -s], [s, c]])
    poly = outline(doc)
    a, b = poly, np.roll(poly, -1, axis=0)
    edge = b - a
    length = np.hypot(edge[:, 0], edge[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(length)])
    lines = []
    for t in (np.arange(points) + 0.5) * cum[-1] / points:
        i = min(int(np.searchsorted(cum, t, side='right')) - 1, len(poly) - 1)
        p = a[i] + (t - cum[i]) / length[i] * edge[i]
        inward = np.array([-edge[i, 1], edge[i, 0]]) / length[i]
        lines.append((p, inward))
    if doc['part']['boundary']['kind'] == 'polygon':
        for i in range(len(poly)):
            prev = i - 1
            n1 = np.array([-edge[prev, 1], edge[prev, 0]]) / length[prev]
            n2 = np.array([-edge[i, 1], edge[i, 0]]) / length[i]
            a1, a2 = math.atan2(n1[1], n1[0]), math.atan2(n2[1], n2[0])
            span = (a2 - a1 + math.pi) % (2 * math.pi) - math.pi
            for f in (np.arange(vertex_directions) + 1) / (vertex_directions + 1):
                ang = a1 + f * span
                lines.append((poly[i], np.array([math.cos(ang), math.sin(ang)])))
    return [(tuple(rot @ p + pose[:2]), tuple(rot @ d)) for p, d in lines]


def best_push_tip(path, tip, force=None, rollouts_screen=16, rollouts_confirm=64,
                  confirm=5, seed=20261222, pose_uncertainty=None, friction_uncertainty=None,
                  pusher_friction_uncertainty=0.0, pusher_friction=None, points=120,
                  vertex_directions=5, batch=512, horizon_screen=3.0, prescreen=4,
                  keep=0.25, tip_speed=None):
    """
    Search many push lines for the tip and return ``(best, confirmed)``.

    Lines come from ``push_lines``; those blocked at the nominal pose (``line_blocked``)
    are dropped.  Each line is screened on the first ``prescreen`` of ``rollouts_screen``
    draws (the same draws for every line); the best fraction ``keep`` of them (at least
    4 x ``confirm``, ties at the cut kept) on all ``rollouts_screen``; the best
    ``confirm`` (by screen rate, then by the mean stop time) are rerun on
    ``rollouts_confirm`` fresh draws.  The screen runs ``horizon_screen`` seconds
    (the seated rollouts come to rest within about 2 s), the confirmation ``HORIZON``.
    ``confirmed`` is a list of
    ``(point, direction, rate, screen_rate)`` best first; ``best`` its first
    ``(point, direction, rate)``.  ``force`` defaults to mass x size / (0.5 s)^2; the
    other arguments are those of ``seat_rate_tip``.
    """
    doc = read(path)
    size = size_of(doc)
    if force is None:
        force = float(doc['part']['mass']) * size / 0.25
    du, df = _uncertainty(doc, pose_uncertainty, friction_uncertainty)
    mu_p = float(doc.get('pusher', {}).get('friction', 0.0) if pusher_friction is None
                 else pusher_friction)
    clear = clearance_of(doc, du)
    lines = [ln for ln in push_lines(doc, tip, points, vertex_directions)
             if not line_blocked(doc, ln[0], ln[1], tip, clear)]

    def rates(cands, lo_draw, hi_draw, draw_seed, horizon):
        poses, mus, factors = _draws(doc, hi_draw, draw_seed, du, df,
                                     pusher_friction_uncertainty)
        jobs = [(p, d, poses[k], mus[k], mu_p * factors[k])
                for p, d in cands for k in range(lo_draw, hi_draw)]
        seated, stop = [], []
        for lo in range(0, len(jobs), batch):
            out = _run_tip(doc, jobs[lo:lo + batch], force, tip, clear, horizon, True,
                           speed=tip_speed)
            seated.append(_judge(doc, out)['seated'])
            stop.append(out['stop'])
        shape = (len(cands), hi_draw - lo_draw)
        return (np.concatenate(seated).reshape(shape).sum(axis=1),
                np.concatenate(stop).reshape(shape).sum(axis=1))

    first = min(prescreen, rollouts_screen)
    wins, stop = rates(lines, 0, first, seed, horizon_screen)
    if first < rollouts_screen and len(lines) > 4 * confirm:
        cut = sorted(wins, reverse=True)[max(4 * confirm, int(keep * len(lines))) - 1]
        kept = [i for i in range(len(lines)) if wins[i] >= cut]
        more_wins, more_stop = rates([lines[i] for i in kept], first, rollouts_screen, seed,
                                     horizon_screen)
        runs = np.full(len(lines), first)
        for j, i in enumerate(kept):
            wins[i] += more_wins[j]
            stop[i] += more_stop[j]
            runs[i] = rollouts_screen
    else:
        runs = np.full(len(lines), first)
    screen, stop = wins / runs, stop / runs
    order = sorted(range(len(lines)), key=lambda i: (-runs[i], -screen[i], stop[i], i))
    order = order[:confirm]
    top = [lines[i] for i in order]
    final, _ = rates(top, 0, rollouts_confirm, seed + 1, HORIZON)
    final = final / rollouts_confirm
    confirmed = sorted(((top[j][0], top[j][1], float(final[j]), float(screen[order[j]]))
                        for j in range(len(top))), key=lambda r: -r[2])
    best = confirmed[0][:3] if confirmed else None
    return best, confirmed
