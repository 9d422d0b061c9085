<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ssm_bringup</name>
  <version>0.1.0</version>
  <description>Launch file, the launcher used without ros2 launch, parameter files per approach, and the batch study.</description>
  <maintainer email="maintainers@ssm-cell.invalid">SSM cell maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ssm_supervisor</exec_depend>
  <exec_depend>human_tracker</exec_depend>
  <exec_depend>panda_sim_bridge</exec_depend>
  <exec_depend>fluency_logger</exec_depend>
  <exec_depend>ssm_common</exec_depend>
  <exec_depend>ssm_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
