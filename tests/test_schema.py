"""The trajectory schema: one definition that the recorder, the writer and the reader share."""

import json
import math

import pytest

import sim
from sim.outputs import write_csv, write_summary
from sim.schema import COLUMNS, PHASE_NAMES, REQUIRED_COLUMNS, SCHEMA, Phase, Status, format_value


@pytest.fixture(scope="module")
def short_result():
    return sim.simulate("com-zmp", "qp", "physical", t_max=1.0)


def test_schema_columns_are_named_once_with_meaning_and_unit():
    assert len(set(COLUMNS)) == len(COLUMNS) == len(SCHEMA)
    assert COLUMNS[:2] == ("t", "phase") and set(REQUIRED_COLUMNS) <= set(COLUMNS)
    assert all(column.meaning for column in SCHEMA)
    units = {column.name: column.unit for column in SCHEMA}
    assert units["q_xF"] == "m" and units["v_beta"] == "rad/s" and units["a_zF"] == "m/s^2"
    assert units["tau_gamma"] == "N m" and units["grf_z"] == "N"


def test_phase_and_status_are_their_plain_names():
    assert PHASE_NAMES == ("push_off", "flight", "landing", "rest", "fallen")
    assert [s.value for s in Status] == [
        "landed",
        "fallen",
        "slipped",
        "timed_out",
        # issue 27: what "fallen" had also stood for
        "range_exceeded",
        "limits_infeasible",
        "solver_failed",
    ]
    assert Phase.PUSH_OFF == "push_off" and Status.LANDED == "landed"
    assert format_value(Phase.FLIGHT) == "flight" and type(format_value(Phase.FLIGHT)) is str
    assert json.dumps({"status": Status.SLIPPED}) == '{"status": "slipped"}'
    assert format_value(math.nan) == "nan" and format_value(0.1) == "0.1"


def test_recorder_rows_follow_the_schema(short_result):
    assert tuple(short_result.columns) == COLUMNS
    assert all(len(row) == len(COLUMNS) for row in short_result.rows)
    assert set(short_result.column("phase")) <= set(PHASE_NAMES)


def test_writer_then_reader_gives_the_same_columns_and_values(short_result, tmp_path):
    write_csv(short_result, tmp_path / "trajectory.csv")
    write_summary(short_result, tmp_path / "summary.json")
    loaded = sim.load_trajectory(tmp_path)
    assert loaded.columns == short_result.columns
    assert len(loaded.rows) == len(short_result.rows)
    for ours, theirs in zip(loaded.rows, short_result.rows, strict=True):
        assert ours[1] == theirs[1] and isinstance(ours[1], Phase)
        for a, b in zip(ours[2:], theirs[2:], strict=True):
            assert a == b or (math.isnan(a) and math.isnan(b))  # bit for bit
        assert ours[0] == theirs[0]
    assert loaded.status == short_result.status
