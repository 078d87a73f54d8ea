"""agsim_sweep: sweeps of pure plan / simulate / validate jobs on Dask distributed (ROS-free).

:func:`agsim_sweep.spec.load` reads and checks a YAML spec, :func:`agsim_sweep.engine.run_sweep` runs
its jobs on a LocalCluster (or an existing scheduler) and writes the table, :mod:`agsim_sweep.outputs`
draws the heat maps / histograms and the HTML page. The command line is ``rosrun agsim_sweep sweep``.
"""
from agsim_sweep.blas import pin_one_thread

pin_one_thread()
