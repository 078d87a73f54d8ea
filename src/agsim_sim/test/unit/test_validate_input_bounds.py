"""The validator CLI on hostile input (issue 13 rows 9, 10): a size limit, the C loader, a nesting bound;
each gives exit 2 'unreadable input' with the reason, never a traceback."""
import numpy as np
import pytest
import yaml

from agsim_sim.validate import fuzz, plan
from agsim_sim.validate.cli import main as cli_main
from agsim_sim.validate.plan import MAX_INPUT_BYTES, MAX_YAML_DEPTH, PlanError, load_plan, parse_yaml_text

NAMES = ["xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e", "joint_u", "joint_r", "joint_b",
         "joint_t"]


def _plan_text(points):
    t, P, V, A = fuzz.min_jerk(np.full(9, 0.3), np.full(9, 0.5), 10.0, points)
    return fuzz.yaml_text(NAMES, t, P, V, A)


def test_truncated_50mb_yaml_is_refused_by_size(tmp_path, capsys):
    text = _plan_text(200)
    head, body = text.split("points: \n", 1)
    block = body[: body.index("  - ", 10)]  # one point
    path = tmp_path / "big.yaml"
    with open(path, "w") as f:
        f.write(head + "points: \n")
        while f.tell() < 50 * 10 ** 6:
            f.write(block * 1000)
        f.write("  - \n    positions: [0.3, 0.3")  # truncated mid-point
    assert path.stat().st_size > MAX_INPUT_BYTES
    assert cli_main([str(path), "--no-dynamic"]) == 2
    err = capsys.readouterr().err
    assert "input limit of 16.0 MiB" in err and "MiB" in err, err
    with pytest.raises(PlanError) as e:
        load_plan(str(path), NAMES)
    assert e.value.field == "size"
    # a smaller limit refuses a small file the same way; within it the file is read
    small = tmp_path / "small.yaml"
    small.write_text(_plan_text(5))
    with pytest.raises(PlanError, match="over the input limit"):
        load_plan(str(small), NAMES, max_bytes=100)
    assert load_plan(str(small), NAMES).n_points == 5


def test_truncated_yaml_within_limit_names_the_line(tmp_path, capsys):
    text = _plan_text(2000)
    path = tmp_path / "cut.yaml"
    path.write_text(text[: len(text) // 2 + 7])
    assert cli_main([str(path), "--no-dynamic"]) == 2
    err = capsys.readouterr().err
    assert "line " in err and ("malformed YAML" in err or "expected" in err), err


def test_c_loader_used_when_available():
    if getattr(yaml, "__with_libyaml__", False):
        assert plan._LOADER is yaml.CSafeLoader


@pytest.mark.parametrize("loader", ["c", "python"])
@pytest.mark.parametrize("depth", [MAX_YAML_DEPTH + 2, 500, 5000])
def test_deep_nesting_is_unreadable_input_not_a_traceback(tmp_path, capsys, monkeypatch, loader, depth):
    if loader == "python":
        monkeypatch.setattr(plan, "_LOADER", yaml.SafeLoader)
    elif not getattr(yaml, "__with_libyaml__", False):
        pytest.skip("no libyaml")
    path = tmp_path / "deep.yaml"
    path.write_text("joint_names: " + "[" * depth + "]" * depth + "\npoints: []\n")
    assert cli_main([str(path), "--no-dynamic"]) == 2
    err = capsys.readouterr().err
    assert "nested" in err and "Traceback" not in err, err
    assert err.startswith("validate: input:"), err
    # mappings too
    path.write_text("{a: " * depth + "1" + "}" * depth + "\n")
    assert cli_main([str(path), "--no-dynamic"]) == 2
    assert "nested" in capsys.readouterr().err


def test_nesting_within_the_bound_still_reads():
    text = _plan_text(3)
    assert parse_yaml_text(text, NAMES).n_points == 3
