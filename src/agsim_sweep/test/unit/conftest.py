"""Shared fixtures: a real 2-process Dask LocalCluster (one per session) and small real specs."""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the sweep's workers (agsim_sweep.blas)

import pytest  # noqa: E402

from agsim_sweep import spec as S  # noqa: E402


def small_map(out_dir, n=(2, 2, 2), T=20, **extra):
    """A real workspace map of n goals over the tank (z down to the water band), short AICO horizon."""
    data = {"kind": "workspace_map", "name": "test map", "seed": 4,
            "goals": {"grid": {"x": [1.0, 3.0, n[0]], "y": [-2.4, -1.7, n[1]], "z": [1.15, 1.6, n[2]]}},
            "aico": {"T": T, "h": 0.1}, "output": {"dir": str(out_dir)}}
    data.update(extra)
    return S.check(data)


@pytest.fixture(scope="session")
def client():
    """distributed.Client on a LocalCluster of 2 worker processes, 1 thread each."""
    from distributed import Client
    from agsim_sweep.engine import local_cluster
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
