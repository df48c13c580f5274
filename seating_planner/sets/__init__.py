"""
The impulse sets of a fixture: which impulses seat the part (paper §3–4).

:mod:`.seating_set` (the seating set and the stable seating sets, the least-effort
impulse), :mod:`.polyhedra` (cones in H- and V-representation) with :mod:`.rows`
(row operations on small matrices), :mod:`.wrench_bounds` (the wrench cones of a
boundary piece) and :mod:`.nonuniqueness` (impulses that seat for every solution of
the LCP).  May import the base and :mod:`seating_planner.dynamics`.
"""
