# Where in the tank does the arm reach the goal within 5 mm? AICO plans from the thesis start,
# executed in the ROS-free simulator loop and checked by the validator's static checks.
kind: workspace_map
name: tank_workspace_map
seed: 1
goals:
  grid: {x: [0.5, 3.5, 7], y: [-2.7, -1.4, 4], z: [1.15, 1.75, 4]}   # [min, max, count]; z from the water band
planners: [aico]
aico: {T: 60, h: 0.1, H: 1.0, rho_path: 1.0e-3, rho_final: 1.0e+3}
start: thesis_start
tolerance: 0.005        # m: success = plan valid and executed EE within this of the goal
output: {dir: out/sweep/tank_workspace_map}
