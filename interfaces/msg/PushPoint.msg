# A candidate point and direction at which to push the part so that it seats.
# Vectors in the fixture frame (the frame_id of the enclosing header).

# Point of the part's boundary where the pusher touches it [m], fixture frame.
geometry_msgs/Point position

# Push direction, unit length [-], fixture frame.
geometry_msgs/Vector3 direction

# Index of the part's boundary segment that holds the point.
uint32 segment

# Position along that segment, 0 at its first end and 1 at its second end [-].
float64 tau

# Smallest and largest impulse magnitude along direction that seat the part [N s];
# max_impulse is inf when unbounded.
float64 min_impulse
float64 max_impulse

# Angular margin: how far the push direction may rotate and still seat the part [rad].
float64 angular_margin

# log(max_impulse / min_impulse) [-] (inf when max_impulse is inf).
float64 magnitude_tolerance

# How far the point may move along the boundary and still seat the part [m].
float64 position_tolerance

# Ranking score of the planner; push points are listed best first.
float64 score

# The recommended impulse (px, py [N s], angular impulse about the centre of mass [N m s]),
# fixture frame: a magnitude inside [min_impulse, max_impulse] along the push's wrench.
float64[3] impulse

# Whether the planner checked the push against every solution of the one-step LCP
# (parameter push_region.check_certainty): "unchecked", "certain" (every solution seats
# the part), "ambiguous" (some do not) or "fails".
string certainty

# Impulse magnitudes between which the push seats the part for every LCP solution [N s];
# NaN when unchecked or never certain.
float64 certain_min_impulse
float64 certain_max_impulse

# --- Execution and verification (the PlanVerifiedPushes action fills these; ~/plan,
# ~/plan_result and unverified pushes carry the defaults: execution "hold", force NaN,
# hold_time, success_rate and success_lower NaN, rollouts 0, outcome "", source "region").

# How the robot executes the push: "hold" (press with force along direction and keep
# pressing for hold_time) or "strike" (apply impulse, then let go).
string execution

# Force to hold [N], fixture frame (z is 0): along direction for a hold push; NaN for a
# strike push.
geometry_msgs/Vector3 force

# Time after which the part was seated and at rest in simulation, pushed as above [s];
# NaN when unverified or when it never seated.
float64 hold_time

# Fraction of the verification rollouts (sampled pose and friction errors) in which the
# push seated the part [-]; NaN when unverified.
float64 success_rate

# 95 % Wilson lower bound of success_rate over the rollouts [-]; NaN when unverified.
float64 success_lower

# Number of rollouts the push was verified with (0: unverified; up to twice the goal's
# rollouts for the best few pushes, confirmed on fresh draws).
uint32 rollouts

# Outcome of the rollouts: "" unverified, "seated", else the most frequent failure, e.g.
# "jammed: contacts 1, 2 hold, gap 3 open 4.2 mm" or "left the fixture".
string outcome

# Where the candidate came from: "region" (the one-step pushing region), "boundary",
# "vertex" (a convex corner), "notch" (a concave corner: a tip there touches both edges),
# "flush" (a flat plate along an edge of the part's convex hull when seated) or "straddle"
# (a flat plate whose two corners rest on the part across a concavity when seated; then
# position is the centre of the plate's face when seated, off the boundary).
# With a tip, the tip moves along the line through position along direction, fixed in the
# fixture frame, from clear of the part.
string source
