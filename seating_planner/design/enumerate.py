"""
Fixel sets on the admissible sites, and the rank test that needs no solver.

Every ``k``-subset of the sites is a candidate fixture (``k`` = ``design.fixels``), in
lexicographic order of site indices (its position in that order is its ``fixture`` id,
which makes every later stage's order, and so the result, deterministic).  A set whose
contact normal wrenches ``(n, r x n)`` (about the centre of mass, the part at the goal)
span fewer than 3 dimensions cannot locate the part: the one-step model has no seating
set for it (``degenerate``; e.g. three pins on one straight edge).  The others go on to
the one-step model.
"""

from itertools import combinations
import math
from typing import Iterator, Sequence, Tuple

import numpy as np

#: Smallest singular value (relative) of the normal wrenches of a set that locates the part.
RANK_TOLERANCE = 1e-6


def count_sets(n_sites: int, k: int) -> int:
    """Return how many fixel sets ``k`` of ``n_sites`` sites give."""
    return math.comb(n_sites, k) if n_sites >= k else 0


def fixel_sets(n_sites: int, k: int) -> Iterator[Tuple[int, ...]]:
    """Yield the ``k``-subsets of ``range(n_sites)`` in lexicographic order."""
    return combinations(range(n_sites), k)


def normal_wrenches(sites: Sequence, scale: float) -> np.ndarray:
    """Return the ``(3, k)`` unit normal wrenches of ``sites``, moments divided by ``scale``."""
    cols = []
    for site in sites:
        n = np.asarray(site.normal, dtype=float)
        r = np.asarray(site.contact, dtype=float) / scale
        cols.append([n[0], n[1], r[0] * n[1] - r[1] * n[0]])
    return np.array(cols, dtype=float).T


def locates(sites: Sequence, scale: float) -> bool:
    """Return whether the sites' normal wrenches span the plane's wrench space."""
    w = normal_wrenches(sites, scale)
    return bool(np.linalg.svd(w, compute_uv=False)[-1] > RANK_TOLERANCE * math.sqrt(len(sites)))


def overlapping(sites: Sequence) -> bool:
    """Return whether two of the sites' pins overlap (centres closer than their radii)."""
    for i in range(len(sites)):
        for j in range(i + 1, len(sites)):
            gap = math.dist(sites[i].hole, sites[j].hole)
            if gap < sites[i].radius + sites[j].radius:
                return True
    return False
