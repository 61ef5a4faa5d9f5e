"""What a researcher reads: comparison.md as a Markdown table, the trajectory as a DataFrame,
no stray warnings."""

import warnings

import numpy as np
import pandas as pd
import pytest
from markdown_it import MarkdownIt

import sim
import wbc
from sim.outputs import comparison_table, over_limits, write_csv
from sim.schema import FAILED
from sim.toe.controllers import CONTROLLERS


@pytest.fixture(scope="module")
def six():
    return {
        (controller, contact): sim.simulate(controller, "qp", contact)
        for controller in CONTROLLERS
        for contact in ("ideal", "physical")
    }


def cells(tokens):
    """Per table row: its number of cells, as the Markdown renderer sees them."""
    counts, current = [], None
    for token in tokens:
        if token.type == "tr_open":
            current = 0
        elif token.type in ("th_open", "td_open"):
            current += 1
        elif token.type == "tr_close":
            counts.append(current)
    return counts


def test_comparison_md_renders_as_one_table_and_flags_the_limits(six):
    text = comparison_table(six)
    tokens = MarkdownIt("commonmark").enable("table").parse(text)
    assert [t.type for t in tokens].count("table_open") == 1
    counts = cells(tokens)
    assert len(counts) == 1 + len(six)  # the header and a row per case
    assert set(counts) == {counts[0]}, counts  # every row has the header's cell count
    html = MarkdownIt("commonmark").enable("table").render(text)
    assert "|grf_x|" in html  # the physical zmp run's reason, escaped, whole in its cell
    for (controller, contact), result in six.items():
        over = over_limits(result.summary)
        line = next(r for r in text.splitlines() if r.startswith(f"| {controller} | {contact} |"))
        for joint, torque, limit in over:
            assert f"{joint} {torque:.0f} > {limit:.0f}" in line
            assert torque > limit == result.summary["effort_limit"][joint]
        if not over:
            assert "| none |" in line
    # the cases: com-ideal's ankle and zmp-ideal's hip are above their limits
    assert [j for j, *_ in over_limits(six[("com", "ideal")].summary)][:1] == ["ankle"]
    assert "hip" in [j for j, *_ in over_limits(six[("zmp", "ideal")].summary)]
    assert over_limits(six[("com-zmp", "ideal")].summary) == []


def test_to_dataframe_is_the_csv_read_back(tmp_path):
    result = sim.simulate(t_max=0.8)
    frame = result.to_dataframe()
    assert list(frame.columns) == result.columns and len(frame) == len(result.rows)
    assert pd.api.types.is_string_dtype(frame["phase"])
    path = write_csv(result, tmp_path / "trajectory.csv")
    back = pd.read_csv(path)
    assert (back["phase"] == frame["phase"]).all()
    numbers = [c for c in result.columns if c != "phase"]
    assert np.array_equal(
        back[numbers].to_numpy(), frame[numbers].to_numpy(), equal_nan=True
    )  # bit for bit: full precision in the CSV
    assert frame["phase"].iloc[0] == "push_off"


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_a_non_finite_state_is_an_error_and_no_warning(bad):
    state = wbc.RobotState(wbc.jumper.load_models().stance)
    for q, v in ((np.array([bad, 0, 0, 0]), np.zeros(4)), (np.zeros(4), np.array([0, bad, 0, 0]))):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(wbc.InvalidInput, match="finite values"):
                state.update(q, v)


def line(fig, label):
    return next(li for ax in fig.axes for li in ax.get_lines() if li.get_label() == label)


def test_the_com_figure_shows_the_world_com_and_the_toe_offset_in_stance_only(six):
    from sim.viz import plots

    result = six[("zmp", "ideal")]
    fig = plots.com_figure(result)
    t = result.column("t")
    offset = line(fig, "x_com - x_toe (stance only)").get_ydata()
    stance = result.phase_mask("push_off", "landing", "rest")
    assert np.all(np.isnan(offset[~stance]))  # no toe offset in flight, where it is meaningless
    expected = 1e3 * (result.column("com_x") - result.column("q_xF"))
    np.testing.assert_allclose(offset[stance], expected[stance])
    world = line(fig, "x_com (world)").get_ydata()
    np.testing.assert_allclose(world, 1e3 * result.column("com_x"))
    # the ZMP-only drift (the paper's Fig. 3: ~13 mm at take-off) fills the axis in mm
    low, high = fig.axes[0].get_ylim()
    assert high - low < 200 and np.nanmax(offset[result.phase_mask("push_off")]) > 10
    takeoff = line(fig, "take-off").get_xdata()
    assert takeoff[0] == result.summary["takeoff_time"]
    assert line(fig, "fallen").get_xdata()[0] == t[-1]  # where the run ended, and how
    assert "zmp, ideal contact" in fig.axes[0].get_title()
    plots.close(fig)


def test_a_zero_toe_torque_reads_as_zero_and_limits_are_drawn(six):
    from sim.viz import plots

    fig = plots.torque_figure(six[("com-zmp", "physical")])
    low, high = fig.axes[0].get_ylim()
    assert low <= -1.0 and high >= 1.0  # not auto-scaled to 1e-11 of rounding
    plots.close(fig)
    result = six[("com", "ideal")]
    fig = plots.joints_figure(result)
    over = line(fig, "above the limit")  # the ankle's 511 N m of 400 is marked
    assert len(over.get_xdata()) > 0 and np.all(np.abs(over.get_ydata()) > 400)
    limits = [li.get_ydata()[0] for li in fig.axes[0].get_lines() if li.get_linestyle() == "--"]
    assert sorted(limits) == [-400.0, 400.0]
    plots.close(fig)
    fig = plots.ground_figure(six[("com-zmp", "physical")])
    fz = line(fig, "normal force f_z").get_ydata()
    flight = six[("com-zmp", "physical")].phase_mask("flight")
    assert np.all(np.isnan(fz[flight])) and np.nanmin(fz) > 0
    assert line(fig, "mu f_z (mu = 0.8)") is not None
    plots.close(fig)


def test_a_failed_runs_numbers_are_of_the_rows_before_its_failing_row(six):
    """The statistics stop at the event that ended the run; the row past it is reported whole."""
    # (com in physical contact: the ankle passes its stop before the body falls, issue 27)
    failed = {k: r for k, r in six.items() if r.status in FAILED}
    assert set(failed) == {
        ("com", "ideal"),
        ("com", "physical"),
        ("zmp", "ideal"),
        ("zmp", "physical"),
    }
    for r in failed.values():
        s = r.summary
        assert s["failing_row"] == dict(zip(r.columns, r.rows[-1], strict=True))
        before = slice(0, len(r.rows) - 1)
        stance = ~r.phase_mask("flight")[before]
        grf_z = r.column("grf_z")[before][stance]
        assert s["min_normal_force"] == grf_z.min()
        for joint, column in (("ankle", "tau_beta"), ("knee", "tau_gamma"), ("hip", "tau_delta")):
            assert s["peak_joint_torque"][joint] == np.abs(r.column(column)[before]).max()
    # the numbers: the ideal COM-only run's touchdown row needs the ground to pull
    # 4742 N and 4379 N m at the knee; they are its failing row's, not its statistics
    com_ideal = six[("com", "ideal")].summary
    assert com_ideal["failing_row"]["grf_z"] < -4000 and com_ideal["min_normal_force"] > 0
    assert (
        abs(com_ideal["failing_row"]["tau_gamma"]) > 4000 > com_ideal["peak_joint_torque"]["knee"]
    )
    # a slip's failing row is the one outside the cone; the rows before it are inside
    slipped = six[("zmp", "physical")].summary
    row = slipped["failing_row"]
    assert abs(row["grf_x"]) / row["grf_z"] > 0.8 >= slipped["max_friction_ratio"]
    for result in six.values():
        if result.status == "landed":
            assert "failing_row" not in result.summary
