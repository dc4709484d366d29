# Arena -> robot, once per cycle on <robot namespace>/perception: what the robot's body senses.
# Mirrored by evoswarm_msgs::Perception (msgs/src/lib.rs).

# Simulated time of the cycle (cycle x the robot's cycle period, ~11 ms) and the frame of the
# readings: robot_<i>/base_link.
std_msgs/Header header
# The cycle this perception opens (cycles are numbered from 1).
uint64 cycle
# IR sensors 1..7 (index 0 is sensor 1, looking forward), each 0..255.
uint8[7] ir
# Crashes since the last cycle.
uint32 collisions
# Gate passings since the last cycle.
uint32 gate_passings
# Epoch selection, on reproduction cycles: the ids of the robots within reach (the k = 7
# nearest); empty otherwise.
uint32[] neighbours
# Encounter selection: the robots within reach (among the k nearest at the start of the previous
# cycle) that broadcast a genome offer in the previous cycle: this robot hears those offers now.
uint32[] heard
