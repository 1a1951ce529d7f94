# State of a tether system at one lock-step of the simulator (REP 103: SI units).
# Published by the simulator on /tether/state; one message per control step.

std_msgs/Header header          # stamp = simulation time of this state
uint64 step                     # lock-step counter, 0 for the initial state
string run_id                   # the run's unguessable id: a command answering this state copies it
string model                    # model name, e.g. "dumbbell3d"

# Generalized coordinates and their rates, in the model's order.
string[] coordinate_names       # e.g. ["theta", "phi", "r"]
float64[] q                     # rad or m, per coordinate
float64[] q_dot                 # rad/s or m/s, per coordinate

# One entry per tether segment.
string[] tether_names
float64[] tension               # N, >= 0 (0 when slack)
float64[] length                # m, stretched length (end-to-end distance)
float64[] unstretched_length    # m, reeled-out natural length
float64[] length_rate           # m/s, rate of the stretched length

# Orbit of the system's reference point (the base satellite or the mass centre).
float64 orbit_radius            # m
float64 true_anomaly            # rad
float64 semi_major_axis         # m
float64 eccentricity            # 1

float64 energy                  # J, the model's energy-like integral (see the model's docs)
float64 angular_momentum        # kg m^2/s, the model's angular-momentum-like quantity

# Model-specific extras, names carry their units (e.g. "orbit_rate_rad_s").
string[] output_names
float64[] outputs

# The model's actuator channels (SI units in the names): exactly what an ActuatorCommand
# answering this state must carry in channel_names (any order). Added so a controller can
# discover what to send from the state alone.
string[] input_names

# The input integrated over the control period that ended at this state, in input_names order
# (zeros at step 0): what the sim took, after its gate, so a log can be re-integrated.
float64[] applied_inputs

# The step whose command was integrated over that period (its input is applied_inputs): k-1 in
# lock-step; in free run the latest answer's step, which may be older. -1 at step 0 and where no
# command's input was (a fallback, the zero input before the first command).
int64 applied_command_step
