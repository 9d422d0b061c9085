<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>panda_sim_bridge</name>
  <version>0.1.0</version>
  <description>Simulated Franka Emika Panda: the paper's tasks, the trajectory executor (run, stop, resume, watchdog) and a 1 kHz joint position controller, with the node.</description>
  <maintainer email="maintainers@ssm-cell.invalid">SSM cell maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ssm_interfaces</exec_depend>
  <exec_depend>ssm_common</exec_depend>  <!-- the shared ROS I/O layer: node parameters, node shell, CDR, ROS time -->
  <exec_depend>ssm_supervisor</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
