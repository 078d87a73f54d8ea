"""What the benchmarks of this folder share."""
import statistics
import time


def measure(fn, runs):
    """(median wall s, median CPU s of this process, last result) of ``runs`` calls of fn()."""
    walls, cpus, out = [], [], None
    for _ in range(runs):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out
