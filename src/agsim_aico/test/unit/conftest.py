"""Shared fixtures: the robot model and experiment runs (solved once per session)."""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: BLAS threads only contend

import functools  # noqa: E402

import pytest  # noqa: E402

from agsim_aico.experiments import definitions as d  # noqa: E402


@pytest.fixture(scope="session")
def robot():
    from agsim_description import load_model
    return load_model()


@functools.lru_cache(maxsize=None)
def _run(name, *args):
    return getattr(d, name)(*args)


@pytest.fixture(scope="session")
def run():
    """run(name, *args): a cached call of agsim_aico.experiments.definitions.<name>(*args)."""
    return _run
