"""Pin BLAS / OpenMP to one thread: jobs are small, one per core, and BLAS threads would only contend.

Effective when called before numpy loads its BLAS (the sweep's modules call it on import; Dask's
nanny sets the same variables for the worker processes it spawns, ``distributed.nanny.pre-spawn-environ``).
"""
import os

VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def pin_one_thread():
    for v in VARS:
        os.environ.setdefault(v, "1")
