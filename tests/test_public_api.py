"""The public API: each package's ``__all__`` is the README's list, and moved names warn once."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

import sim
import wbc

README = Path(__file__).resolve().parent.parent / "README.md"


def readme_lists() -> dict[str, set[str]]:
    """The names the README's "The public API" section lists for each package."""
    text = README.read_text()
    section = text.split("### The public API", 1)[1].split("\n### ", 1)[0]
    lists: dict[str, set[str]] = {}
    for item in re.split(r"\n- ", section)[1:]:
        head = re.match(r"`([\w.]+)`", item)
        assert head, item
        body = item.split("\n\n", 1)[0]
        names = set(re.findall(r"`([\w.]+)`", body)) - {head.group(1)}
        names |= {"paper", "jumper"} if head.group(1) == "wbc" else set()
        lists[head.group(1)] = names
    return lists


@pytest.mark.parametrize("module", [wbc, wbc.paper, wbc.jumper, sim], ids=lambda m: m.__name__)
def test_the_readme_lists_each_package_s_all(module):
    listed = readme_lists()[module.__name__]
    exported = set(module.__all__)
    assert listed == exported, (
        f"README lists but {module.__name__} does not export: {sorted(listed - exported)}; "
        f"exported but not listed: {sorted(exported - listed)}"
    )
    for name in module.__all__:
        assert hasattr(module, name), name


def test_wbc_exports_the_generic_stack_only():
    assert not set(wbc.paper.__all__) & set(wbc.__all__)
    assert not set(wbc.jumper.__all__) & set(wbc.__all__)
    assert len(wbc.__all__) < 64


OLD_NAMES = """
import warnings
warnings.simplefilter("always")
import wbc, sim
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    first = wbc.load_models
    second = wbc.load_models
    closed = wbc.com_control
    from sim.simulate import JumpParameters, initial_crouch
    from sim.simulate import JumpParameters as again
    from sim.controllers import PushOffController
    from sim.limit_controllers import PushOffLimitsController as limits
    from sim.phases import PushOff
assert PushOffController is sim.toe.controllers.PushOffController
assert limits is sim.toe.limit_controllers.PushOffLimitsController
assert PushOff is sim.toe.phases.PushOff
assert first is wbc.jumper.load_models and closed is wbc.paper.com_control
assert JumpParameters is sim.JumpParameters is again
assert initial_crouch is sim.simulator.initial_crouch
for w in caught:
    assert w.category is DeprecationWarning, w
    print(w.filename.endswith("<string>"), w.message)
"""


def test_old_names_keep_working_and_warn_once_each():
    # a fresh interpreter: each name warns once per process
    proc = subprocess.run(
        [sys.executable, "-c", OLD_NAMES], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines == [
        "True wbc.load_models is deprecated and will be removed after 0.1: "
        "use wbc.jumper.load_models",
        "True wbc.com_control is deprecated and will be removed after 0.1: "
        "use wbc.paper.com_control",
        "True sim.simulate.JumpParameters is deprecated and will be removed after 0.1: "
        "use sim.simulator.JumpParameters",
        "True sim.simulate.initial_crouch is deprecated and will be removed after 0.1: "
        "use sim.simulator.initial_crouch",
        "True sim.controllers.PushOffController is deprecated and will be removed after 0.1: "
        "use sim.toe.controllers.PushOffController",
        "True sim.limit_controllers.PushOffLimitsController is deprecated and will be removed "
        "after 0.1: use sim.toe.limit_controllers.PushOffLimitsController",
        "True sim.phases.PushOff is deprecated and will be removed after 0.1: "
        "use sim.toe.phases.PushOff",
    ], proc.stdout


def test_an_unknown_name_is_still_an_attribute_error():
    with pytest.raises(AttributeError, match="'wbc' has no attribute 'nothing'"):
        wbc.nothing  # noqa: B018
    with pytest.raises(ImportError):
        from sim.simulate import nothing  # noqa: F401


def test_import_sim_simulator_gives_the_module_and_sim_simulate_the_function():
    import sim.simulator

    assert callable(sim.simulate) and sim.simulate is sim.simulator.simulate
    assert type(sim.simulator).__name__ == "module"


def test_a_result_prints_as_one_short_line():
    """Issue 30: printing a JumpResult dumped every row (thousands of lines)."""
    result = sim.simulate("com-zmp", "qp", "ideal", t_max=0.3)
    text = repr(result)
    assert "\n" not in text and len(text) < 200, text
    assert "controller='com-zmp'" in text and "status='timed_out'" in text, text
    assert f"{len(result.rows)} rows x {len(result.columns)} columns" in text, text
    assert repr(wbc.ComTask("x")) == "ComTask(name='com_x', dim=1)"


def test_the_summary_says_which_jump_height_it_is():
    """Issue 30: summary.json's jump_height was measured, sweep.csv's the one asked for."""
    result = sim.simulate("com-zmp", "qp", "ideal", t_max=1.2, jump_height=0.3)
    s = result.summary
    assert s["requested_jump_height"] == 0.3 == s["parameters"]["jump_height"]
    measured = s["apex_com_z"] - s["takeoff_com_z"]
    assert s["measured_jump_height"] == pytest.approx(measured, abs=1e-12)
    assert s["jump_height"] == s["measured_jump_height"]  # the old name, one release
    assert abs(s["measured_jump_height"] - 0.3) < 0.01  # the QP in ideal contact tracks it


def test_a_run_logs_its_phases_and_its_end_on_jumper_loggers(caplog):
    """Issue 30: no logging. ``jumper.simulate``: each phase (DEBUG), the end (INFO)."""
    import logging

    with caplog.at_level(logging.DEBUG, logger="jumper"):
        result = sim.simulate("com-zmp", "qp", "physical")
    records = [r for r in caplog.records if r.name == "jumper.simulate"]
    phases = [r.getMessage().split(": ")[1] for r in records if r.levelno == logging.DEBUG]
    assert phases == ["push_off", "flight", "landing"]
    end = [r.getMessage() for r in records if r.levelno == logging.INFO]
    status = result.summary["status"]
    assert end == [
        f"com-zmp, physical contact, qp: {status} at t = {result.rows[-1][0]:.4f} s "
        f"({result.summary['reason']})"
    ]


def test_jumper_v_logs_to_stderr_and_leaves_no_handler(tmp_path, capsys):
    import logging

    from sim.cli import main

    before = list(logging.getLogger("jumper").handlers)
    assert main(["-v", "simulate", "--t-max", "0.3", "--no-animation", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "jumper: jumper.simulate: com-zmp, ideal contact, qp: timed_out at t = 0.3" in err
    assert logging.getLogger("jumper").handlers == before
