<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trum_ros</name>
  <version>0.1.0</version>
  <description>Virtual travelling-wave ultrasonic motor (TRUM) HDD actuator: thesis model, real-time ROS 2 node, MCAP logs</description>
  <maintainer email="dev@trum-ros.local">trum_ros developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS 2 client library and message packages used by the nodes. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Python libraries of the ROS-free physics core and the tools. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!--
    numba (JIT for the model's inner loops), mcap / mcap-ros2-support
    (MCAP log writing and reading), rosbags (the Jazzy message definitions the
    logs embed), dask (parallel sweeps) and control (python-control: the servo
    benchmark's plant and controllers) have no well-known rosdep keys.  They are
    not declared here so that `rosdep install` does not fail; instead they
    are installed by pip from requirements.txt (setup.py reads that file as
    install_requires, and tools/setup.sh runs `pip install -e '.[test,ros]'`).
    In a plain ROS 2 workspace run:  pip install -r requirements.txt
  -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
