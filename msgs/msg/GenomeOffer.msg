# Robot -> neighbours at a reproduction epoch: a robot's genome as it offers it for selection.
# Mirrored by evoswarm_msgs::GenomeOffer.

uint32 robot
# The sender's own cycle in which it made the offer (its reproduction cycle). With epoch
# selection every robot offers at the same cycles, so the cycle names the epoch.
uint64 cycle
# The onboard fitness estimate that selection compares.
float64 fitness
# The behavioural gene and the translator gene (byte sequences).
uint8[] behaviour_gene
uint8[] translator_gene
# The translator automaton (MAPT) in the text form of docs/MODEL.md: in the flexible GPM it is
# state, not a function of the translator gene, so it travels with the offer.
string translator
# The behaviour automaton (MARB) in the text form.
string behaviour
