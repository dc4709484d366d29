# Driver -> robot, on <robot namespace>/events (link = "standard"): what the body's bumpers and
# the field's gate detector saw, sent when something happened. Mirrored by
# evoswarm_msgs::BodyEvents (msgs/src/lib.rs).

# When it happened (the driver's clock; the simulated arena's: cycle x cycle period) and the
# frame of the body: robot_<i>/base_link.
std_msgs/Header header
# Crashes since the last events message.
uint32 collisions
# Gate passings since the last events message.
uint32 gate_passings
