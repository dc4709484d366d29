# Robot -> arena, once per cycle on <robot namespace>/operation: the operation A(X, Y) of the state
# the robot's behaviour automaton entered. Mirrored by evoswarm_msgs::Operation.

uint8 MOVE=0
uint8 TURN_LEFT=1
uint8 TURN_RIGHT=2
uint8 STOP=3
uint8 IDLE=4

# Who answers, and for which cycle.
uint32 robot
uint64 cycle
# One of the constants above.
uint8 command
# X: mm for MOVE (at most 4 per cycle), degrees for the turns (at most 10); ignored otherwise.
uint8 parameter
# Y: the additional parameter, ignored by behavioural commands.
uint8 additional
# Encounter selection: the robot broadcast a genome offer in this cycle (its own reproduction
# cycle), so the arena tells the robots in range, in their next perception, to listen for it.
bool offered
