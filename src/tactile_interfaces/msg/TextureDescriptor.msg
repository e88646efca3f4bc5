# Descriptor of one exploration trial.
std_msgs/Header header
uint32 trial_id
float64[] values
# One name per value.
string[] names
# Fingers whose signals were used (ff, mf, rf, lf, th).
string[] fingers
# Ground-truth label; empty when unknown.
string label
# Fraction of the trial's expected frames that never arrived (0 = complete).
float64 missing_fraction
