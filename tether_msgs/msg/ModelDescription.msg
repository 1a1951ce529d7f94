# What a run integrates, for controllers and logs (REP 103: SI units). Published once per run by
# the simulator on /tether/model, reliable and transient-local: a node that starts late, or a
# recorder, still gets it. A controller reads the model's operating point and limits here
# instead of hard-coding them.

std_msgs/Header header          # stamp = simulation time of step 0
string run_id                   # TetherState.run_id of the run it describes
string model                    # TetherState.model

# Per generalized coordinate (TetherState.coordinate_names, q and q_dot in this order).
string[] coordinate_names
string[] coordinate_units       # unit of q: "m", "rad"
string[] rate_names             # what q_dot holds, e.g. "theta_dot"; a body rate where q is a rotation vector
string[] rate_units             # unit of q_dot: "m/s", "rad/s"

# Per input channel (TetherState.input_names; the names carry their units).
string[] input_names
float64[] input_min             # the actuator's range, SI; -inf / inf where it has none
float64[] input_max

string[] tether_names
string[] output_names           # TetherState.output_names (names carry their units)

# The operating point the model's controllers are designed about, where the model has one
# (an equilibrium); empty arrays where it has none. u is in input_names order.
string operating_point          # what it is, e.g. "stationkeeping equilibrium (theta_eq, T_eq)"
float64[] operating_point_q
float64[] operating_point_q_dot
float64[] operating_point_u
string[] operating_point_value_names  # named values of it, units in the names ("tension_eq_N")
float64[] operating_point_values
