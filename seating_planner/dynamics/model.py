"""
The Stewart–Trinkle discrete-time contact model of the paper (§2, eqs 5 and 10–18).

A :class:`Problem` (part, contacts, time step) becomes the paper's matrices with
:func:`build_model`; :class:`Fixel` is a fixture contact point. See doc/theory.md (model).
"""

from dataclasses import dataclass, field
import functools
from typing import Optional, Sequence, Tuple

import numpy as np

# The conversions live in seating_planner.checks; model re-exports them for its
# importers (from seating_planner.dynamics.model import as_scalar, ... keeps working).
from seating_planner.checks import (  # noqa: F401
    as_scalar, as_unit_normal, as_vector, UNIT_TOLERANCE)
from seating_planner.errors import GeometryError, InvalidInputError
from seating_planner.geometry import Boundary, fixel_contacts
from seating_planner.geometry.raycast import trusted_fixel_contacts

PART_KINDS = ('body', 'point')


def rot90(v: np.ndarray) -> np.ndarray:
    """Rotate planar vectors by +90 degrees (counter-clockwise), shape ``(..., 2)``."""
    v = np.asarray(v, dtype=float)
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


@dataclass(frozen=True)
class Part:
    """
    The moving part.

    Parameters
    ----------
    mass : float
        Mass m [kg], > 0.
    inertia : float or None
        Moment of inertia I about the centre of mass [kg m^2], > 0; ``None`` for
        a point part.
    velocity : array_like
        Generalized velocity nu at t_l, shape ``(dof,)``: (vx, vy [m/s],
        omega [rad/s]) for a body, (vx, vy) for a point.
    kind : str
        ``'body'`` or ``'point'``.
    pose : array_like
        Pose of the part frame (origin at the COM) in the fixture frame,
        (x, y [m], theta [rad]); (x, y) is used for a point.  Only needed for
        geometry (boundary and fixels); defaults to zeros.
    boundary : object, optional
        The part's boundary (:class:`seating_planner.geometry.Boundary`) in
        the part frame; optional for the seating set.

    """

    mass: float
    inertia: Optional[float] = 1.0
    velocity: Sequence[float] = (0.0, 0.0, 0.0)
    kind: str = 'body'
    pose: Sequence[float] = (0.0, 0.0, 0.0)
    boundary: object = None

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        if self.kind not in PART_KINDS:
            raise InvalidInputError(
                f'must be one of {", ".join(PART_KINDS)}, got {self.kind!r}', field='part.kind')
        object.__setattr__(
            self, 'mass', as_scalar(self.mass, 'part.mass', minimum=0.0, strict=True))
        if self.kind == 'body':
            object.__setattr__(self, 'inertia', as_scalar(
                self.inertia, 'part.inertia', minimum=0.0, strict=True))
        else:
            if self.inertia is not None:
                raise InvalidInputError('a point part has no inertia', field='part.inertia')
        velocity = self.velocity
        if self.kind == 'point':
            try:
                size = np.size(velocity)
            except (TypeError, ValueError):
                size = None             # ragged: as_vector names the field below
            if size == 3:
                raise InvalidInputError(
                    'a point part has 2 velocity components (vx, vy)', field='part.velocity')
        object.__setattr__(self, 'velocity', as_vector(velocity, self.dof, 'part.velocity'))
        pose = self.pose
        if self.kind == 'point' and pose is not None and np.size(pose) == 2:
            pose = tuple(np.ravel(pose)) + (0.0,)
        object.__setattr__(self, 'pose', as_vector(pose, 3, 'part.pose'))
        if self.kind == 'point' and self.boundary is not None:
            raise InvalidInputError('a point part has no boundary', field='part.boundary')

    @property
    def dof(self) -> int:
        """Return the number of degrees of freedom: 3 for a body, 2 for a point."""
        return 3 if self.kind == 'body' else 2

    @property
    def mass_matrix(self) -> np.ndarray:
        """Return the inertia matrix M of eq (5), shape ``(dof, dof)``."""
        if self.kind == 'body':
            return np.diag([self.mass, self.mass, self.inertia])
        return np.diag([self.mass, self.mass])


@dataclass(frozen=True)
class Contact:
    """
    One intended contact (fixel) at the current configuration, fixture frame.

    Parameters
    ----------
    point : array_like
        r, from the part's centre of mass to the contact point [m], shape ``(2,)``.
    normal : array_like
        Unit normal pointing into the part, shape ``(2,)``.  A normal whose
        length differs from 1 by more than :data:`UNIT_TOLERANCE` is rejected
        (a wrong normal is more likely a mistake than a rounding error); within
        the tolerance it is renormalised.
    gap : float
        Psi, distance between the part and the fixel [m], >= 0.
    friction : float
        Coulomb friction coefficient mu >= 0.
    seated_point : array_like, optional
        r at the seated (goal) configuration, used by the stability cones
        (§3.3).  Defaults to ``point``.

    """

    point: Sequence[float]
    normal: Sequence[float]
    gap: float = 0.0
    friction: float = 0.0
    seated_point: Optional[Sequence[float]] = None
    name: str = field(default='contact', compare=False)

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'point', as_vector(self.point, 2, f'{self.name}.point'))
        object.__setattr__(self, 'normal', as_unit_normal(self.normal, f'{self.name}.normal'))
        object.__setattr__(self, 'gap', as_scalar(self.gap, f'{self.name}.gap', minimum=0.0))
        object.__setattr__(self, 'friction', as_scalar(
            self.friction, f'{self.name}.friction', minimum=0.0))
        seated = self.point if self.seated_point is None else self.seated_point
        object.__setattr__(
            self, 'seated_point', as_vector(seated, 2, f'{self.name}.seated_point'))

    @classmethod
    def _trusted(cls, point: np.ndarray, normal: np.ndarray, gap: float, friction: float,
                 seated_point: np.ndarray, name: str) -> 'Contact':
        """
        Return a contact of values that are already what ``__post_init__`` makes them.

        For :func:`problem_from_fixels`: read-only float ``(2,)`` arrays (the normal
        renormalised by :func:`as_unit_normal`), a finite gap >= 0 and a validated
        friction, from fixels and a ray cast; nothing is checked again.
        """
        contact = object.__new__(cls)
        contact.__dict__.update(point=point, normal=normal, gap=gap, friction=friction,
                                seated_point=seated_point, name=name)
        return contact


@dataclass(frozen=True)
class Problem:
    """
    A part, its intended contacts and the time step h [s].

    Raises
    ------
    InvalidInputError
        h <= 0, or a number of contacts different from the part's degrees of
        freedom (three for a body, two for a point).

    """

    part: Part
    contacts: Tuple[Contact, ...]
    time_step: float = 1.0

    def __post_init__(self) -> None:
        """Validate the fields."""
        object.__setattr__(self, 'contacts', tuple(self.contacts))
        object.__setattr__(self, 'time_step', as_scalar(
            self.time_step, 'time_step', minimum=0.0, strict=True))
        dof = self.part.dof
        if len(self.contacts) != dof:
            raise InvalidInputError(
                f'a {self.part.kind} part has {dof} degrees of freedom and needs exactly {dof} '
                f'contacts (a maximal independent set), got {len(self.contacts)}',
                field='contacts')
        for contact in self.contacts:
            if not isinstance(contact, Contact):
                raise InvalidInputError('expected Contact objects', field='contacts')

    @property
    def n_contacts(self) -> int:
        """Return the number of contacts n_c."""
        return len(self.contacts)

    def with_gaps(self, gaps: Sequence[float], velocity: Optional[Sequence[float]] = None
                  ) -> 'Problem':
        """Return a copy with other gaps (and optionally another velocity)."""
        contacts = tuple(
            Contact(c.point, c.normal, float(g), c.friction, c.seated_point, c.name)
            for c, g in zip(self.contacts, gaps))
        part = self.part
        if velocity is not None:
            part = Part(part.mass, part.inertia, velocity, part.kind, part.pose, part.boundary)
        return Problem(part, contacts, self.time_step)


def contact_jacobians(points: np.ndarray, normals: np.ndarray, dof: int
                      ) -> Tuple[np.ndarray, np.ndarray]:
    r"""
    Return the normal and tangential wrench matrices of eq (5).

    .. math::

        W_n = \begin{bmatrix} \cdots & \hat n_i & \cdots \\
                              \cdots & r_i \otimes \hat n_i & \cdots \end{bmatrix},\qquad
        W_t = \begin{bmatrix} \cdots & \hat t_i & \cdots \\
                              \cdots & r_i \otimes \hat t_i & \cdots \end{bmatrix}

    with :math:`\hat t_i` the normal rotated by +90 degrees.

    Parameters
    ----------
    points : numpy.ndarray
        Contact points r_i, shape ``(n_c, 2)``.
    normals : numpy.ndarray
        Unit inward normals, shape ``(n_c, 2)``.
    dof : int
        3 (body: the moment row is included) or 2 (point).

    Returns
    -------
    W_n, W_t : numpy.ndarray
        Each of shape ``(dof, n_c)``.

    """
    points = np.asarray(points, dtype=float)
    normals = np.asarray(normals, dtype=float)
    if dof != 3:
        return normals.T.copy(), rot90(normals).T.copy()
    # Column-major, as stacked rows of transposes: BLAS products such as W_n^T nu
    # depend on the layout in their last bits.  The rows are filled in place.
    nc = len(normals)
    w_n = np.empty((3, nc), order='F')
    w_t = np.empty((3, nc), order='F')
    w_n[:2] = normals.T
    w_t[0] = -normals[:, 1]                     # rot90(normals)
    w_t[1] = normals[:, 0]
    _moment_row(points, w_n)
    _moment_row(points, w_t)
    return w_n, w_t


def _moment_row(points: np.ndarray, w_mat: np.ndarray) -> None:
    """
    Fill row 2 of a ``(3, n_c)`` wrench matrix with ``cross2(points, directions)``.

    The directions are its rows 0 and 1; the products and the difference of
    :func:`~seating_planner.geometry.cross2`, into the row.
    """
    np.subtract(points[:, 0] * w_mat[1], points[:, 1] * w_mat[0], out=w_mat[2])


@dataclass(frozen=True)
class DiscreteModel:
    r"""
    The matrices of the discrete-time model (eqs 5, 10–18).

    The LCP of eq (16) is :math:`w = B z + b`, :math:`0 \le w \perp z \ge 0`, with

    .. math::

        w = \begin{bmatrix}\rho_n\\ \rho_f\\ \sigma\end{bmatrix},\quad
        z = \begin{bmatrix}p_n\\ p_f\\ s\end{bmatrix},\quad
        B = \begin{bmatrix}
            W_n^T M^{-1} W_n & W_n^T M^{-1} W_f & 0\\
            W_f^T M^{-1} W_n & W_f^T M^{-1} W_f & E\\
            U & -E^T & 0\end{bmatrix},\quad
        b = P p_{ext} + a,

    .. math::

        P = \begin{bmatrix} W_n^T M^{-1}\\ W_f^T M^{-1}\\ 0\end{bmatrix},\quad
        a = \begin{bmatrix} W_n^T \nu^\ell + \Psi^\ell / h\\ W_f^T \nu^\ell\\ 0\end{bmatrix}.

    Attributes
    ----------
    M, M_inv : numpy.ndarray
        ``(dof, dof)``.
    W_n, W_t : numpy.ndarray
        ``(dof, n_c)``.
    W_f : numpy.ndarray
        ``(dof, 2 n_c)``, columns ``[W_t,i, -W_t,i]`` per contact (eq 14).
    E : numpy.ndarray
        ``(2 n_c, n_c)``, block diagonal of ``e = (1, 1)``.
    U : numpy.ndarray
        ``(n_c, n_c)``, diag(mu).
    B : numpy.ndarray
        ``(4 n_c, 4 n_c)`` (eq 17).
    P : numpy.ndarray
        ``(4 n_c, dof)``.
    a : numpy.ndarray
        ``(4 n_c,)``.
    psi : numpy.ndarray
        Gaps ``(n_c,)``.
    nu : numpy.ndarray
        Velocity at t_l, ``(dof,)``.
    h : float
        Time step.

    """

    M: np.ndarray
    M_inv: np.ndarray
    W_n: np.ndarray
    W_t: np.ndarray
    W_f: np.ndarray
    E: np.ndarray
    U: np.ndarray
    B: np.ndarray
    P: np.ndarray
    a: np.ndarray
    psi: np.ndarray
    nu: np.ndarray
    h: float
    mu: np.ndarray

    @property
    def n_contacts(self) -> int:
        """Return the number of contacts n_c."""
        return self.W_n.shape[1]

    @property
    def dof(self) -> int:
        """Return the degrees of freedom of the part."""
        return self.W_n.shape[0]

    def b(self, p_ext: np.ndarray) -> np.ndarray:
        """Return the LCP vector of eq (18), :math:`b = P p_{ext} + a`, shape ``(4 n_c,)``."""
        return self.P @ np.asarray(p_ext, dtype=float) + self.a


def build_model(problem: Problem) -> DiscreteModel:
    """
    Build the discrete-time model of eqs (5), (10)–(18) for ``problem``.

    Parameters
    ----------
    problem : Problem
        Part, contacts (at the current configuration) and time step.

    Returns
    -------
    DiscreteModel

    """
    part = problem.part
    contacts = problem.contacts
    nc, dof = len(contacts), part.dof
    points = np.array([c.point for c in contacts])
    normals = np.array([c.normal for c in contacts])
    w_n, w_t = contact_jacobians(points, normals, dof)
    w_f = np.empty((dof, 2 * nc))
    w_f[:, 0::2] = w_t
    w_f[:, 1::2] = -w_t
    e_mat, minus_e_t = _friction_blocks(nc)
    mu = np.array([c.friction for c in contacts])
    m_mat, m_inv = _mass_matrices(part.mass, part.inertia if dof == 3 else None)
    h = problem.time_step
    psi = np.array([c.gap for c in contacts])
    nu = np.array(part.velocity)
    # G = [W_n W_f]: the top-left blocks of B are G^T M^-1 G, the top of P is G^T M^-1.
    g_mat = np.empty((dof, 3 * nc))                  # [W_n W_f], as np.hstack makes it
    g_mat[:, :nc] = w_n
    g_mat[:, nc:] = w_f
    g_m_inv = g_mat.T @ m_inv
    n3 = 3 * nc
    b_mat = np.zeros((4 * nc, 4 * nc))
    b_mat[:n3, :n3] = g_m_inv @ g_mat
    b_mat[nc:n3, n3:] = e_mat
    u_mat = np.diag(mu)
    b_mat[n3:, :nc] = u_mat
    b_mat[n3:, nc:n3] = minus_e_t
    p_mat = np.zeros((4 * nc, dof))
    p_mat[:n3] = g_m_inv
    a_vec = np.zeros(4 * nc)
    a_vec[:nc] = w_n.T @ nu + psi / h
    a_vec[nc:n3] = w_f.T @ nu
    arrays = [w_n, w_t, w_f, u_mat, b_mat, p_mat, a_vec, psi, nu, mu]
    for arr in arrays:
        arr.setflags(write=False)
    return DiscreteModel(M=m_mat, M_inv=m_inv, W_n=w_n, W_t=w_t, W_f=w_f, E=e_mat, U=u_mat,
                         B=b_mat, P=p_mat, a=a_vec, psi=psi, nu=nu, h=h, mu=mu)


@functools.lru_cache(maxsize=8)
def _friction_blocks(nc: int) -> Tuple[np.ndarray, np.ndarray]:
    """Return E (eq 14: ``(2 n_c, n_c)``, block diagonal of ``e = (1, 1)``) and -E^T, read-only."""
    e_mat = np.kron(np.eye(nc), np.ones((2, 1)))
    minus_e_t = -e_mat.T
    for arr in (e_mat, minus_e_t):
        arr.setflags(write=False)
    return e_mat, minus_e_t


@functools.lru_cache(maxsize=64)
def _mass_matrices(mass: float, inertia: Optional[float]) -> Tuple[np.ndarray, np.ndarray]:
    """Return M of eq (5) and its inverse, read-only (``inertia`` None: a point part)."""
    m_mat = np.diag([mass, mass] if inertia is None else [mass, mass, inertia])
    m_inv = np.diag(1.0 / np.diag(m_mat))
    for arr in (m_mat, m_inv):
        arr.setflags(write=False)
    return m_mat, m_inv


@dataclass(frozen=True)
class Fixel:
    """
    A point of the fixture, fixture frame.

    Parameters
    ----------
    position : array_like
        ``(2,)`` [m].
    normal : array_like
        ``(2,)`` unit normal pointing into the part (renormalised within
        :data:`UNIT_TOLERANCE`, rejected otherwise).
    friction : float
        Coulomb friction coefficient between fixel and part, >= 0.

    """

    position: Sequence[float]
    normal: Sequence[float]
    friction: float = 0.0
    name: str = field(default='fixel', compare=False)

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(
            self, 'position', as_vector(self.position, 2, f'{self.name}.position'))
        object.__setattr__(self, 'normal', as_unit_normal(self.normal, f'{self.name}.normal'))
        object.__setattr__(self, 'friction', as_scalar(
            self.friction, f'{self.name}.friction', minimum=0.0))


def problem_from_fixels(part: Part, fixels: Sequence[Fixel], time_step: float) -> Problem:
    """
    Contacts from fixels and the part's boundary at its pose.

    The gap of fixel i is the distance from the fixel along its normal to the
    part boundary placed at ``part.pose``; the contact point is where that ray
    meets the boundary (r is measured from the centre of mass, fixture frame),
    and the contact normal is the fixel's normal.  The seated contact point
    (for the stability cones) is the same ray's hit with the part at the goal
    pose (0, 0, 0).

    Parameters
    ----------
    part : Part
        With a boundary.
    fixels : sequence of Fixel
        As many as the part has degrees of freedom.
    time_step : float
        h [s].

    Returns
    -------
    Problem

    Raises
    ------
    GeometryError
        A ray misses the part, or the part already penetrates a fixel.

    """
    if part.boundary is None:
        raise GeometryError('fixels need the part boundary', field='part.boundary')
    fixels = tuple(fixels)
    if not fixels:
        raise InvalidInputError('no fixels given', field='fixels')
    positions = np.array([f.position for f in fixels])
    normals = np.array([f.normal for f in fixels])
    # Fixels are validated (finite positions, unit normals): the ray cast trusts them.
    points, gaps = trusted_fixel_contacts(part.boundary, part.pose, positions, normals)
    seated, contact_normals = _fixture_contacts(
        part.boundary, positions.tobytes(), normals.tobytes())
    points.setflags(write=False)
    contacts = tuple(
        Contact._trusted(points[i], contact_normals[i], gaps[i], fixels[i].friction,
                         seated[i], f'fixels[{i}]')
        for i in range(len(fixels)))
    return Problem(part, contacts, time_step)


@functools.lru_cache(maxsize=64)
def _fixture_contacts(boundary: 'Boundary', positions: bytes, normals: bytes
                      ) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the fixels' seated contact points and their contact normals, read-only ``(k, 2)``.

    The seated points are the fixels' ray hits with the part at the goal pose;
    the contact normals are the fixel normals through :func:`as_unit_normal`, as
    the :class:`Contact` constructor would make them.  Both depend on the fixture
    and the boundary only, not on the current pose, so a node replanning every
    new pose computes them once per fixture (memoised on the values: the boundary
    hashes its points, the fixel arrays are passed as bytes).
    """
    pos = np.frombuffer(positions, dtype=float).reshape(-1, 2)
    nrm = np.frombuffer(normals, dtype=float).reshape(-1, 2)
    seated = np.array(fixel_contacts(boundary, np.zeros(3), pos, nrm).r)
    unit = np.array([as_unit_normal(n, 'fixels.normal') for n in nrm]).reshape(-1, 2)
    for arr in (seated, unit):
        arr.setflags(write=False)
    return seated, unit
