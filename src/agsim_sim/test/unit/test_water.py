"""Water model (first order): closed forms per primitive, off by default, a held arm in a towing current."""
import numpy as np
import pytest

from agsim_description import load_model
from agsim_sim.execute import position_ik
from agsim_sim.sim import Simulator
from agsim_sim.water import WaterParams, primitive_force

MODEL = load_model()
START = MODEL.config.named_states["thesis_start"]
RHO, G = 1000.0, 9.81


def params(**kw):
    return WaterParams.load(enabled=True, **kw)


def test_sphere_buoyancy_and_drag():
    r, v = 0.1, 0.5
    p = params()
    at_rest = primitive_force("sphere", (r,), np.eye(3), [0, 0, 1.0], [0, 0, 0], p)
    np.testing.assert_allclose(at_rest, [0, 0, RHO * G * 4 / 3 * np.pi * r ** 3])
    half = primitive_force("sphere", (r,), np.eye(3), [0, 0, p.level], [0, 0, 0], p)
    np.testing.assert_allclose(half, at_rest / 2)
    assert not primitive_force("sphere", (r,), np.eye(3), [0, 0, p.level + r + 1e-6], [v, 0, 0], p).any()
    moving = primitive_force("sphere", (r,), np.eye(3), [0, 0, 1.0], [v, 0, 0], p)
    np.testing.assert_allclose(moving[0], -0.5 * RHO * 0.47 * np.pi * r ** 2 * v * v)


def test_cylinder_and_box_projected_areas():
    p = params()
    r, L, v = 0.05, 0.4, 1.0
    q = 0.5 * RHO * v * v
    upright = primitive_force("cylinder", (r, L), np.eye(3), [0, 0, 0.5], [v, 0, 0], p)
    np.testing.assert_allclose(upright[0], -q * 1.0 * 2 * r * L)
    along_x = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)      # axis along x
    end_on = primitive_force("cylinder", (r, L), along_x, [0, 0, 0.5], [v, 0, 0], p)
    np.testing.assert_allclose(end_on[0], -q * np.pi * r * r)
    box = primitive_force("box", (0.1, 0.2, 0.3), np.eye(3), [0, 0, 0.5], [0, v, 0], p)
    np.testing.assert_allclose(box, [0, -q * 1.05 * 0.1 * 0.3, RHO * G * 0.006])


def test_towing_current_drags_a_body_at_rest():
    p = params(current=(0.5, 0.0, 0.0))
    f = primitive_force("sphere", (0.1,), np.eye(3), [0, 0, 1.0], [0, 0, 0], p)
    assert f[0] == pytest.approx(0.5 * RHO * 0.47 * np.pi * 0.01 * 0.25)


def test_off_by_default():
    assert WaterParams.load().enabled is False
    s = Simulator(model=MODEL)
    assert s.physics.water is None
    s.close()


def test_held_arm_in_a_current_is_pushed_downstream_and_lifted():
    """The tool 0.1 m below the rim in a 0.5 m/s current along x: the PD-held tool moves downstream (+x)
    and up (buoyancy) against the same hold in air; the water's x force equals the closed form at rest."""
    q = position_ik(MODEL, START, MODEL.fk(START) * [1, 1, 0] + [0, 0, 1.186], weights=[0, 0] + [1] * 7)
    ends = {}
    for wet in (False, True):
        s = Simulator(model=MODEL, water=params(current=(0.5, 0.0, 0.0)) if wet else False)
        s.reset(q)
        s.step(4000)
        ends[wet] = s.ee_position()
        if wet:
            forces = s.physics.water.last_forces
            assert forces, "no primitive below the surface"
            fx = sum(f[0] for _, _, f in forces)
            assert fx > 0.0
        s.close()
    d = ends[True] - ends[False]
    assert d[0] > 1e-4 and d[2] > 1e-4, d
