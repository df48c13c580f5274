"""
The contact dynamics: the paper's discrete-time model and its two simulators.

:mod:`.model` (parts, contacts, fixels and the Stewart–Trinkle matrices, paper §2),
:mod:`.lcp` (Lemke's method) and :mod:`.lcp_solutions` (every solution of a small
LCP); :mod:`.one_step` is the paper's one-step model as a simulator (one LCP per
push) and :mod:`.rigid_multistep` the same rigid model resolved in sub-steps with the
contacts recomputed from the geometry.  May import the base (``errors``, ``checks``,
``geometry``) only.
"""
