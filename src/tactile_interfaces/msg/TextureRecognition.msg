# The learner's answer for one descriptor.
std_msgs/Header header
uint32 trial_id
string label
string[] classes
float64[] scores
float64 confidence
# True when no class scores above the unknown threshold.
bool unknown
# Ground-truth label copied from the descriptor (empty when unknown).
string true_label
