"""
The pushing region (paper §5): boundary points where one push can seat the part.

One module per step: :mod:`.cones` (the in/out certificates), :mod:`.pieces` (pieces, the
piece cache, the region tree), :mod:`.search` (:func:`compute_push_region`),
:mod:`.arclength` (:class:`ArcLengthTable`), :mod:`.sampling` (the point test and the
sampling baseline). Import from here. The derivations: doc/theory.md (push_region).
"""

from seating_planner.pushing.push_region.arclength import ArcLengthTable
from seating_planner.pushing.push_region.cones import (
    OUT_MARGIN, separated_from_cone, STATUSES, target_cone, TargetCone)
from seating_planner.pushing.push_region.pieces import (
    _piece_levels, MAX_CACHED_LEVEL_PIECES, PushRegionResult, RegionPiece, RegionTree)
from seating_planner.pushing.push_region.sampling import (
    contact_frames, point_passes, point_wrench_rays, sample_push_region, SampledRegion)
from seating_planner.pushing.push_region.search import compute_push_region, MAX_LEVEL

__all__ = ['ArcLengthTable', 'compute_push_region', 'contact_frames', 'MAX_CACHED_LEVEL_PIECES',
           'MAX_LEVEL', 'OUT_MARGIN', 'point_passes', 'point_wrench_rays', 'PushRegionResult',
           'RegionPiece', 'RegionTree', 'sample_push_region', 'SampledRegion',
           'separated_from_cone', 'STATUSES', 'target_cone', 'TargetCone', '_piece_levels']
