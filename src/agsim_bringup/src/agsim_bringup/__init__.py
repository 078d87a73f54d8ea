"""agsim_bringup: the demo orchestrator (rosmaster, simulator, planners, rosbag, offscreen RViz, plots, report)."""
