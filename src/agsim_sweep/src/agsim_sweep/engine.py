"""Run a spec's jobs on Dask distributed (or serially, without Dask) and write the table as they finish.

Dask's semantics this is built on:
- a task whose worker dies is rescheduled by the scheduler, up to ``distributed.scheduler.allowed-failures``
  (default 3) times, then its future fails with ``KilledWorker``: that job gets a row with status
  ``killed`` (a resumed sweep with ``--retry-failed`` runs it again);
- ``retries=`` (spec ``retries``) re-runs a job that raised; a job that still raises gets status ``error``;
- execution is at least once: jobs are pure (agsim_sweep.jobs), every future has the key
  ``sweep-<job id>`` and only this client writes, one row per finished future; the table is read
  deduplicated by id anyway.
A resumed sweep submits only the ids not yet written. No result arrives for ``timeout`` s: the sweep
stops, cancels what is left (it stays unwritten, so a resume runs it) and says so.
"""
import logging
import os
import sys
import threading
import time
from dataclasses import dataclass, field

from agsim_sweep import blas, jobs as J
from agsim_sweep.store import FAILED, Store

blas.pin_one_thread()


#: exit code of a sweep ended by Ctrl-C (SIGINT), as a shell reports a process killed by SIGINT (128 + 2)
INTERRUPTED = 130


class Interrupted(Exception):
    """The sweep was stopped by Ctrl-C; ``result`` is its SweepResult (the finished rows are kept)."""

    def __init__(self, result):
        super().__init__(result.stopped)
        self.result = result


def dashboard_note(client=None):
    """Where the Dask dashboard is (the scheduler's HTTP server, bokeh), or why there is none."""
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return "dashboard: none (Dask's dashboard needs bokeh: bash setup/setup.sh installs it)"
    link = getattr(client, "dashboard_link", None) if client is not None else None
    return f"dashboard: {link}" if link else "dashboard: none"


def _dur(s):
    if s != s or s == float("inf"):
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


class Progress:
    """The live line ``[sweep] NAME: done/total (pct), failed to run, passed; rate; elapsed; ETA``.

    The clock starts at :meth:`start` (the first job submitted: a cluster's start-up is not a job's time);
    the ETA is the jobs left over the rate of the last ``window`` jobs (the recent rate: a sweep's first
    jobs include the workers' imports). In place on a terminal (at most 2 updates a second), every
    ``every`` s otherwise (a log)."""

    def __init__(self, name, total, stream=None, every=5.0, enabled=True, kept=0, window=20):
        self.name, self.total, self.kept = name, total, kept
        self.done = self.failed = self.passed = 0
        self.t0 = time.monotonic()
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.every, self.enabled = (0.5 if self.tty else every), enabled
        self._last = 0.0
        self._ends = []
        self.window = window

    def start(self):
        self.t0 = time.monotonic()

    @property
    def n(self):
        return self.done + self.failed

    def rate(self):
        """(jobs/s since start, jobs/s over the last ``window`` jobs)."""
        el = time.monotonic() - self.t0
        overall = self.n / el if el > 0 and self.n else 0.0
        ends = self._ends[-(self.window + 1):]
        recent = (len(ends) - 1) / (ends[-1] - ends[0]) if len(ends) >= 3 and ends[-1] > ends[0] else overall
        return overall, recent

    def line(self):
        el = time.monotonic() - self.t0
        overall, recent = self.rate()
        left = self.total - self.n
        eta = 0.0 if left == 0 else (left / recent if recent > 0 else float("nan"))
        kept = f" (+{self.kept} kept from before)" if self.kept else ""
        return (f"[sweep] {self.name}: {self.n}/{self.total} jobs{kept} ({100 * self.n / max(self.total, 1):.0f} %), "
                f"{self.failed} failed to run, {self.passed} passed; {60 * overall:.1f} jobs/min "
                f"(recent {60 * recent:.1f}); elapsed {_dur(el)}, ETA {_dur(eta)}")

    def update(self, failed=False, passed=False, force=False):
        if failed:
            self.failed += 1
        else:
            self.done += 1
        self.passed += bool(passed)
        self._ends.append(time.monotonic())
        del self._ends[:-(self.window + 1)]
        self.show(force or self.n == self.total)

    def show(self, force=False):
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self._last < self.every:
            return
        self._last = now
        if self.tty:
            self.stream.write("\r" + self.line() + ("\n" if self.n == self.total else ""))
            self.stream.flush()
        else:
            print(self.line(), file=self.stream, flush=True)

    def end(self):
        """Finish an in-place line (a stopped sweep)."""
        if self.enabled and self.tty and self.n != self.total:
            self.stream.write("\n")
            self.stream.flush()


@dataclass
class SweepResult:
    total: int
    skipped: int
    ran: int
    ok: int
    failed: int
    killed: int
    wall_s: float
    table: str
    rows: list = field(default_factory=list)
    stopped: str = ""
    outputs: dict = field(default_factory=dict)


def failed_row(job, status, message):
    return {"job_id": job.job_id, "index": job.index, "status": status, "passed": False, "success": False,
            "message": message[:300]}


def worker_config(profile=None):
    """The Dask configuration agsim's workers run with (the nannies pass it to the worker processes).

    - ``distributed.nanny.pre-spawn-environ`` without ``MALLOC_TRIM_THRESHOLD_``: Dask sets it (65536) for
      every worker to hand freed memory back to the OS; setting it also switches off glibc's dynamic mmap
      threshold, so every numpy array above 128 KiB is a fresh mmap whose pages fault in again: for these
      jobs (many short-lived arrays, small results) twice the page faults of the same job run serially and
      ~5 % more CPU (agsim_sweep bench). BLAS/OpenMP stay pinned to one thread (OMP/MKL/OPENBLAS = 1).
    - the statistical profiler off (a stack sample of every thread each 10 ms, under the GIL: pure
      overhead for second-long CPU-bound jobs; AGSIM_SWEEP_PROFILE=1 keeps it for the dashboard's profile).
    - fewer wake-ups of the worker's event loop, each of which takes the GIL from the job: the system
      monitor (psutil, for the dashboard) every 2 s instead of 0.5 s, the memory monitor every 1 s instead
      of 0.1 s (a job's memory is small and steady), the event-loop tick every 1 s instead of 20 ms.
    - the preload agsim_sweep.worker: workers ignore Ctrl-C (the client stops the sweep and the cluster).
    """
    import dask
    if profile is None:
        profile = os.environ.get("AGSIM_SWEEP_PROFILE", "0") not in ("", "0")
    env = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ", {}).items()
           if k != "MALLOC_TRIM_THRESHOLD_"}
    env.update({v: 1 for v in blas.VARS})
    return {"distributed.worker.profile.enabled": profile, "distributed.nanny.pre-spawn-environ": env,
            "distributed.admin.system-monitor.interval": "2s", "distributed.worker.memory.monitor-interval": "1s",
            "distributed.admin.tick.interval": "1s", "distributed.worker.preload": ["agsim_sweep.worker"]}


def local_cluster(n_workers=None, quiet=True):
    """LocalCluster on the loopback interface (scheduler and dashboard: 127.0.0.1, free ports) with one
    single-threaded worker process per core, configured by :func:`worker_config`."""
    import dask
    from distributed import LocalCluster
    import signal
    # SIGINT blocked while the cluster starts: the worker processes (and Dask's event-loop thread, if it is
    # created now) inherit the mask, so a Ctrl-C is the client's alone; one pressed meanwhile stays pending
    # and arrives here when the mask is restored (the preload agsim_sweep.worker is the workers' backstop)
    block = threading.current_thread() is threading.main_thread()
    if block:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        with dask.config.set(worker_config()):
            cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                   silence_logs=logging.ERROR if quiet else logging.WARNING)
    finally:
        if block:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    return cluster


def _jobs_word(n):
    return f"{n} job" + ("" if n == 1 else "s")


def run_sweep(spec, client=None, scheduler=None, n_workers=None, serial=False, fresh=False, retry_failed=False,
              progress=True, on_row=None, log=None, render=True):
    """Run ``spec`` (agsim_sweep.spec.Spec); returns a :class:`SweepResult`.

    ``client``: an existing distributed.Client; else ``scheduler`` ('tcp://host:8786') or a new
    LocalCluster of ``n_workers`` processes; ``serial``: no Dask (the baseline). ``on_row(row, client)``
    is called after each row is written (tests use it to kill a worker mid-sweep). Ctrl-C (KeyboardInterrupt)
    cancels what is left, keeps every finished row and raises :class:`Interrupted` (its message says how
    many jobs are kept and that the same command resumes).
    """
    log = log or (lambda s: print(s, file=sys.stderr, flush=True))
    out = spec.output_dir
    if fresh and os.path.isdir(out):
        import shutil
        shutil.rmtree(out)
    store = Store(out, J.COLUMNS[spec.kind], spec.identity, spec.data)
    written = store.rows()
    skip = {k for k, r in written.items() if not (retry_failed and r.get("status") in FAILED)}
    todo = [j for j in spec.jobs if j.job_id not in skip]
    skipped = len(spec.jobs) - len(todo)
    log(f"[sweep] {spec.name} ({spec.kind}): {len(spec.jobs)} jobs, {skipped} already in {out}, {len(todo)} to run")
    study = spec.data.get("study")
    if study is not None:
        log(f"[sweep] {spec.name}: a parameter study, not aico_node's answer: " + "; ".join(study) if study else
            f"[sweep] {spec.name}: each cell is what /aico_node/plan_reach answers (the node's defaults)")
    prog = Progress(spec.name, len(todo), enabled=progress, kept=skipped)
    counts = {"ok": 0, "error": 0, "killed": 0}
    stopped = ""
    t0 = time.monotonic()

    def record(row):
        store.write(row)
        counts[row["status"]] = counts.get(row["status"], 0) + 1
        prog.update(failed=row["status"] != "ok", passed=str(row.get("passed")) == "True")
        if on_row is not None:
            on_row(row, client)

    own = None
    futures = []
    try:
        if todo and serial:
            prog.start()
            for job in todo:
                try:
                    row = J.run(job)
                except Exception as e:  # noqa: BLE001 - recorded per job, the sweep goes on
                    row = failed_row(job, "error", f"{type(e).__name__}: {e}")
                record(row)
        elif todo:
            from distributed import Client, wait
            from distributed.scheduler import KilledWorker
            if client is None:
                if scheduler:
                    client = own = Client(scheduler, timeout=30)
                else:
                    cluster = local_cluster(n_workers)
                    client = own = Client(cluster)
                log(f"[sweep] cluster: {client.scheduler.address}, {len(client.scheduler_info()['workers'])} "
                    f"workers; {dashboard_note(client)}")
            by_key = {}
            for job in todo:
                f = client.submit(J.run, job, key=f"sweep-{job.job_id}", retries=spec.data["retries"])
                by_key[f.key] = job
                futures.append(f)
            prog.start()
            pending = set(futures)
            last = time.monotonic()
            limit = float(spec.data["timeout"])
            while pending:
                try:   # blocks in the client's event loop (no polling) for at most 1 s
                    done, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                if not done:
                    if time.monotonic() - last > limit:
                        stopped = (f"no job finished within timeout {limit:g} s: stopped; {len(pending)} jobs "
                                   "cancelled and left unwritten (a resume runs them)")
                        client.cancel(list(pending))
                        break
                    prog.show()
                    continue
                last = time.monotonic()
                for f in sorted(done, key=lambda f: by_key[f.key].index):
                    job = by_key[f.key]
                    if f.status == "finished":
                        row = f.result()
                    else:
                        exc = f.exception()
                        if isinstance(exc, KilledWorker):
                            row = failed_row(job, "killed", f"KilledWorker: the job's worker died "
                                             f"{'more than allowed-failures times'}: {exc}")
                        else:
                            row = failed_row(job, "error", f"{type(exc).__name__}: {exc}")
                    record(row)
                    f.release()
    except KeyboardInterrupt:
        stopped = "interrupted"
    finally:
        store.close()
        if stopped == "interrupted":
            prog.end()
            log(f"[sweep] {spec.name}: Ctrl-C: stopping (cancelling {len(todo) - prog.n} jobs not finished) ...")
        if own is not None:
            try:
                if stopped == "interrupted":
                    own.cancel([f for f in futures if not f.done()])
                cluster = getattr(own, "cluster", None)
                own.close()
                if cluster is not None and not scheduler:
                    cluster.close()
            except (KeyboardInterrupt, Exception) as e:  # noqa: BLE001 - a second Ctrl-C or a dying cluster
                log(f"[sweep] shutting the cluster down: {type(e).__name__}: {e}")
    table, rows = store.merge()
    wall = time.monotonic() - t0
    res = SweepResult(len(spec.jobs), skipped, sum(counts.values()), counts["ok"], counts["error"], counts["killed"],
                      wall, table, rows, stopped)
    if stopped == "interrupted":
        res.stopped = (f"interrupted (Ctrl-C) after {wall:.0f} s: {_jobs_word(len(rows))} kept in {out} "
                       f"({res.ran} finished in this run, {skipped} before), {_jobs_word(len(spec.jobs) - len(rows))} "
                       f"not run; run the same command again to resume (only those run)")
        log(f"[sweep] {res.stopped}")
        raise Interrupted(res)
    if stopped:
        log(f"[sweep] {stopped}")
    log(f"[sweep] {spec.name}: ran {res.ran} ({res.ok} ok, {res.failed} error, {res.killed} killed) in {wall:.1f} s; "
        f"table {table} ({len(rows)} rows)")
    if render and (spec.data["output"]["plots"] or spec.data["output"]["html"]):
        from agsim_sweep import outputs
        res.outputs = outputs.render(spec, rows, out, html_page=spec.data["output"]["html"])
        if res.outputs.get("html"):
            log(f"[sweep] page: {res.outputs['html']}")
    return res
