"""The small base that the simulator (`tether_sim`) and the controllers (`tether_control`) share.

Neither of those packages imports the other: both depend on this base and on the wire
contract (`tether_msgs_py`). Here live the errors, the validation rules, the model and
controller protocols, the registry that names every model and controller by import path,
the description of a run's wiring, and the plumbing every ROS 2 node uses.
"""
