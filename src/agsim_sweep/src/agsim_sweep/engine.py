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
import time
from dataclasses import dataclass, field

from agsim_sweep import blas, jobs as J
from agsim_sweep.store import FAILED, Store

blas.pin_one_thread()


def dashboard_note(client=None):
    """Where the Dask dashboard is, or why there is none (it needs bokeh; Debian 12 packages none)."""
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return "dashboard: none (Dask's dashboard needs bokeh, which Debian 12 does not package)"
    link = getattr(client, "dashboard_link", None) if client is not None else None
    return f"dashboard: {link}" if link else "dashboard: none"


class Progress:
    """A live 'done / failed / rate / ETA' line (in place on a terminal, every few seconds otherwise)."""

    def __init__(self, name, total, stream=None, every=5.0, enabled=True):
        self.name, self.total = name, total
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.every, self.enabled = every, enabled
        self._last = 0.0

    def line(self):
        el = time.monotonic() - self.t0
        n = self.done + self.failed
        rate = n / el * 60.0 if el > 0 else 0.0
        eta = (self.total - n) / (n / el) if n and el > 0 else float("nan")
        eta_s = "?" if eta != eta else f"{int(eta) // 60}m{int(eta) % 60:02d}s"
        return (f"[sweep] {self.name}: {n}/{self.total} done ({self.failed} failed), {rate:.1f} jobs/min, "
                f"elapsed {int(el) // 60}m{int(el) % 60:02d}s, ETA {eta_s}")

    def update(self, failed=False, force=False):
        if failed:
            self.failed += 1
        else:
            self.done += 1
        self.show(force)

    def show(self, force=False):
        if not self.enabled:
            return
        now = time.monotonic()
        n = self.done + self.failed
        if self.tty:
            self.stream.write("\r" + self.line() + ("\n" if n == self.total else ""))
            self.stream.flush()
        elif force or n == self.total or now - self._last >= self.every:
            self._last = now
            print(self.line(), file=self.stream, flush=True)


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


def local_cluster(n_workers=None, quiet=True):
    """LocalCluster with one single-threaded worker process per core (the nanny pins BLAS to 1 thread).

    The workers' statistical profiler (a stack sample of every thread each 10 ms, under the GIL) is off:
    for second-long CPU-bound jobs it is pure overhead (set AGSIM_SWEEP_PROFILE=1 to keep it for the
    dashboard's profile page)."""
    import dask
    from distributed import LocalCluster
    profile = os.environ.get("AGSIM_SWEEP_PROFILE", "0") not in ("", "0")
    # ":0": a free port for the scheduler's HTTP server (the dashboard too, where bokeh is installed)
    with dask.config.set({"distributed.worker.profile.enabled": profile}):   # the nannies pass it to the workers
        return LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                            dashboard_address=":0", silence_logs=logging.ERROR if quiet else logging.WARNING)


def run_sweep(spec, client=None, scheduler=None, n_workers=None, serial=False, fresh=False, retry_failed=False,
              progress=True, on_row=None, log=None, render=True):
    """Run ``spec`` (agsim_sweep.spec.Spec); returns a :class:`SweepResult`.

    ``client``: an existing distributed.Client; else ``scheduler`` ('tcp://host:8786') or a new
    LocalCluster of ``n_workers`` processes; ``serial``: no Dask (the baseline). ``on_row(row, client)``
    is called after each row is written (tests use it to kill a worker mid-sweep).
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
    prog = Progress(spec.name, len(todo), enabled=progress)
    counts = {"ok": 0, "error": 0, "killed": 0}
    stopped = ""
    t0 = time.monotonic()

    def record(row):
        store.write(row)
        counts[row["status"]] = counts.get(row["status"], 0) + 1
        prog.update(failed=row["status"] != "ok")
        if on_row is not None:
            on_row(row, client)

    own = None
    try:
        if todo and serial:
            for job in todo:
                try:
                    row = J.run(job)
                except Exception as e:  # noqa: BLE001 - recorded per job, the sweep goes on
                    row = failed_row(job, "error", f"{type(e).__name__}: {e}")
                record(row)
        elif todo:
            from distributed import Client, as_completed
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
            futures = []
            for job in todo:
                f = client.submit(J.run, job, key=f"sweep-{job.job_id}", retries=spec.data["retries"])
                by_key[f.key] = job
                futures.append(f)
            ac = as_completed(futures)
            last = time.monotonic()
            limit = float(spec.data["timeout"])
            while not ac.is_empty():
                batch = ac.next_batch(block=False)
                if not batch:
                    if time.monotonic() - last > limit:
                        stopped = (f"no job finished within timeout {limit:g} s: stopped; {ac.count()} jobs "
                                   "cancelled and left unwritten (a resume runs them)")
                        client.cancel([f for f in futures if not f.done()])
                        break
                    time.sleep(0.05)
                    prog.show()
                    continue
                last = time.monotonic()
                for f in batch:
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
    finally:
        store.close()
        if own is not None:
            cluster = getattr(own, "cluster", None)
            own.close()
            if cluster is not None and not scheduler:
                cluster.close()
    table, rows = store.merge()
    wall = time.monotonic() - t0
    res = SweepResult(len(spec.jobs), skipped, sum(counts.values()), counts["ok"], counts["error"], counts["killed"],
                      wall, table, rows, stopped)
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
