# All five fingertips of one hand, as Shadow publishes on /rh/tactile (100 Hz).
# Finger order: ff, mf, rf, lf, th.
std_msgs/Header header
Biotac[5] tactiles
