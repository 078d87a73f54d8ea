"""The demo's steps beyond the simulator runs: agsim_aico's unicycle claims (``rosrun agsim_aico
experiments``) and a small workspace map (agsim_sweep). Each returns its JSON-able results record."""
import os
import shutil
import subprocess
import time

from agsim_bringup.stack import find_executable

RIM_Z = 1.286   # the tank's rim (a full tank's water level), m


def run_unicycle(out, logs_dir, timeout, log):
    """Experiments 7-11 (and agsim_aico's planned arm figures) into ``out``/aico_experiments."""
    if find_executable("agsim_aico", "experiments") is None:
        log("unicycle: agsim_aico experiments not available")
        return {"ok": False, "detail": "agsim_aico experiments script not built"}
    outdir = os.path.join(out, "aico_experiments")
    os.makedirs(outdir, exist_ok=True)
    log(f"unicycle + planned arm figures: rosrun agsim_aico experiments --out {outdir}")
    t0 = time.time()
    try:
        p = subprocess.run(["rosrun", "agsim_aico", "experiments", "--out", outdir], capture_output=True,
                           text=True, timeout=timeout)
        ok = p.returncode == 0
        detail = (p.stdout[-3000:] + p.stderr[-2000:]).strip()
    except subprocess.TimeoutExpired:
        ok, detail = False, f"timed out after {timeout} s"
    with open(os.path.join(logs_dir, "aico_experiments.log"), "w", encoding="utf-8") as f:
        f.write(detail)
    log(f"unicycle: {'done' if ok else 'FAILED'} in {time.time() - t0:.1f} s")
    return {"ok": ok, "detail": detail, "dir": outdir, "wall_time_s": time.time() - t0}


def run_workspace_map(out, plots_dir, engine_name, log):
    """A small workspace map through agsim_sweep (issue 16): 24 goals over the tank, z down to 1.15 m (the
    in-water band), each planned with AICO, executed in the ROS-free simulator loop and validated."""
    try:
        from agsim_sweep import outputs
    except ImportError as e:
        return {"ok": False, "detail": f"agsim_sweep missing ({e})"}
    png = os.path.join(plots_dir, "workspace_map_small.png")
    out_dir = os.path.join(out, "sweep_small_map")
    shutil.rmtree(out_dir, ignore_errors=True)   # a fresh sweep: agsim_sweep resumes from what it finds
    serial = engine_name == "serial"
    engine = "serial (no Dask)" if serial else "Dask distributed.LocalCluster (default size: one worker per core)"
    log(f"workspace map: agsim_sweep.outputs.small_workspace_map, {engine}")
    t0 = time.time()
    try:
        res = outputs.small_workspace_map(png, n=(4, 2, 3), z=(outputs.WATER_Z, 1.6), x=(0.6, 3.4), y=(-2.5, -1.6),
                                          T=100, h=0.1, serial=serial, out_dir=out_dir)
    except Exception as e:   # noqa: BLE001 - reported; the report still gets written
        log(f"workspace map FAILED: {e}")
        return {"ok": False, "detail": f"{type(e).__name__}: {e}", "engine": engine}
    rows = [r for r in res.rows if r.get("status", "ok") == "ok"]
    water = [r for r in rows if float(r.get("goal_z", 9)) < RIM_Z]
    ok = [r for r in rows if str(r.get("success")).lower() in ("true", "1")]
    log(f"workspace map: {len(ok)}/{res.total} goals succeed ({len(water)} in the water) in {time.time() - t0:.1f} s")
    return {"ok": os.path.exists(png), "png": png, "engine": engine, "wall_time_s": time.time() - t0,
            "sweep_wall_s": res.wall_s, "goals": res.total, "ran": res.ran, "failed": res.failed,
            "succeeded": len(ok), "in_water": len(water), "in_water_succeeded": sum(r in ok for r in water),
            "dir": out_dir}
