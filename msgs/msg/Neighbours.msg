# Driver -> robot, on <robot namespace>/neighbours (link = "standard"): who is within this robot's
# communication range now, nearest first (the simulated arena: the k = 7 nearest robots that are
# answering). The simulated arena sends it on reproduction cycles (epoch selection) or every cycle
# (encounter selection). Mirrored by evoswarm_msgs::Neighbours (msgs/src/lib.rs).

# When the range was measured, and the frame of the body: robot_<i>/base_link.
std_msgs/Header header
# Robot ids, nearest first.
uint32[] robots
