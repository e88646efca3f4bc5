# One BioTac frame, field for field the Shadow Robot sr_robot_msgs/Biotac layout.
# pac0/pac1 are the first two PAC samples of the frame; pac holds all samples of
# the frame (22 for the original BioTac at 100 Hz frames). All values are ADC counts.
int16 pac0
int16 pac1
int16[] pac
int16 pdc
int16 tac
int16 tdc
int16[] electrodes
