<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>qcbrl_ros</name>
  <version>0.1.0</version>
  <description>The shared ROS 2 layer: parameter schema, QoS profiles, topic and service names, node entry point, rosbag2 files with the project typestore.</description>
  <maintainer email="qcbrl@example.org">qcbrl developers</maintainer>
  <license>Apache-2.0</license>

  <depend>qcbrl_core</depend>
  <depend>qcbrl_interfaces</depend>

  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- From PyPI, no rosdep key (setup.py install_requires, requirements/base.in):
       mcap, rosbags -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
