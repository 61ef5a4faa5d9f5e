"""Runs repeat byte for byte: the same trajectory.csv twice in one process and in another.

The cases of issue 24: the paper's six, ``--limits --effort-scale 0.7``, ``--priorities strict
--effort-scale 0.6`` and the human foot (physical contact, limits). The contact QP's answers
where a limit binds are ProxSuite's, whose point depends on where its workspace lies in memory
(AVX2 build): they are made exact on their face and canonical (:mod:`wbc.certify`) so that no
digit depends on it.
"""

import subprocess
import sys
from pathlib import Path

import pytest

CASES = [
    *[
        {"controller": c, "contact": k}
        for c in ("com", "zmp", "com-zmp")
        for k in ("ideal", "physical")
    ],
    {"contact": "physical", "limits": True, "effort_scale": 0.7},
    {"contact": "physical", "limits": True, "priorities": "strict", "effort_scale": 0.6},
    {"foot": "human", "contact": "physical", "limits": True},
]

SCRIPT = """
import hashlib, sys, tempfile
from pathlib import Path
import sim
from sim.outputs import write_csv
cases = {cases!r}
with tempfile.TemporaryDirectory() as tmp:
    for rep in range({reps}):
        for i, kw in enumerate(cases):
            path = Path(tmp) / f"{{rep}}-{{i}}.csv"
            write_csv(sim.simulate(**kw), path)
            print(rep, i, hashlib.sha256(path.read_bytes()).hexdigest())
"""


def digests(reps: int) -> dict[tuple[int, int], str]:
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(cases=CASES, reps=reps)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=Path(__file__).resolve().parent.parent,
    )
    assert proc.returncode == 0, proc.stderr
    out = {}
    for line in proc.stdout.split("\n"):
        if line.strip():
            rep, i, digest = line.split()
            out[int(rep), int(i)] = digest
    return out


@pytest.mark.slow
def test_each_case_repeats_byte_for_byte_in_one_process_and_in_another():
    first = digests(2)
    second = digests(1)
    for i, case in enumerate(CASES):
        assert first[0, i] == first[1, i], ("in one process", case)
        assert first[0, i] == second[0, i], ("in two processes", case)
