# Robot -> arena and any monitor, on <robot namespace>/status: what the robot reports of itself,
# every record interval, at the last cycle, and (with tracing on) every cycle.
# Mirrored by evoswarm_msgs::RobotStatus.

uint32 robot
# The cycle at whose end this status was taken.
uint64 cycle
# The onboard fitness estimate.
float64 fitness
# The sum over cycles 1..cycle of the fitness at the end of each cycle (the run's mean fitness is
# the mean of these over robots, divided by the cycles).
float64 fitness_sum
# The fitness by cause (robot_node::fitness::Books), in this order: the snapshots' gate bonus,
# collision penalties and non-moving punishment, evaporation, reproduction (adoptions and the
# memory genome coming back), and the resets of fitness measured afresh after a mutation. Each is
# the sum since the start of the changes that rule made; together they sum to `fitness`.
float64[6] books
# The sum over cycles 1..cycle of the fitness by origin at the end of each cycle, term by term (the
# same order; each term halving at every evaporation, so the fourth, evaporation, is 0): together
# they sum to `fitness_sum`, so they split the run's mean fitness by cause.
float64[6] books_sum
# Sizes of the behaviour automaton (MARB) and of the translator automaton (MAPT).
uint32 states
uint32 transitions
uint32 translator_states
# The behaviour automaton's current state; -1 when it has none (empty automaton, or just changed).
int16 state
# Whether the behaviour automaton senses: some state reachable from its initial state has two or
# more possible next states depending on the sensor values (robot_node::analysis, exact).
bool senses
# Counters since the start (robot_node::BrainStats).
uint64 behaviour_mutations
uint64 behaviour_changes
uint64 translator_mutations
uint64 translator_changes
uint64 translator_undone
uint64 translator_unstable
uint64 translator_decodings
uint64 adoptions
uint64 recombinations
uint64 memory_restores
uint64 cycles_stood_still
# Messages this robot received malformed (undecodable, or naming an unparsable automaton) and dropped.
uint64 dropped_messages
# Neighbour offers that this robot was told of but that did not arrive in time, so far.
uint64 offers_missed
# Genome offers this robot's process received since it started, its own excluded: its neighbours'
# with relayed offers (distributed.offers = "relayed"), every other robot's with shared ones.
uint64 offers_heard
# How many times this robot's process came back from its state file (restarts after it died).
uint32 restarts
# True while the robot waits for its first perception after it started or resumed (the start
# handshake): `cycle` is then the cycle it continues after (0 at the start of a run).
bool handshake
# The other robots whose genome-offer endpoints this robot has matched both ways (discovery).
uint32 peers
# The genome now: both genes, and both automata in the text form of docs/MODEL.md.
uint8[] behaviour_gene
uint8[] translator_gene
string behaviour
string translator
# The newest adoption, the lineage a viewer follows: the reproduction cycle in which this robot
# took another's genome (0: none yet) and that robot's id.
uint64 adopted_cycle
uint32 adopted_from
