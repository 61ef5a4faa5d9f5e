import numpy as np
import pytest

import wbc


@pytest.fixture(scope="session")
def models():
    return wbc.jumper.load_models()


def random_stance_state(rng, speed=1.0):
    """A random stance state inside human joint ranges (toe hinge: heel up)."""
    q = np.array(
        [
            rng.uniform(0.05, 1.2),
            rng.uniform(-0.85, 0.5),
            rng.uniform(-2.3, -0.15),
            rng.uniform(-0.5, 2.0),
        ]
    )
    v = rng.normal(scale=speed, size=4)
    return q, v


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


# -- issue 27's must-show: every jumper trajectory.csv the suite writes keeps its joints in range
JOINTS = ("beta", "gamma", "delta")  # ankle, knee, hip


def _check_written_trajectories(root) -> list[str]:
    """What is wrong with the trajectories under ``root``: a row of a joint past its range (to
    1e-9 rad), or with limits on a torque past its scaled effort (1e-9 relative); the last row
    of a failed run (the state past its failure) excepted. [] when nothing is."""
    import csv
    import json
    from pathlib import Path

    from sim.schema import FAILED

    found, models = [], wbc.jumper.load_models()
    lower, upper, effort = models.lower_limit, models.upper_limit, models.effort_limit
    for path in sorted(Path(root).rglob("trajectory.csv")):
        summary_path = path.with_name("summary.json")
        if not summary_path.exists():
            continue
        summary = json.loads(summary_path.read_text())
        if not isinstance(summary, dict):  # not a run's summary
            continue
        with path.open(newline="") as f:
            reader = csv.reader(f)
            header = next(reader, [])
            if not all(f"q_{j}" in header for j in JOINTS):
                continue  # a humanoid's trajectory: another body
            rows = list(reader)
        if summary.get("status") in FAILED:
            rows = rows[:-1]
        if not rows:
            continue
        q = np.array([[float(r[header.index(f"q_{j}")]) for j in JOINTS] for r in rows])
        out = (q < lower - 1e-9) | (q > upper + 1e-9)
        if out.any():
            k = int(np.argwhere(out)[0][0])
            found.append(f"{path}: row {k + 1} {q[k]} outside {lower}..{upper}")
        if summary.get("limits"):
            bound = summary["effort_scale"] * effort * (1 + 1e-9)
            tau = np.array([[float(r[header.index(f"tau_{j}")]) for j in JOINTS] for r in rows])
            over = np.abs(tau) > bound
            if over.any():
                k = int(np.argwhere(over)[0][0])
                found.append(f"{path}: row {k + 1} torques {tau[k]} over {bound}")
    return found


@pytest.fixture(scope="session", autouse=True)
def every_written_trajectory_is_inside_the_bodys_limits(tmp_path_factory):
    """After the session's tests: every jumper run any test wrote under pytest's temporary
    folders kept its joints in their ranges, and its torques in their efforts where the limits
    were on; a run that could not ended as failed (range_exceeded, limits_infeasible, ...)."""
    yield
    found = _check_written_trajectories(tmp_path_factory.getbasetemp())
    assert not found, "\n".join(found[:20])


# -- `make test`'s two workers (pytest-xdist, --dist loadfile --no-loadscope-reorder) take the
# files in this order: the heaviest first, so that the last file to start is a short one. xdist
# would otherwise order the files by their number of tests, and the notebooks' nine tests (a
# fifth of the suite's time) started when one worker had ~2 minutes left: that worker then
# waited. Measured per-file times (junit, this machine): notebooks 258 s, humanoid_jump 173,
# optimal 168, sweep 146, viewer 75, ownership 66, sweep_hardening 56; the rest under 35 each.
# The order changes only how long the suite takes, never what it runs.
HEAVIEST_FIRST = (
    "test_notebooks.py",
    "test_humanoid_jump.py",
    "test_optimal.py",
    "test_sweep.py",
    "test_viewer.py",
    "test_ownership.py",
    "test_sweep_hardening.py",
)


def pytest_collection_modifyitems(config, items):
    rank = {name: k for k, name in enumerate(HEAVIEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: the rest as found
