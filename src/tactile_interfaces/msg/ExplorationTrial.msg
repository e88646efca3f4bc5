# Start or end of one exploration trial (two fingers slide while three hold).
uint8 PHASE_START=0
uint8 PHASE_END=1

std_msgs/Header header
uint32 trial_id
uint8 phase
# Ground-truth object name; empty when unknown or withheld.
string object_name
# Finger names (ff, mf, rf, lf, th).
string[] sliding_fingers
string[] holding_fingers
