"""Fuzz the validator with a few hundred seeded random and malformed plans: none crashes, each gets a
verdict (PASS/FAIL) or a clear input error (INVALID naming the source and what is wrong)."""
import json

import numpy as np
import pytest

from agsim_sim.validate import FAIL, INVALID, PASS, default_model, validate_arrays, validate_file
from agsim_sim.validate import fuzz

FAST = dict(dynamic=False, max_samples=2000, collision_samples=300)


@pytest.fixture(scope="module")
def model():
    return default_model()


@pytest.fixture(scope="module")
def base(model):
    t, P, V, A = fuzz.min_jerk(model.start_configuration, model.config.named_states["thesis_goal_reached"], 5.0, 11)
    return {"yaml": fuzz.yaml_text(model.joint_names, t, P, V, A), "csv": fuzz.csv_text(model.joint_names, t, P)}


def judged(rep):
    """A verdict with reasons that say something, and a report that is strict JSON."""
    assert rep.verdict in (PASS, FAIL, INVALID)
    if rep.verdict == PASS:
        assert rep.reasons == []
    else:
        assert rep.reasons and all(isinstance(r, str) and len(r) > 10 for r in rep.reasons)
    if rep.verdict == INVALID:
        assert len(rep.reasons) == 1 and rep.reasons[0].startswith("input: ")
    d = json.loads(rep.to_json())
    assert d["verdict"] == rep.verdict
    return rep.verdict


def test_fuzz_text_files(model, base, tmp_path):
    rng = np.random.default_rng(20261213)
    seen = {PASS: 0, FAIL: 0, INVALID: 0}
    for i in range(200):
        kind = "yaml" if i % 2 == 0 else "csv"
        text = fuzz.mutate_text(rng, base[kind])
        path = tmp_path / f"f{i}.{kind}"
        path.write_text(text)
        v = judged(validate_file(str(path), model, **FAST))
        seen[v] += 1
        if v == INVALID:
            assert str(path) in validate_file(str(path), model, **FAST).reasons[0]
    assert seen[INVALID] > 20 and seen[PASS] + seen[FAIL] > 20, seen


def test_fuzz_bytes_and_odd_files(model, tmp_path):
    rng = np.random.default_rng(7)
    for i in range(40):
        ext = [".yaml", ".csv", ".bag", ".txt"][i % 4]
        path = tmp_path / f"b{i}{ext}"
        path.write_bytes(bytes(rng.integers(0, 256, int(rng.integers(0, 400)), dtype=np.uint8)))
        assert judged(validate_file(str(path), model, **FAST)) == INVALID
    for text in ("", "---\n", "[]", "42", "joint_names: []\npoints: []\n", "header: {}\n",
                 "time\n", "time,a\n1,2\n", ":\n:\n"):
        for ext in (".yaml", ".csv"):
            path = tmp_path / f"odd{ext}"
            path.write_text(text)
            assert judged(validate_file(str(path), model, **FAST)) == INVALID
    assert judged(validate_file(str(tmp_path / "plan.xyz"), model)) == INVALID
    assert judged(validate_file(str(tmp_path), model)) == INVALID


def test_fuzz_random_arrays(model):
    rng = np.random.default_rng(42)
    seen = {PASS: 0, FAIL: 0, INVALID: 0}
    for _ in range(150):
        names, t, P, V, A = fuzz.random_arrays(rng, model)
        seen[judged(validate_arrays(names, t, P, V, A, model=model, **FAST))] += 1
    assert seen[FAIL] > 50 and seen[INVALID] > 0 and seen[PASS] > 0, seen


def test_fuzz_random_arrays_dynamic(model):
    """A few random plans through the simulator as well (short ones; FAIL or PASS, never a crash)."""
    rng = np.random.default_rng(3)
    done = 0
    while done < 4:
        names, t, P, V, A = fuzz.random_arrays(rng, model, max_points=10)
        if not np.all(np.isfinite(t)) or t[-1] > 3.0:
            continue
        rep = validate_arrays(names, t, P, V, A, model=model, dynamic="always", max_samples=2000,
                              collision_samples=300, settle_time=0.3)
        judged(rep)
        done += 1
