"""The table store (torn lines, dedup, identity) and the outputs (Wilson interval, plots, page in Chromium)."""
import os

import numpy as np
import pytest

from agsim_sweep import browser, engine, outputs
from agsim_sweep.store import Store, StoreError

COLS = ["job_id", "index", "status", "value"]


def test_torn_last_line_is_ignored_and_last_row_of_an_id_wins(tmp_path):
    st = Store(str(tmp_path), COLS, "abc")
    st.write({"job_id": "a", "index": 0, "status": "killed", "value": ""})
    st.write({"job_id": "b", "index": 1, "status": "ok", "value": 2.5})
    st.close()
    st2 = Store(str(tmp_path), COLS, "abc")
    st2.write({"job_id": "a", "index": 0, "status": "ok", "value": 1.0})
    st2.close()
    with open(st2.part_path, "a") as f:
        f.write("c,2,ok,3.")                       # a kill in the middle of a write
    rows = st2.rows()
    assert sorted(rows) == ["a", "b"]
    assert rows["a"]["status"] == "ok" and float(rows["b"]["value"]) == 2.5
    _, merged = st2.merge()
    assert [r["job_id"] for r in merged] == ["a", "b"]
    with pytest.raises(StoreError, match="another sweep"):
        Store(str(tmp_path), COLS, "xyz")


@pytest.mark.parametrize("k,n,lo,hi", [(0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634), (10, 10, 0.7225, 1.0),
                                       (180, 200, 0.8506, 0.9343)])
def test_wilson_interval_against_published_values(k, n, lo, hi):
    a, b = outputs.wilson(k, n)
    assert a == pytest.approx(lo, abs=6e-4) and b == pytest.approx(hi, abs=6e-4)


def test_wilson_interval_brackets_the_proportion():
    rng = np.random.default_rng(0)
    for _ in range(200):
        n = int(rng.integers(1, 500))
        k = int(rng.integers(0, n + 1))
        a, b = outputs.wilson(k, n)
        assert 0 <= a <= k / n <= b <= 1


def _page_ok(path):
    rep = browser.check_page(path, timeout=90)
    assert rep.ok, (rep.errors, rep.broken_images)
    return rep


def test_browser_check_catches_broken_images_and_script_errors(tmp_path):
    (tmp_path / "bad.html").write_text('<html><body><img src="missing.png"><script>notDefined();</script>'
                                       "</body></html>")
    rep = browser.check_page(str(tmp_path / "bad.html"), timeout=90)
    assert not rep.ok
    assert [i["src"] for i in rep.broken_images] == ["missing.png"]
    assert any("notDefined" in e for e in rep.errors)


def test_workspace_page_loads_clean_in_chromium(tmp_path):
    from sweep_helpers import small_map
    sp = small_map(tmp_path / "map", n=(2, 1, 2), T=15)
    res = engine.run_sweep(sp, serial=True, progress=False, log=lambda s: None)
    assert res.outputs["html"] == os.path.join(sp.output_dir, "index.html")
    rep = _page_ok(res.outputs["html"])
    assert len(rep.images) == 1 and rep.images[0]["naturalWidth"] > 500


def test_monte_carlo_page_loads_clean_in_chromium(tmp_path, plan_file):
    from agsim_sweep import spec as S
    sp = S.check({"kind": "monte_carlo", "plan": plan_file, "runs": 3, "seed": 2,
                  "perturb": {"gains": 0.2, "payload": [0, 2], "start_delay": [0, 0.05]},
                  "tolerance": {"final": 0.005, "path": 0.05}, "output": {"dir": str(tmp_path / "mc")}})
    res = engine.run_sweep(sp, serial=True, progress=False, log=lambda s: None)
    assert res.ok == 3
    rep = _page_ok(res.outputs["html"])
    assert len(rep.images) == 2


def test_small_workspace_map_for_a_report(tmp_path):
    png = tmp_path / "small_map.png"
    res = outputs.small_workspace_map(str(png), n=(2, 1, 2), T=15)
    assert res.total == 4 and png.stat().st_size > 10000
    assert min(float(r["goal_z"]) for r in res.rows) == pytest.approx(outputs.WATER_Z)
