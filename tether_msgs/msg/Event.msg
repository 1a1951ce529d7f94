# Something that happened during a run, for the log and the operator.

std_msgs/Header header          # stamp = simulation time of the event
uint64 step                     # lock-step at which it was detected
string run_id                   # the run it belongs to (TetherState.run_id); recorders keep their run's
string kind                     # slack, taut, switch, command_timeout, fallback, nonfinite_command, run_complete, ...
string source                   # node or component that raised it
string detail                   # human-readable description
string[] value_names            # names (with units) of the values below
float64[] values
