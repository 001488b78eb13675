<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>qcbrl_reasoner</name>
  <version>0.1.0</version>
  <description>ROS 2 reasoner node reasoner_node: a thin adapter around a qcbrl_core agent.</description>
  <maintainer email="qcbrl@example.org">qcbrl developers</maintainer>
  <license>Apache-2.0</license>

  <depend>qcbrl_core</depend>
  <depend>qcbrl_interfaces</depend>
  <depend>qcbrl_ros</depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
