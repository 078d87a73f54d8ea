"""Set-up of agsim's Dask worker processes: the ``distributed.worker.preload`` of engine.worker_config.

Ctrl-C in a terminal sends SIGINT to the whole process group, the LocalCluster's worker processes too. The
client owns the shutdown (it keeps the finished rows, cancels the rest and closes the cluster), so the
workers ignore SIGINT: without this each one dies with a KeyboardInterrupt traceback and its nanny logs
another before the client has said what is kept.
"""
import signal
import threading


def ignore_sigint():
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def dask_setup(worker):  # noqa: ARG001 - Dask's preload hook; runs in the worker process's main thread
    ignore_sigint()
