"""A property over output folders (issue 31): whatever the user keeps in ``--out`` (files and
folders, hidden names, names that look like jumper's temporaries, names that are jumper's
outputs), a run leaves each of them byte for byte as it was, or stops before touching anything.
"""

import os
import re
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from sim import outputs
from sim.cli import main
from sim.sweeps import FILES as SWEEP_FILES

RUNS = {
    "simulate": ["simulate", "--t-max", "0.3", "--no-animation"],
    # --resume: an earlier sweep in the folder is completed (not refused as another's)
    "sweep": ["sweep", "--grid", "t_max=0.3", "--workers", "1", "--quiet", "--resume"],
}
OWN_NAMES = {"simulate": outputs.CASE_FILES, "sweep": SWEEP_FILES}

_WORD = st.text("abcdefghijklmnopqrstuvwxyz0123456789_-", min_size=1, max_size=10)
_TOKEN = st.text("abcdefghijklmnopqrstuvwxyz0123456789_", min_size=1, max_size=12)
_PID = st.one_of(st.integers(1, 2**22), st.just(os.getpid()))


def _look_alike(kind, pid, token, word):
    return {
        "staging": f".staging-jumper-{pid}-{token}",
        "probe": f".probe-jumper-{pid}-{token}",
        "tmp": f".{word}.jumper-{pid}-{token}.tmp",
        "unmarked": f".staging-{pid}-{token}",
        "dotted": f".{word}.{pid}-{token}",
    }[kind]


def names(command):
    return st.one_of(
        _WORD,
        _WORD.map(lambda w: "." + w),
        st.builds(
            _look_alike,
            st.sampled_from(["staging", "probe", "tmp", "unmarked", "dotted"]),
            _PID,
            _TOKEN,
            _WORD,
        ),
        st.sampled_from(OWN_NAMES[command]),  # the user's own file at one of jumper's names
    )


def is_debris(name):
    """A name jumper made for a temporary whose writer is gone: jumper's own, removed by design."""
    match = outputs.files.DEBRIS.match(name)
    return match is not None and not outputs.files.alive(int(match["pid"] or match["pid_tmp"]))


def entries(command):
    entry = st.tuples(names(command), st.booleans(), st.binary(max_size=40))
    return st.lists(entry, max_size=6, unique_by=lambda e: e[0])


def snapshot(folder: Path):
    """Each path under ``folder``: its bytes, or None for a folder."""
    return {
        str(p.relative_to(folder)): (None if p.is_dir() else p.read_bytes())
        for p in folder.rglob("*")
    }


@pytest.fixture(scope="module")
def earlier(tmp_path_factory):
    """An earlier run's folder per command, copied in where the example says so."""
    made = {}
    for command, args in RUNS.items():
        out = tmp_path_factory.mktemp("earlier") / command
        assert main([*args, "--out", str(out)]) == 0
        made[command] = out
    return made


@pytest.mark.parametrize("command", sorted(RUNS))
@settings(
    max_examples=6,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data())
def test_a_run_leaves_the_users_files_or_touches_nothing(tmp_path, capsys, earlier, command, data):
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"
    if data.draw(st.booleans(), label="earlier run"):
        shutil.copytree(earlier[command], out)
    out.mkdir(exist_ok=True)
    users = data.draw(entries(command), label="user entries")
    assume(not any(is_debris(name) for name, _, _ in users))
    for name, folder, content in users:
        path = out / name
        if path.exists():  # one of the earlier run's: the user's version replaces it
            path.unlink()
        if folder:
            path.mkdir()
            (path / "inside.txt").write_bytes(content)
        else:
            path.write_bytes(content)
    before = snapshot(out)
    mine = {k: v for k, v in before.items() if Path(k).parts[0] in {n for n, _, _ in users}}
    capsys.readouterr()
    code = main([*RUNS[command], "--out", str(out)])
    err = capsys.readouterr().err
    after = snapshot(out)
    if code == 2:
        event("stopped")
        assert err.count("\n") == 1 and "Traceback" not in err, err
        assert after == before  # nothing touched: not one byte, not one name
    else:
        event("ran")
        assert code == 0, err
        assert {k: after.get(k, "gone") for k in mine} == mine  # each user entry as it was
        made = [n for n in set(after) - set(before) if re.match(r"\.(staging|probe)-jumper-", n)]
        assert not made  # and no temporary of its own left behind
