<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ssm_common</name>
  <version>0.1.0</version>
  <description>The cell's shared ROS I/O layer, the bottom package: node parameters (typed dataclasses, packaged defaults, exit 2 naming a bad parameter), the node shell, ROS time, CDR helpers and pre-serialised messages, message definitions, real-time priorities for the DDS threads.</description>
  <maintainer email="maintainers@ssm-cell.invalid">SSM cell maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>  <!-- node_main, node_params.declare_parameters only -->
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>trajectory_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
