<?xml version="1.0"?>
<package format="3">
  <name>agsim_sweep</name>
  <version>0.1.0</version>
  <description>Sweeps at scale on Dask distributed: workspace maps (AICO plan, ROS-free simulation, validation),
    Monte-Carlo plan checks and AICO parameter sweeps, on a LocalCluster or an existing Dask cluster; a
    resumable per-job table, heat maps, histograms and an HTML page.</description>
  <maintainer email="agsim@example.com">agsim developers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>agsim_description</exec_depend>
  <exec_depend>agsim_sim</exec_depend>
  <exec_depend>agsim_aico</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-dask</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>rospkg</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>agsim_msgs</test_depend>
</package>
