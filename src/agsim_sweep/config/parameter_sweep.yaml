# Which H and rho give the least gantry travel over a goal set?
kind: parameter_sweep
name: aico_parameters
seed: 3
goals:
  box: {lo: [0.8, -2.6, 1.2], hi: [3.3, -1.5, 1.7], count: 20}
grid:
  H: [1.0, [10, 5, 1, 1, 1, 1, 1, 1, 1]]
  rho_final: [1.0e+2, 1.0e+3]
  T: [60]
  h: [0.1]
execute: false
output: {dir: out/sweep/aico_parameters}
