"""Production solver defaults of agsim_aico's ROS interfaces (aico_node, the receding horizon).

``ARM_OPTIONS``: agsim_aico.solver.AICO keywords for arm-gantry plans (damping alpha, the relative
cost and step tolerances that end the sweeps). The thesis reproductions carry their own options in
agsim_aico.experiments.catalogue (equal today); change these here without touching the experiments.
"""
ARM_OPTIONS = dict(alpha=0.8, cost_tol=1e-4, x_tol=1e-3)
