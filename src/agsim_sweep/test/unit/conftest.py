"""Shared fixtures: a real 2-process Dask LocalCluster (one per session) and a real plan file."""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the sweep's workers (agsim_sweep.blas)

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def client():
    """distributed.Client on a LocalCluster of 2 worker processes, 1 thread each."""
    from distributed import Client
    from agsim_sweep.engine import local_cluster
    # as in the sweep CLI: the packages' catkin relays have run (they put each package's src folder first on
    # the sys.path the spawned workers inherit) before the cluster starts
    import agsim_aico.solver  # noqa: F401
    import agsim_motion.world  # noqa: F401
    import agsim_sim.sim  # noqa: F401
    cluster = local_cluster(2)
    c = Client(cluster)
    c.wait_for_workers(2, timeout=120)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="session")
def plan_file(tmp_path_factory):
    """An AICO reach plan to the thesis goal written as `rostopic echo` prints it."""
    from agsim_sweep.plans import aico_plan_file
    return aico_plan_file(str(tmp_path_factory.mktemp("plan") / "plan.yaml"), T=40)
