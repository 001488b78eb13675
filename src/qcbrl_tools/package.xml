<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>qcbrl_tools</name>
  <version>0.1.0</version>
  <description>Tools: bags (record, play, inspect, replay), benchmarks, the HFO experiment, renders, perception tuning.</description>
  <maintainer email="qcbrl@example.org">qcbrl developers</maintainer>
  <license>Apache-2.0</license>

  <depend>qcbrl_bringup</depend>
  <depend>qcbrl_core</depend>
  <depend>qcbrl_interfaces</depend>
  <depend>qcbrl_perception</depend>
  <depend>qcbrl_reasoner</depend>
  <depend>qcbrl_ros</depend>
  <depend>qcbrl_sim</depend>
  <depend>qcbrl_sim_bridge</depend>

  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-psutil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <!-- From PyPI, no rosdep key (setup.py install_requires, requirements/base.in):
       mujoco (rosbags comes with qcbrl_ros) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
