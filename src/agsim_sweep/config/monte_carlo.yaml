# Does this plan still pass with +-20 % gains, up to 2 kg at the tool, joint friction, a start offset and
# up to 50 ms of late start? The plan file is read as `rosrun agsim_sim validate` reads it.
kind: monte_carlo
name: plan_monte_carlo
seed: 7
plan: plan.yaml          # relative to this file; make one: python3 -m agsim_sweep.plans plan.yaml
runs: 200
perturb:
  gains: 0.2             # each p, i, d gain scaled by U(0.8, 1.2), per joint
  payload: [0.0, 2.0]    # kg added to the tool link
  friction: [0.0, 0.01]  # Coulomb friction per joint, as a fraction of its effort limit
  start_offset: 0.005    # rad or m, U(-x, x) per joint
  start_delay: [0.0, 0.05]  # s
tolerance: {final: 0.005, path: 0.05}   # m: final EE error and max EE tracking error
output: {dir: out/sweep/plan_monte_carlo}
