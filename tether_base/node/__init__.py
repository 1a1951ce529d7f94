"""The ROS 2 node runtime every TetherSim node shares: a node's session and main, its run spec
from its parameters (`spec.run_spec_of`), parameter declaration with errors that name the
parameter, the hot loop over rclpy's wait set, the run peer's side of the handshake, and who
published a message. The rest of tether_base is the contract and imports none of this.
"""
