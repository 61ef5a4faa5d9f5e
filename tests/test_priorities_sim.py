"""``--limits --priorities``: the strict four-level stack against the weighted one in the jump."""

import json

import numpy as np
import pytest

import sim
from sim.cli import main


@pytest.fixture(scope="module")
def runs():
    out = {}
    for priorities in ("hard-soft", "strict", "weighted"):
        out[priorities, 1.0] = sim.simulate(limits=True, priorities=priorities)
        out[priorities, 0.6] = sim.simulate(limits=True, effort_scale=0.6, priorities=priorities)
    out["paper"] = sim.simulate()
    return out


def states(result):
    mask = result.phase_mask("push_off", "flight")
    return np.array([row[2:] for row in result.rows], dtype=float)[mask]


@pytest.mark.parametrize("priorities", ["strict", "weighted"])
def test_with_nothing_binding_every_stack_jumps_as_the_paper(runs, priorities):
    """At full effort no limit binds: push-off and flight equal the paper's QP run to 1e-8."""
    r, paper = runs[priorities, 1.0], runs["paper"]
    assert r.summary["priorities"] == priorities and "priorities" not in paper.summary
    a, b = states(paper), states(r)
    assert a.shape == b.shape
    np.testing.assert_allclose(b, a, rtol=1e-8, atol=1e-8)


def test_at_sixty_percent_the_strict_stack_keeps_the_zmp_and_the_weighted_one_does_not(runs):
    """The torques bind in push-off. Strict: the ZMP stays at the toe (level 1 met to 1e-9),
    the COM height gives (level 2), and it lands. Weighted: the ZMP leaves the toe by
    centimetres, and the robot falls."""
    strict, weighted = runs["strict", 0.6].summary, runs["weighted", 0.6].summary
    assert strict["active_limits"]["push_off"]["torque"] > 50
    assert weighted["active_limits"]["push_off"]["torque"] > 50
    assert strict["pushoff_max_abs_zmp_offset"] < 1e-9
    assert strict["pushoff_max_task_residual"]["zmp_x"] < 1e-9
    assert strict["pushoff_max_task_residual"]["com_x"] < 1e-9
    assert strict["pushoff_max_task_residual"]["com_z"] > 1.0
    assert strict["status"] == "landed", strict["reason"]
    assert weighted["pushoff_max_abs_zmp_offset"] > 0.05
    assert weighted["status"] == "fallen"
    # the two-level stack (the default) keeps the ZMP too, and the posture with the height
    hard_soft = runs["hard-soft", 0.6].summary
    assert hard_soft["pushoff_max_abs_zmp_offset"] < 1e-9 and hard_soft["status"] == "landed"
    assert (
        hard_soft["pushoff_max_task_residual"]["coupling_eq15"]
        < strict["pushoff_max_task_residual"]["coupling_eq15"]
    )


def test_cli_priorities(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["simulate", "--limits", "--effort-scale", "0.6", "--priorities", "strict"]
    assert main([*argv, "--out", str(out), "--no-animation"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["priorities"] == "strict" and s["status"] == "landed"
    capsys.readouterr()
    bad = tmp_path / "bad"
    assert main(["simulate", "--priorities", "strict", "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "give --limits too" in err, err
    assert not bad.exists()
    with pytest.raises(sim.InvalidParameter, match="priorities = 'strict'"):
        sim.simulate(priorities="strict")
    with pytest.raises(sim.SimError, match="priorities"):
        sim.simulate(limits=True, priorities="lexicographic")
