<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>qcbrl_sim_bridge</name>
  <version>0.1.0</version>
  <description>MuJoCo humanoid-soccer world (fast and OP3 humanoid fidelities) and its ROS 2 bridge node sim_bridge_node.</description>
  <maintainer email="qcbrl@example.org">qcbrl developers</maintainer>
  <license>Apache-2.0</license>

  <depend>qcbrl_core</depend>
  <depend>qcbrl_interfaces</depend>
  <depend>qcbrl_ros</depend>
  <depend>qcbrl_sim</depend>

  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- From PyPI, no rosdep key (setup.py install_requires, requirements/base.in):
       mujoco -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
