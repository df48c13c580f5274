"""
Where to push: the push region of the boundary and the ranked push points (paper §5).

:mod:`.push_region` (the boundary split into pieces that are in, out or partial),
:mod:`.ranking` (push points and their margins), :mod:`.candidates` and
:mod:`.plate_candidates` (pushes over the whole boundary, at vertices and for a flat
plate, for the verified plan).  May import the base, :mod:`seating_planner.dynamics`
and :mod:`seating_planner.sets`.
"""
