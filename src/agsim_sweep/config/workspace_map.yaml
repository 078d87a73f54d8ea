# Where in the tank does the arm reach the goal within 5 mm? Each cell is what /aico_node/plan_reach answers
# from the thesis start (the node's defaults: no `aico` block; any field set there makes the map a parameter
# study, and the sweep says so), then the validator's verdict of that plan from the same start, executed in
# the ROS-free simulator (`dynamic: false` for the static verdict alone).
kind: workspace_map
name: tank_workspace_map
seed: 1
goals:
  grid: {x: [0.5, 3.5, 7], y: [-2.7, -1.4, 4], z: [1.15, 1.75, 4]}   # [min, max, count]; z from the water band
planners: [aico]
start: thesis_start
dynamic: true
output: {dir: out/sweep/tank_workspace_map}
