"""Set-up of agsim's Dask worker processes: the ``distributed.worker.preload`` of engine.worker_config.

Ctrl-C in a terminal sends SIGINT to the whole process group, the LocalCluster's worker processes too. The
client owns the shutdown (it keeps the finished rows, cancels the rest and closes the cluster), so the
workers ignore SIGINT: without this each one dies with a KeyboardInterrupt traceback and its nanny logs
another before the client has said what is kept.
"""
import os
import signal
import sys
import threading


def ignore_sigint():
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def devel_first(path=None):
    """Put catkin packages' source folders behind the rest of ``sys.path`` (in place; returns what moved).

    A spawned worker inherits the client's sys.path, in which catkin's package relays (devel/.../<pkg>/__init__.py)
    have put each imported package's ``src`` folder first. The worker would then import the bare sources, without
    the compiled modules that live beside the relay (agsim_motion._trajectory and _world, agsim_aico._core,
    agsim_sim._loop): it would fail, or fall back to a slower path. Behind the devel space, each package is
    found through its relay again, which puts its source folder back itself."""
    path = sys.path if path is None else path
    src = [p for p in path if os.path.basename(p.rstrip(os.sep)) == "src"
           and os.path.isfile(os.path.join(os.path.dirname(p.rstrip(os.sep)), "package.xml"))]
    for p in src:
        path.remove(p)
    path.extend(src)
    return src


def dask_setup(worker):  # noqa: ARG001 - Dask's preload hook; runs in the worker process's main thread
    devel_first()
    ignore_sigint()
