"""docs/coming-from.md: its jumper code runs, and its answer obeys Newton's law."""

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

PAGE = Path(__file__).resolve().parent.parent / "docs" / "coming-from.md"


def jumper_blocks() -> list[str]:
    return re.findall(r"```python jumper\n(.*?)```", PAGE.read_text(), re.S)


def test_the_page_has_its_jumper_code_and_the_three_peers():
    text = PAGE.read_text()
    assert len(jumper_blocks()) == 1
    for peer in ("## TSID", "## PlaCo", "## pink", "## jumper"):
        assert peer in text


@pytest.fixture(scope="module")
def page_run():
    namespace: dict = {}
    exec(compile(jumper_blocks()[0], str(PAGE), "exec"), namespace)  # noqa: S102
    return namespace


def test_the_jumper_block_balances_talos_within_its_limits(page_run):
    """The soles carry the weight (Newton: Σ f_z = m (g + c̈_z)), the COM is held (c̈ ≈ 0),
    each wrench is in its cone and its sole, and every torque within its effort."""
    res, model, q0 = page_run["res"], page_run["model"], page_run["q0"]
    assert res.status.value == "solved"
    data = model.createData()
    pin.computeAllTerms(model, data, q0, np.zeros(model.nv))
    mass = data.mass[0]
    com_acc = pin.jacobianCenterOfMass(model, data, q0) @ res.qdd  # v = 0: no drift term
    forces = [np.asarray(res.forces[side]) for side in ("left", "right")]
    world_f = np.zeros(3)  # each wrench is in its sole's frame (LOCAL): to the world's axes
    for f, sole in zip(forces, page_run["h"].soles, strict=True):
        frame = model.getFrameId(sole.frame)
        world_f += pin.updateFramePlacement(model, data, frame).rotation @ f[:3]
    gravity = -model.gravity.linear[2]
    newton = mass * (np.array([0.0, 0.0, gravity]) + com_acc)
    np.testing.assert_allclose(world_f, newton, rtol=1e-9, atol=1e-6)  # [N]
    assert np.abs(com_acc).max() < 1e-3  # held where it stands
    effort = model.effortLimit[6:]
    assert np.all(np.abs(res.tau[6:]) <= effort + 1e-9)
    for f, sole in zip(forces, page_run["h"].soles, strict=True):
        fx, fy, fz, mx, my, mz = f
        assert fz >= 10.0 - 1e-9 and abs(fx) <= 0.7 * fz + 1e-9 and abs(fy) <= 0.7 * fz + 1e-9
        cop = (-my / fz, mx / fz)  # in the sole's frame, from its centre
        assert abs(cop[0]) <= sole.length / 2 + 1e-9 and abs(cop[1]) <= sole.width / 2 + 1e-9
    assert res.dynamics_residual < 1e-8
