<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>qcbrl_core</name>
  <version>0.1.0</version>
  <description>Qualitative Case-Based Reasoning and Learning as a pure Python library: EOPRA,
    conceptual neighbourhood diagrams, the CBR cycle, SARSA(lambda) and Q-learning problem solvers,
    agents, domains and experiments. Never imports rclpy or mujoco.</description>
  <maintainer email="qcbrl@example.org">qcbrl developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
