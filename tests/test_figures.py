"""Figures fit for a paper (issue 30), read back from the figures' own data."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import sim
from sim.viz import plots

FORCES = (
    "normal force f_z",
    "tangential force f_x",
    "normal force (total)",
    "toe",
    "heel",
    "tangential (total)",
)


@pytest.fixture(scope="module")
def runs():
    return {
        "com-ideal": sim.simulate("com", "qp", "ideal"),  # its ZMP diverges at take-off
        "com-zmp-physical": sim.simulate("com-zmp", "qp", "physical", limits=True),
        "human": sim.simulate("com-zmp", "qp", "physical", foot="human", limits=True),
    }


def _inside(box, point) -> bool:
    return box.x0 <= point[0] <= box.x1 and box.y0 <= point[1] <= box.y1


@pytest.mark.parametrize("run", ["com-ideal", "com-zmp-physical", "human"])
@pytest.mark.parametrize("figure", list(plots.FIGURES))
def test_no_legend_hides_data_and_every_force_peak_is_inside_its_axes(runs, run, figure):
    """The legend is outside every axes; the 2185 N push-off peak and the human landing's
    peak (3.1 body weights) are on their axes and under no legend."""
    figures = plots.case_figures(runs[run])
    fig = figures[f"{figure}.png"]
    try:
        fig.canvas.draw()
        assert all(ax.get_legend() is None for ax in fig.axes)  # none drawn over the data
        legends = [legend.get_window_extent() for legend in fig.legends]
        assert legends, "no legend"
        for ax in fig.axes:
            assert not any(box.overlaps(ax.get_window_extent()) for box in legends)
            for line in ax.get_lines():
                if line.get_label() not in FORCES:
                    continue
                x, y = (np.asarray(a, dtype=float) for a in line.get_data())
                k = int(np.nanargmax(np.abs(y)))
                low, high = ax.get_ylim()
                assert low <= y[k] <= high, (line.get_label(), y[k], (low, high))
                point = ax.transData.transform((x[k], y[k]))
                assert _inside(ax.get_window_extent(), point)
                assert not any(_inside(box, point) for box in legends), line.get_label()
    finally:
        for each in figures.values():
            plots.close(each)


@pytest.mark.parametrize("run", ["com-ideal", "com-zmp-physical", "human"])
def test_every_label_title_and_legend_is_inside_the_figure_and_over_no_other(runs, run):
    """The fixed margins (``sim.viz.figure.place``) hold what they are laid out for: each
    axes with its tick labels, labels, titles and second axis inside the figure, over no other
    axes and under no legend; the figure's title inside it, the legend too."""
    figures = plots.case_figures(runs[run])
    figures["side_by_side.png"] = plots.side_by_side({("com", "ideal"): runs[run]})
    try:
        for name, fig in figures.items():
            fig.canvas.draw()
            renderer = fig.canvas.get_renderer()
            page = fig.bbox
            legends = [legend.get_window_extent(renderer) for legend in fig.legends]
            boxes = [ax.get_tightbbox(renderer) for ax in fig.axes]
            texts = [text.get_window_extent(renderer) for text in fig.texts if text.get_text()]
            for box in [*legends, *boxes, *texts]:
                assert page.x0 - 1 <= box.x0 and box.x1 <= page.x1 + 1, (name, box, page)
                assert page.y0 - 1 <= box.y0 and box.y1 <= page.y1 + 1, (name, box, page)
            for i, box in enumerate(boxes):
                assert not any(box.overlaps(each) for each in legends), (name, i)
                assert not any(box.overlaps(each) for each in texts), (name, i)
                for other in boxes[i + 1 :]:
                    assert not box.overlaps(other), (name, i, box, other)
    finally:
        for each in figures.values():
            plots.close(each)


def test_the_diverging_zmp_is_clipped_with_its_note(runs):
    """com-ideal's ZMP reaches 13 m from the toe as its normal force vanishes at take-off:
    the axis shows ±300 mm, the points beyond are marked at its edge and a note says so."""
    fig = plots.ground_figure(runs["com-ideal"])
    try:
        bottom = fig.axes[1]
        low, high = bottom.get_ylim()
        assert (low, high) == pytest.approx((-330.0, 330.0))
        zmp = next(li for li in bottom.get_lines() if li.get_label() == "x_zmp - x_toe")
        assert np.nanmax(np.abs(zmp.get_ydata())) > 10_000  # the data are kept, unclipped
        edge = next(li for li in bottom.get_lines() if "clipped" in li.get_label())
        assert len(edge.get_ydata()) > 0 and np.all(np.abs(edge.get_ydata()) <= high)
        notes = [t.get_text() for t in bottom.texts]
        assert any(n.startswith("clipped at ±300 mm: the ZMP reaches 12,") for n in notes), notes
    finally:
        plots.close(fig)
    fig = plots.ground_figure(runs["com-zmp-physical"])  # at the toe: nothing clipped
    try:
        assert not fig.axes[1].texts and fig.axes[1].get_ylim()[1] < 330.0
    finally:
        plots.close(fig)


@pytest.mark.parametrize("run", ["com-zmp-physical", "human"])
def test_forces_are_in_newtons_with_body_weights_on_a_second_axis(runs, run):
    """Issue 30: the toe foot's forces were in N, the human foot's in body weights."""
    result = runs[run]
    fig = plots.ground_figure(result)
    try:
        top = fig.axes[0]
        assert top.get_ylabel() == "ground force [N]"
        line = next(li for li in top.get_lines() if li.get_label().startswith("normal force"))
        np.testing.assert_allclose(
            np.nanmax(line.get_ydata()), np.nanmax(result.column("grf_z")), rtol=1e-12
        )
        second = [a for a in top.child_axes if a.get_ylabel() == "[body weights]"]
        assert len(second) == 1
        weight = plots._weight(result)
        fig.canvas.draw()
        ticks = second[0].get_yticks()
        assert len(ticks) > 2
        # the second axis is the first divided by the weight
        assert second[0].get_ylim()[1] == pytest.approx(top.get_ylim()[1] / weight)
    finally:
        plots.close(fig)


def test_svg_and_pdf_figures_parse_and_are_the_same_bytes_twice(runs, tmp_path):
    from sim.outputs import write_figure

    result = runs["com-zmp-physical"]
    for kind in ("svg", "pdf"):
        paths = []
        for attempt in (1, 2):
            fig = plots.ground_figure(result)
            try:
                paths.append(write_figure(fig, tmp_path / f"ground{attempt}.{kind}"))
            finally:
                plots.close(fig)
        first, second = (p.read_bytes() for p in paths)
        assert first == second  # no time stamp, no random ids
        if kind == "svg":
            root = ET.fromstring(first)
            assert root.tag == "{http://www.w3.org/2000/svg}svg"
            texts = "".join(root.itertext())
            assert "ground force [N]" in texts and "[body weights]" in texts
        else:
            assert first.startswith(b"%PDF-") and first.rstrip().endswith(b"%%EOF")


def test_a_figure_file_of_another_kind_is_refused(runs, tmp_path):
    from sim.outputs import write_figure

    fig = plots.com_figure(runs["com-zmp-physical"])
    try:
        with pytest.raises(sim.OutputError, match="expected a suffix in png, svg, pdf"):
            write_figure(fig, tmp_path / "com.jpg")
    finally:
        plots.close(fig)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def three_scales():
    """A sweep over three effort scales and two heights (its rows, as sweep.csv reads)."""
    grid = {"effort_scale": [0.6, 0.8, 1.0], "jump_height": [0.2, 0.35], "limits": [True]}
    return sim.sweep(grid, workers=2), ["effort_scale", "jump_height", "limits"]


def test_a_sweep_map_with_three_effort_scales_shows_three_facets(three_scales):
    """Issue 30: the height map drew three effort scales on top of each other."""
    from sim.viz import sweep_plots

    frame, names = three_scales
    layout = sweep_plots.map_layout(frame, names, x="jump_height", facet="effort_scale")
    assert layout == sweep_plots.MapLayout("jump_height", None, "effort_scale")
    for fig in sweep_plots.sweep_figures(frame, names, layout).values():
        try:
            panels = [ax for ax in fig.axes if ax.get_title().startswith("effort_scale")]
            assert [ax.get_title() for ax in panels] == [
                f"effort_scale = {s}" for s in (0.6, 0.8, 1.0)
            ]
            for ax, scale in zip(panels, (0.6, 0.8, 1.0), strict=True):
                assert ax.get_xlabel() == "jump_height [m]"  # units on the axis
                rows = frame[frame.effort_scale == scale]
                xs = sorted(
                    float(x)
                    for c in [*ax.collections, *ax.get_lines()]
                    for x in (c.get_offsets()[:, 0] if hasattr(c, "get_offsets") else c.get_xdata())
                )
                assert xs == sorted(rows.jump_height), (scale, xs)  # its own cases, no other
            assert all(ax.get_legend() is None for ax in fig.axes)
        finally:
            plots.close(fig)


def test_the_default_map_facets_the_third_varied_parameter(three_scales):
    from sim.viz import sweep_plots

    frame, names = three_scales
    assert sweep_plots.map_layout(frame, names) == sweep_plots.MapLayout(
        "effort_scale", "jump_height", None
    )
    with pytest.raises(sim.SweepError, match="'mu' is not swept here"):
        sweep_plots.map_layout(frame, names, x="mu")
    with pytest.raises(sim.SweepError, match="--color 'status'"):
        sweep_plots.map_layout(frame, names, color="status")
    assert sweep_plots.axis_label("dt") == "dt [s]"
    assert sweep_plots.axis_label("limit_range_rate") == "limit_range_rate [1/s]"
    assert sweep_plots.axis_label("human_knee") == "human_knee [rad]"
    assert sweep_plots.axis_label("effort_scale") == "effort_scale"  # a ratio: no unit


def test_jumper_simulate_writes_its_figures_as_asked_and_a_rerun_replaces_them(tmp_path):
    """--figures svg writes SVGs; a rerun with --no-figures removes them (jumper's own), keeps
    a file that is not jumper's, and a foreign com.svg stops an SVG run before it starts."""
    from sim.cli import main

    out = tmp_path / "run"
    fast = ["simulate", "--t-max", "0.3", "--no-animation", "--out", str(out)]
    assert main([*fast, "--figures", "svg"]) == 0
    svgs = sorted(p.name for p in out.glob("*.svg"))
    assert svgs == sorted(f"{name}.svg" for name in plots.FIGURES)
    for name in svgs:
        ET.parse(out / name)  # each parses as XML
    (out / "notes.txt").write_text("mine")
    assert main([*fast, "--no-figures"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "summary.json", "trajectory.csv"]
    (out / "com.svg").write_text("<svg/>")  # not jumper's
    assert main([*fast, "--figures", "svg"]) == 2
    assert (out / "com.svg").read_text() == "<svg/>"
