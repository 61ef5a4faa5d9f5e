"""Smoke test of ``jumper bench --quick``: it runs and writes the documented keys.

No timing is asserted: timings belong in the benchmark, not in tests.
"""

import json
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_bench_quick_writes_json(tmp_path):
    out = tmp_path / "bench.json"
    proc = subprocess.run(
        [sys.executable, "-m", "sim.cli", "bench", "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out.read_text())
    for key in (
        "closed_form_step_us",
        "qp_step_us",
        "qp_over_closed_form",
        "qp_breakdown",
        "sim",
        "sim_realtime_factor",
        "peers",
        "scaling",
        "qp_backends",
        "machine",
        "talos_step_us",
        "cli_simulate_s",
        "sim_realtime_factor_over_mujoco",
    ):
        assert key in data, key
    mujoco = data["peers"]["mujoco"]  # the same body, stepped by MuJoCo in the same run
    assert mujoco["available"] and mujoco["step_us"] > 0 and mujoco["steps"] > 1000
    assert data["sim_realtime_factor_over_mujoco"] == pytest.approx(
        data["sim_realtime_factor"] / mujoco["realtime_factor"]
    )
    assert data["cli_simulate_files_only_s"] < data["cli_simulate_s"]
    assert data["talos"]["jumper"]["talos_run_step_us"] > 0  # the balance runs' states too
    for name in ("placo", "tsid"):
        peer = data["peers"][name]
        assert ("step_us" in peer and "ratio_to_ours" in peer) or (
            peer["available"] is False and peer["how_to_install"]
        )
    assert {"ur5", "solo12", "talos", "g1"} <= {s["robot"] for s in data["scaling"]}
    for entry in data["scaling"]:
        assert set(entry) >= {"robot", "nv", "qp_step_us", "python_step_us"}
    assert "proxsuite_dense_warm" in data["qp_backends"]["solvers"]
    assert "closed form" in proc.stdout


def test_bench_outside_a_source_checkout_is_one_error_line(tmp_path, monkeypatch, capsys):
    from sim import cli
    from sim.cli import bench

    monkeypatch.setattr(bench, "BENCHMARKS_DIR", tmp_path / "benchmarks")
    assert cli.main(["bench", "--quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("jumper: error: ")
    assert "source checkout" in err
