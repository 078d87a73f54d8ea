"""Seeded random plans for fuzzing the validator (no hypothesis): valid-looking, random and malformed.

Used by the unit fuzz test (files and arrays) and by the service fuzz rostest (messages).
"""
import numpy as np

JUNK = ["", "nan", "-inf", "1e309", "abc", "[", "]", "{", ":", "- ", "---", "''", "null", "~", "true", "1e-05",
        "0x10", "\t", "#", ",", "\"", "é", "\x00", "999999999999", "-0", "1,2", "[1, 2, 3]", "{secs: 1}"]


def min_jerk(q0, q1, duration, count):
    t = np.linspace(0.0, duration, count)
    s = t / duration
    d = np.asarray(q1) - np.asarray(q0)
    P = q0 + np.outer(10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, d)
    V = np.outer((30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration, d)
    A = np.outer((60 * s - 180 * s ** 2 + 120 * s ** 3) / duration ** 2, d)
    return t, P, V, A


def yaml_text(names, t, P, V=None, A=None, header=True):
    """A JointTrajectory as `rostopic echo` prints it (with the trailing '---')."""
    def fmt(a):
        return "[" + ", ".join(repr(float(x)) for x in a) + "]"
    out = []
    if header:
        out += ["header: ", "  seq: 0", "  stamp: ", "    secs: 0", "    nsecs:         0", "  frame_id: ''"]
    out += ["joint_names: "] + [f"  - {j}" for j in names] + ["points: "]
    for k in range(len(t)):
        s = int(np.floor(t[k])) if np.isfinite(t[k]) else 0
        ns = int(round((t[k] - s) * 1e9)) if np.isfinite(t[k]) else 0
        out += ["  - ", f"    positions: {fmt(P[k])}",
                f"    velocities: {fmt(V[k]) if V is not None else '[]'}",
                f"    accelerations: {fmt(A[k]) if A is not None else '[]'}", "    effort: []",
                "    time_from_start: ", f"      secs: {s}", f"      nsecs: {ns:>9}"]
    return "\n".join(out + ["---"]) + "\n"


def csv_text(names, t, P, V=None):
    head = ["time"] + list(names) + ([f"{j}.velocity" for j in names] if V is not None else [])
    rows = [",".join(head)]
    for k in range(len(t)):
        vals = [t[k], *P[k]] + (list(V[k]) if V is not None else [])
        rows.append(",".join(repr(float(x)) for x in vals))
    return "\n".join(rows) + "\n"


def mutate_text(rng, text, edits=None):
    """Random line/character edits of a text plan."""
    lines = text.split("\n")
    for _ in range(edits or int(rng.integers(1, 4))):
        if not lines:
            break
        k = int(rng.integers(len(lines)))
        op = int(rng.integers(7))
        if op == 0:
            del lines[k]
        elif op == 1:
            lines.insert(k, str(rng.choice(JUNK)))
        elif op == 2 and lines[k]:
            c = int(rng.integers(len(lines[k])))
            lines[k] = lines[k][:c] + str(rng.choice(JUNK)) + lines[k][c + 1:]
        elif op == 3:
            lines[k] = lines[k].replace(",", "", 1)
        elif op == 4:
            lines[k] = lines[k] + "," + str(rng.choice(JUNK))
        elif op == 5:
            j = int(rng.integers(len(lines)))
            lines[k], lines[j] = lines[j], lines[k]
        else:
            lines[k] = "  " + lines[k] if rng.random() < 0.5 else lines[k].lstrip()
    return "\n".join(lines)


def random_arrays(rng, model, max_points=40):
    """(names, times, P, V or None, A or None) with random structure and values, often broken."""
    n = model.n
    names = list(model.joint_names)
    kind = int(rng.integers(9))
    N = int(rng.integers(1, max_points + 1))
    lo, hi = model.lower, model.upper
    if kind <= 2:  # a smooth move between random in-limit configurations, maybe too fast
        q0 = rng.uniform(lo, hi)
        q1 = np.clip(q0 + rng.normal(0, 0.3, n), lo, hi)
        t, P, V, A = min_jerk(q0, q1, float(rng.uniform(0.3, 3.0)), max(N, 2))
        if kind == 1:
            A = None
        if kind == 2:
            V = A = None
    else:
        t = np.cumsum(rng.uniform(0.001, 0.3, N))
        P = rng.uniform(lo - 0.2, hi + 0.2, (N, n))
        V = rng.normal(0, 2, (N, n)) if rng.random() < 0.5 else None
        A = rng.normal(0, 5, (N, n)) if V is not None and rng.random() < 0.5 else None
    if kind == 4:  # time breakage
        t = t.copy()
        t[int(rng.integers(N))] = float(rng.choice([-1.0, 0.0, t[0], 1e6, -1e-9]))
    if kind == 5:  # non-finite value somewhere
        arr = [P, V, A][int(rng.integers(3))]
        arr = P if arr is None else arr
        arr[int(rng.integers(N)), int(rng.integers(n))] = float(rng.choice([np.nan, np.inf, -np.inf]))
    if kind == 6:  # joint names shuffled (valid) or broken
        perm = rng.permutation(n)
        names = [names[i] for i in perm]
        P = P[:, perm]
        V = None if V is None else V[:, perm]
        A = None if A is None else A[:, perm]
        if rng.random() < 0.5:
            names[int(rng.integers(n))] = str(rng.choice(["joint_x", "", names[0], "XGANTRY"]))
    if kind == 7:  # huge values
        P = P * float(rng.choice([1e3, 1e12, -1e300]))
    if kind == 8:  # vanishing segment durations (splines overflow)
        t = np.cumsum(10.0 ** rng.uniform(-15, -6, N))
        V = rng.normal(0, 1, (N, n)) if rng.random() < 0.7 else None
    return names, t, P, V, A
