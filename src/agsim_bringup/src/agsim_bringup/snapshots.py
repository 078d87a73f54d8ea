"""RViz snapshots of a run: the robot at several timesteps with planned/executed paths as markers.

One RViz (under Xvfb) stays up for the whole demo; for each frame the robot is put in the frame's
configuration (``set_configuration``: a reset of the paused simulator, or published joint states),
the markers are replaced, and the screen is captured. The frames are put side by side with ImageMagick
(``montage``), each labelled with its time, into the experiment's figure.
"""
import os
import shutil
import subprocess
import time

import numpy as np

from agsim_bringup import ros_io

LEGEND = {"aico": "green: AICO plan", "rrt": "blue: RRT plan", "rrt_raw": "cyan: RRT not simplified",
          "executed": "orange: executed (sim)",
          "reference": "red: goal / reference", "compare": "purple: other planner executed", "ee": "yellow: EE now",
          "obstacle": "brown: obstacle (wave probe)"}


def frame_indices(t, count):
    """Indices of ``count`` samples evenly spread over the times t (first and last included)."""
    t = np.asarray(t, float)
    if len(t) == 0:
        return []
    targets = np.linspace(t[0], t[-1], count)
    return sorted({int(np.argmin(np.abs(t - x))) for x in targets})


def path_markers(paths, reference=None, goal=None, ee=None, obstacles=()):
    """Markers for {name: (color key, points)} paths, a reference polyline, a goal point, the EE now and
    obstacles (agsim_aico.obstacles.Obstacle)."""
    ms = [ros_io.obstacle_marker("obstacles", 200 + k, ob) for k, ob in enumerate(obstacles)]
    for i, (name, (ckey, pts)) in enumerate(paths.items()):
        if pts is not None and len(pts) > 1:
            ms.append(ros_io.path_marker(name, i, pts, ros_io.COLORS[ckey], 0.012 if ckey == "executed" else 0.022))
    if reference is not None:
        ms.append(ros_io.dotted_marker("reference", 100, reference[::2], ros_io.COLORS["reference"], 0.025))
    if goal is not None:
        ms.append(ros_io.sphere_marker("goal", 101, goal, ros_io.COLORS["reference"], 0.07))
    if ee is not None:
        ms.append(ros_io.sphere_marker("ee", 102, ee, ros_io.COLORS["ee"], 0.05))
    return ms


CROP = (1240, 860, 20, 66)   # RViz's 3-D view inside its window (no menu, tool or status bar)


def capture_frames(rviz, markers_pub, set_configuration, frames, out_dir, prefix, settle=1.0, timeout=20.0):
    """frames: list of (label, q, markers). Returns the PNG paths captured."""
    os.makedirs(out_dir, exist_ok=True)
    pngs = []
    for k, (label, q, markers) in enumerate(frames):
        set_configuration(q)
        markers_pub.show(markers)
        time.sleep(0.3)   # let the markers and tf reach RViz before the frames are compared
        png = os.path.join(out_dir, f"{prefix}_{k}.png")
        capture(rviz, png, settle=settle, timeout=timeout, crop=CROP)
        pngs.append((label, png))
    return pngs


def capture(rviz, out_png, settle=0.8, timeout=20.0, crop=CROP, interval=0.3):
    """Like agsim_description's RViz.capture, polling faster: the view once two grabs in a row are alike."""
    from agsim_description.offscreen import _image_array
    tmp = out_png + ".grab.png"
    prev, steady, t0 = None, 0, time.time()
    while True:
        if rviz.proc.poll() is not None:
            raise RuntimeError(f"rviz exited with code {rviz.proc.returncode}")
        rviz.xvfb.grab(tmp, crop)
        img = _image_array(tmp)
        drawn = img.std() > 8.0
        alike = prev is not None and np.abs(img - prev).mean() < 0.3
        steady = steady + 1 if (drawn and alike) else 0
        if (steady >= 2 and time.time() - t0 > settle) or time.time() - t0 > timeout:
            break
        prev = img
        time.sleep(interval)
    os.replace(tmp, out_png)
    return out_png


def wrap_legend(legend, width_px, char_px=11):
    """The comma-separated legend in lines that fit ``width_px`` at about ``char_px`` per character."""
    lines, cur = [], ""
    for item in legend.split(", "):
        cand = f"{cur}, {item}" if cur else item
        if cur and len(cand) * char_px > width_px:
            lines.append(cur + ",")
            cur = item
        else:
            cur = cand
    return lines + ([cur] if cur else [])


def montage(pngs, out_png, title, legend, tile=None, width=640):
    """Labelled frames side by side (ImageMagick montage), a title and legend on top."""
    if shutil.which("montage") is None or not pngs:
        return None
    n = len(pngs)
    tile = tile or (f"{n}x1" if n <= 3 else f"{(n + 1) // 2}x2")
    args = ["montage"]
    for label, png in pngs:
        args += ["-label", label, png]
    args += ["-tile", tile, "-geometry", f"{width}x{int(width * 0.75)}+4+4", "-pointsize", "22",
             "-background", "white", "-title", title, "-font", "DejaVu-Sans", out_png + ".tmp.png"]
    subprocess.run(args, check=True, capture_output=True)
    lines = wrap_legend(legend, (n if n <= 3 else (n + 1) // 2) * (width + 8))
    subprocess.run(["convert", out_png + ".tmp.png", "-gravity", "South", "-background", "white", "-splice",
                    f"0x{8 + 26 * len(lines)}", "-pointsize", "20", "-font", "DejaVu-Sans", "-annotate", "+0+6",
                    "\n".join(lines), out_png], check=True, capture_output=True)
    os.remove(out_png + ".tmp.png")
    return out_png


def render(stack, frames, frames_dir, prefix, out_png, title, legend):
    """Capture ``frames`` [(label, q, markers)] in the stack's RViz and put them into one figure; the robot
    goes back to the catalogue's start afterwards. Returns the figure's path (None without ImageMagick)."""
    from agsim_aico.experiments.catalogue import START
    if not stack.rviz_warm:   # a fresh RViz draws half-loaded frames at first
        stack.set_configuration(frames[0][1])
        stack.markers.show(frames[0][2])
        capture(stack.rviz, os.path.join(frames_dir, "warmup.png"), settle=4.0, timeout=30.0)
        stack.rviz_warm = True
    pngs = capture_frames(stack.rviz, stack.markers, stack.set_configuration, frames, frames_dir, prefix)
    stack.set_configuration(START)
    return montage(pngs, out_png, title, legend)


def experiment_snapshots(stack, exp, runs, fk, frames_dir, images_dir, count, log):
    """Experiment ``exp``'s figure: the robot at ``count`` times of its snapshot planner's run (executed if
    it was, else planned) with every planner's planned path, the executed path and the goal/reference."""
    main = runs.get((exp.number, exp.snapshot_planner)) or next(
        (runs[(exp.number, p)] for p in exp.planners if (exp.number, p) in runs), None)
    if main is None:
        return None
    ex = main["exec"]
    src_t, src_q = main["plan"].t, main["plan"].q
    if ex is not None and len(ex.t):
        # frames over the trajectory's own span (the recording also holds after the end)
        keep = ex.t <= min(ex.t[-1], main["plan"].t[-1]) + 1e-6
        src_t, src_q = ex.t[keep], ex.q[keep]
    paths = {f"{main['planner']}_planned": (main["planner"], main["plan_ee"])}
    keys = [main["planner"]]
    for p in exp.planners:
        other = runs.get((exp.number, p))
        if other is not None and other is not main:
            paths[f"{p}_planned"] = (p, other["plan_ee"])
            keys.append(p)
    if ex is not None and len(ex.t):
        paths["executed"] = ("executed", ex.ee)
        keys.append("executed")
    keys += ["reference", "ee"] + (["obstacle"] if exp.obstacles else [])
    frames = []
    for i in frame_indices(src_t, count):
        ms = path_markers(paths, exp.reference, exp.goal, fk(src_q[i]), obstacles=exp.obstacles)
        frames.append((f"t = {src_t[i]:.1f} s", src_q[i], ms))
    log(f"  RViz: {len(frames)} snapshots of the {main['planner'].upper()} run")
    out = os.path.join(images_dir, f"exp{exp.number}_{exp.key}.png")
    title = f"{exp.snapshot_figure}: experiment {exp.number}, {main['planner'].upper()} run"
    return render(stack, frames, frames_dir, f"exp{exp.number}", out, title, ", ".join(LEGEND[k] for k in keys))
