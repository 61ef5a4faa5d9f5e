"""Issue 28, item 3: the paper's controller at its best (sim.optimal.paper_best), CMA-ES over its
push-off's parameters with every case run on a sweep's executor.

Checked: the same seed gives the same candidates and rows (every case deterministic to the
byte); the best case re-simulated gives the same row, and its torques are within the scaled
efforts in every phase (from its own summary, not the search's verdict); a row over an effort
does not count; the random push-offs stop at exactly the feasible count asked; the command
writes whole files that it owns, and refuses bad input in one line.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

import wbc
from sim.exceptions import InvalidParameter
from sim.optimal import paper_best as pb
from sim.sweeps import SUMMARY_COLUMNS, run_case


@pytest.fixture(scope="module")
def search():
    return pb.paper_best(0.8, "physical", seed=3, generations=2, popsize=6, workers=2)


def test_the_same_seed_gives_the_same_search(search):
    again = pb.paper_best(0.8, "physical", seed=3, generations=2, popsize=6, workers=1)
    assert again.rows == search.rows  # other workers, same rows to the byte
    assert again.parameters == search.parameters and again.apex == search.apex
    other = pb.paper_best(0.8, "physical", seed=4, generations=1, popsize=6, workers=2)
    assert other.rows[0][2:6] != search.rows[0][2:6]  # another seed, other candidates
    assert [r[0] for r in search.rows] == ["0"] * 6 + ["1"] * 6


def test_the_best_re_simulated_gives_the_same_row_within_the_scaled_efforts(search):
    assert search.parameters, "no feasible candidate"
    row = run_case(int(search.best_row()[0]), search.values(), list(pb.SEARCH))
    assert row == search.best_row()
    s = search.simulate().summary
    assert s["apex_com_z"] == search.apex
    assert s["status"] in ("landed", "fallen") and s["touchdown_time"] is not None
    efforts = wbc.jumper.load_models().effort_limit * 0.8
    peaks = np.array([s["peak_joint_torque"][j] for j in ("ankle", "knee", "hip")])
    assert np.all(peaks <= efforts * (1 + 1e-9)), (peaks, efforts)
    apexes = search.apexes()
    assert len(apexes) == len(search.feasible_rows) and apexes.max() == search.apex


def test_a_row_over_an_effort_or_without_a_flight_does_not_count(search):
    row = list(search.best_row())
    assert pb.feasible(row, 0.8)
    knee = 1 + len(pb.SEARCH) + 2 + SUMMARY_COLUMNS.index("peak_tau_knee")
    bound = float(wbc.jumper.load_models().effort_limit[1] * 0.8)
    for value, counts in ((bound, True), (bound * (1 + 1e-6), False)):
        row[knee] = repr(value)
        assert pb.feasible(row, 0.8) is counts
    row = list(search.best_row())
    row[1 + len(pb.SEARCH) + 2 + SUMMARY_COLUMNS.index("touchdown_time")] = ""
    assert not pb.feasible(row, 0.8)
    assert not pb.feasible([*search.best_row()[:5], "error", "x", *[""] * len(SUMMARY_COLUMNS)])


def test_random_push_offs_stop_at_the_feasible_count():
    first = pb.random_push_offs(1.0, "physical", feasible_count=3, seed=5, batch=4, workers=2)
    assert len(first.feasible_rows) == 3 and first.rows[-1][-1] == "true"
    again = pb.random_push_offs(1.0, "physical", feasible_count=3, seed=5, batch=4, workers=2)
    assert again.rows == first.rows and first.apex == first.apexes().max()
    with pytest.raises(InvalidParameter, match=r"^most = 12: .* of 12 were feasible"):
        pb.random_push_offs(1.0, "physical", feasible_count=12, seed=5, batch=12, most=12)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"effort_scale": 0.0}, "effort_scale"),
        ({"effort_scale": 1.5}, "effort_scale"),
        ({"contact": "sticky"}, "contact"),
        ({"seed": 0}, "seed"),
        ({"popsize": 2}, "popsize"),
        ({"generations": True}, "generations"),
        ({"sigma": 1.0}, "sigma"),
    ],
)
def test_bad_arguments_name_themselves(kwargs, field):
    with pytest.raises(InvalidParameter, match=f"^{field} = "):
        pb.paper_best(**kwargs)


def _cli(*args):
    cmd = [sys.executable, "-m", "sim.cli", "optimize", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_cli_writes_the_search_and_its_best_and_refuses_bad_input(tmp_path):
    out = tmp_path / "best"
    args = ["--paper-best", "--generations", "1", "--popsize", "4", "--no-animation"]
    proc = _cli(*args, "--effort-scale", "0.9", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "CMA-ES (physical, efforts x 0.9): 4 candidates" in proc.stdout
    info = json.loads((out / "search.json").read_text())
    table = (out / "search.csv").read_text().splitlines()
    assert table[0].split(",") == list(pb.COLUMNS) and len(table) == 5
    assert info["method"] == "cma-es" and info["candidates"] == 4
    assert info["fixed"]["effort_scale"] == 0.9
    import hashlib

    assert (
        info["files"]["search.csv"] == hashlib.sha256((out / "search.csv").read_bytes()).hexdigest()
    )
    if info["feasible"]:
        summary = json.loads((out / "best" / "summary.json").read_text())
        assert summary["apex_com_z"] == info["apex"]
    rerun = _cli(*args, "--out", str(out))  # its own files: replaced
    assert rerun.returncode == 0, rerun.stderr
    (out / "search.csv").write_text("mine\n")  # edited: refused, left as it is
    refused = _cli(*args, "--out", str(out))
    assert refused.returncode == 2 and "search.csv" in refused.stderr, refused.stderr
    assert (out / "search.csv").read_text() == "mine\n"
    for bad_args, text in (
        (["--paper-best", "--popsize", "2"], "popsize = 2"),
        (["--paper-best", "--seed", "0"], "seed = 0"),
        (["--random", "0"], "feasible_count = 0"),
        (["--paper-best", "--random", "3"], "not allowed with"),
    ):
        bad = tmp_path / "bad"
        proc = _cli(*bad_args, "--out", str(bad))
        assert proc.returncode == 2 and text in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
        assert not bad.exists()
