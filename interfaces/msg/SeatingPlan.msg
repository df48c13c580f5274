# The result of one seating plan (published by the node; also the content of a
# PlanSeating response).
# header.stamp: the stamp of the part pose that the plan was computed from.
# header.frame_id: the fixture frame in which every vector below is expressed.
std_msgs/Header header

# Outcome: the same values as PlanSeating's response (STATUS_* below).
uint8 STATUS_OK=0
uint8 STATUS_NO_INPUT=1
uint8 STATUS_INVALID_INPUT=2
uint8 STATUS_DEGENERATE_FIXTURE=3
uint8 STATUS_NO_PUSH_REGION=4
uint8 STATUS_STALE_INPUT=5
# Verification ran (action PlanVerifiedPushes) and the best push does not seat in at
# least 90 % of its rollouts with a success lower bound of 0.5; push_points are still
# listed, best first.
uint8 STATUS_NO_ROBUST_PUSH=6
uint8 STATUS_INTERNAL_ERROR=255
uint8 status

# Human-readable detail of status (empty when OK, unless the time budget was reached
# or the plan was verified: then it sums up the verification).
string message

# True when the planning time budget (parameter push_region.time_budget) ran out:
# the push region may then have partial pieces longer than the resolution, and push
# points not checked by then are unchecked; message says how far planning got.
bool time_budget_reached

# True when the push points were verified in time-resolved simulation (only the
# PlanVerifiedPushes action verifies; ~/plan and ~/plan_result never do).
bool verified

# Impulses that seat the part, and the subset that seats it stably.
ImpulseSet seating_set
ImpulseSet stable_seating_set

# Seating impulse of least magnitude, (px [N s], py [N s], L [N m s]), fixture frame.
float64[3] min_effort_impulse

# Push points, best first.
PushPoint[] push_points

# Push region over the part's boundary as parallel arrays, one entry per piece:
# segment region_segment[i] from tau = region_tau0[i] to region_tau1[i] (0..1 along
# the segment) has status region_status[i] (REGION_*).
uint8 REGION_OUT=0
uint8 REGION_IN=1
uint8 REGION_PARTIAL=2
uint32[] region_segment
float64[] region_tau0
float64[] region_tau1
uint8[] region_status

# Wall-clock time spent planning [s].
float64 planning_time
