<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tether_control</name>
  <version>0.1.0</version>
  <description>TetherSim controller nodes (Lyapunov tension and thrust law of Abel 2006) for space tethers (installed from the tethersim Python distribution).</description>
  <maintainer email="tethersim@example.org">TetherSim developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tether_msgs</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
