"""Small real specs for the sweep tests (a module of its own: every package's tests have a conftest)."""
from agsim_sweep import spec as S


def small_map(out_dir, n=(2, 2, 2), T=20, **extra):
    """A real workspace map of n goals over the tank (z down to the water band), short AICO horizon."""
    data = {"kind": "workspace_map", "name": "test map", "seed": 4,
            "goals": {"grid": {"x": [1.0, 3.0, n[0]], "y": [-2.4, -1.7, n[1]], "z": [1.15, 1.6, n[2]]}},
            "aico": {"T": T, "h": 0.1}, "output": {"dir": str(out_dir)}}
    data.update(extra)
    return S.check(data)
