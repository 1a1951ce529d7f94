# Actuator command answering one state step (REP 103: SI units).
# Published by a controller on /tether/command/<controller>, and by the switch on /tether/command.

std_msgs/Header header          # stamp = simulation time of the state it answers
uint64 step                     # the TetherState step this command answers
string run_id                   # TetherState.run_id of that state (other runs' commands are dropped)
string controller               # name of the controller that computed it
string mode                     # controller phase or mode, e.g. "retrieve"
string[] channel_names          # e.g. ["tension_N", "thrust_out_of_plane_N"]
float64[] values                # SI, per channel
bool[] saturated                # true where the value was clipped to its limit
