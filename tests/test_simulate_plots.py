"""Layout of the launch figures (:mod:`catapult.simulate.plots`): every title fits, no event label covers a curve.

Checked geometrically on the rendered figures: the window extent of each title lies inside the figure, and
the events' labels (a legend) do not intersect any axes, so they cannot hide a curve (the issue saw the release
label hide the rear-gap curve at 1.26-1.28 s and the Fig. 5 subtitle end in "...after releas").
"""

from __future__ import annotations

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from catapult.simulate import simulate_launch
from catapult.simulate.plots import FIGURES


@pytest.fixture(scope="module")
def rendered() -> dict[str, Figure]:
    result = simulate_launch(integrator="rk")
    figures = {}
    for stem, build in FIGURES.items():
        fig = build(result)
        FigureCanvasAgg(fig).draw()
        figures[stem] = fig
    return figures


@pytest.mark.parametrize("stem", list(FIGURES))
def test_titles_fit_inside_the_figure(rendered: dict[str, Figure], stem: str) -> None:
    fig = rendered[stem]
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    titles = [fig._suptitle] + [t for ax in fig.axes for t in (ax.title, ax._left_title, ax._right_title)]
    for title in titles:
        if title is None or not title.get_text():
            continue
        extent = title.get_window_extent(renderer)
        assert box.x0 <= extent.x0 and extent.x1 <= box.x1 + 0.5, (stem, title.get_text())
        assert box.y0 <= extent.y0 and extent.y1 <= box.y1 + 0.5, (stem, title.get_text())


@pytest.mark.parametrize("stem", list(FIGURES))
def test_event_labels_cover_no_axes(rendered: dict[str, Figure], stem: str) -> None:
    fig = rendered[stem]
    renderer = fig.canvas.get_renderer()
    assert fig.legends, "the events are named in a figure legend"
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any(label.startswith("release, t = ") for label in labels)
    legend = fig.legends[0].get_window_extent(renderer)
    for ax in fig.axes:
        assert not legend.overlaps(ax.get_window_extent(renderer)), (stem, labels)
    for ax in fig.axes:
        assert len(ax.texts) == 0, "no annotation inside the axes"
