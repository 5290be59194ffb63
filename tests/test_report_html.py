"""The self-contained HTML report builder: embedded figures, escaping, no external loads."""

from __future__ import annotations

import base64
import io
from html.parser import HTMLParser

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import pytest

from gaitfsr.errors import InputError
from gaitfsr.report.html import (
    EmbeddedFigure,
    KeyValueBlock,
    Note,
    Report,
    ReportSection,
    TableBlock,
    Tone,
    embed_figure,
    format_percent,
    format_value,
    render_report,
    rows_to_table,
    write_report,
)


class _Collector(HTMLParser):
    """Collects tags, attributes and text; records any unbalanced closing tag."""

    VOID = frozenset({"meta", "img", "br", "hr", "link", "input"})

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.text: list[str] = []
        self.errors: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag: str) -> None:
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"unexpected </{tag}> (open: {self.stack[-3:]})")
            return
        self.stack.pop()

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def _parse(text: str) -> _Collector:
    parser = _Collector()
    parser.feed(text)
    parser.close()
    return parser


def _sample_figure() -> EmbeddedFigure:
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1, 2], [0, 1, 4], label="data")
    ax.set_xlabel("x")
    return embed_figure(fig, "A parabola", alt="three points of y = x squared")


def _report() -> Report:
    return Report(
        title="Trial <walk> & friends",
        meta=(("trial", "walk_01.c3d"), ("subject", "1.75 m, 70 kg")),
        sections=(
            ReportSection(
                "Summary",
                blocks=(
                    KeyValueBlock(rows=(("M_L,avg", "0.123", ""), ("GCT MAD", "-", "n/a"))),
                    Note("fewer than 3 strides: variability unavailable", Tone.WARNING),
                ),
                intro="Table 3 measures.",
            ),
            ReportSection(
                "Steps",
                blocks=(
                    rows_to_table(("step", "side"), [(1, "left"), (2, "right")], caption="steps"),
                    _sample_figure(),
                    _sample_figure(),
                ),
            ),
        ),
    )


def test_document_is_balanced_and_loads_nothing_external() -> None:
    text = render_report(_report())
    parsed = _parse(text)
    assert parsed.errors == []
    assert parsed.stack == []
    for tag, attrs in parsed.tags:
        assert tag not in {"script", "link", "iframe", "object"}
        for key in ("src", "href"):
            value = attrs.get(key)
            if value is not None:
                assert value.startswith(("data:image/png;base64,", "#")), (tag, value[:40])


def test_embedded_images_decode_to_the_rendered_figure() -> None:
    text = render_report(_report())
    images = [attrs for tag, attrs in _parse(text).tags if tag == "img"]
    assert len(images) == 2
    for attrs in images:
        src = attrs["src"] or ""
        raw = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert raw[:8] == b"\x89PNG\r\n\x1a\n"
        pixels = mpimg.imread(io.BytesIO(raw), format="png")
        height, width = pixels.shape[:2]
        assert width > 100 and height > 80
        assert pixels.std() > 0.01  # not a blank canvas
        assert attrs["alt"]


def test_figures_are_numbered_and_sections_linked() -> None:
    text = render_report(_report())
    assert "Figure 1. A parabola." in text and "Figure 2. A parabola." in text
    assert 'href="#summary"' in text and 'id="summary"' in text
    assert 'id="steps"' in text


def test_text_is_escaped() -> None:
    report = Report(
        title="<script>alert(1)</script>",
        sections=(ReportSection("S", blocks=(Note('a "quote" <b>'),)),),
    )
    text = render_report(report)
    assert "<script>" not in text
    assert "&lt;script&gt;" in text
    assert "&quot;quote&quot; &lt;b&gt;" in text


def test_numbers_right_aligned_text_not() -> None:
    text = render_report(_report())
    assert '<td class="num">0.123</td>' in text
    assert "<td>left</td>" in text


def test_empty_table_says_so() -> None:
    block = TableBlock(header=("step", "reason"), rows=(), empty_text="no invalid steps")
    text = render_report(Report("t", (ReportSection("Invalid", (block,)),)))
    assert '<td colspan="2">no invalid steps</td>' in text


def test_bad_blocks_are_refused() -> None:
    with pytest.raises(InputError, match="row 0 has 1 cells"):
        TableBlock(header=("a", "b"), rows=(("x",),))
    with pytest.raises(InputError, match="alt text"):
        EmbeddedFigure(title="t", png_base64="AAAA", alt="")
    with pytest.raises(InputError, match="empty image"):
        EmbeddedFigure(title="t", png_base64="", alt="a")


def test_write_report_needs_an_existing_folder(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match="does not exist"):
        write_report(_report(), tmp_path / "missing" / "report.html")
    path = write_report(_report(), tmp_path / "report.html")
    assert path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_formatting_helpers() -> None:
    assert format_value(None) == "-"
    assert format_value(float("nan")) == "-"
    assert format_value(0.123456, 3, "m") == "0.123 m"
    assert format_percent(0.895) == "89.5%"
    assert format_percent(None) == "-"


# ---------------------------------------------------------------------------------------
# The report's own figures (report/assess_figures.py): checked for content


def _legend_texts(ax) -> list[str]:  # type: ignore[no-untyped-def]
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


def test_spectrum_figure_marks_the_detected_frequency() -> None:
    import math

    import numpy as np

    from gaitfsr.mocap.platform import platform_spectra
    from gaitfsr.model.perturbation import PerturbationKind
    from gaitfsr.model.perturbation_condition import PerturbationCondition
    from gaitfsr.report.assess_figures import perturbation_spectrum_figure

    t = np.arange(1200) / 100.0
    cond = PerturbationCondition(PerturbationKind.COMBINED, 3.0, 0.06, math.radians(3))
    spectra = platform_spectra(
        t, 0.06 * np.sin(2 * np.pi * 3 * t), math.radians(3) * np.sin(2 * np.pi * 3 * t)
    )
    fig = perturbation_spectrum_figure(spectra, cond)
    ax_v, ax_p = fig.axes
    assert ax_v.get_xlabel() == "frequency (Hz)" and ax_v.get_ylabel() == "amplitude (cm)"
    assert ax_p.get_ylabel() == "amplitude (deg)"
    assert "detected 3.00 Hz" in _legend_texts(ax_v)
    assert "±6.0 cm" in fig.get_suptitle() and "±3.00°" in fig.get_suptitle()
    spectrum = ax_v.get_lines()[0]
    assert max(spectrum.get_ydata()) == pytest.approx(6.0, rel=0.05)  # cm
    assert max(ax_p.get_lines()[0].get_ydata()) == pytest.approx(3.0, rel=0.05)  # deg
    marker = ax_v.get_lines()[1]
    assert list(marker.get_xdata()) == [3.0, 3.0]


def test_step_margins_figure_plots_each_step() -> None:
    import numpy as np

    from gaitfsr.report.assess_figures import step_margins_figure

    t = np.array([0.5, 1.1, 1.7, 2.3])
    ml = np.array([0.10, -0.02, 0.08, 0.12])
    mu = np.array([0.05, 0.04, -0.01, 0.06])
    fig = step_margins_figure(t, ml, mu, ["left", "right", "left", "right"])
    top, bottom = fig.axes
    assert top.get_ylabel() == "M_L(n) (nd)" and bottom.get_ylabel() == "M_U(n) (nd)"
    assert bottom.get_xlabel() == "toe-off time (s)"
    np.testing.assert_array_equal(top.get_lines()[0].get_ydata(), ml)
    np.testing.assert_array_equal(bottom.get_lines()[0].get_ydata(), mu)
    points = np.concatenate([c.get_offsets() for c in top.collections if len(c.get_offsets())])
    assert sorted(points[:, 1]) == sorted(ml)
    assert _legend_texts(top) == ["left foot standing", "right foot standing"]
    with pytest.raises(InputError, match="stance_sides has 1 entries for 4 steps"):
        step_margins_figure(t, ml, mu, ["left"])
    with pytest.raises(InputError, match="m_upper has shape"):
        step_margins_figure(t, ml, mu[:2], ["left"] * 4)


def test_margin_of_stability_figure_shows_the_mean() -> None:
    import numpy as np

    from gaitfsr.report.assess_figures import margin_of_stability_figure

    b = np.array([0.05, 0.07, 0.06])
    fig = margin_of_stability_figure([1.0, 2.0, 3.0], b, ["left", "right", "left"])
    (ax,) = fig.axes
    assert ax.get_ylabel() == "b_min (cm)"
    assert "b_min,avg = 6.0 cm" in _legend_texts(ax)
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), 100 * b)
    assert embed_figure(fig, "b", alt="b per step").png_base64


def test_exfsr_strip_draws_every_step_and_marks_the_ones_outside() -> None:
    import numpy as np

    from gaitfsr.fsr.published.limits import FSRLimits, PolynomialLimit
    from gaitfsr.measures.exfsr import extended_fsr
    from gaitfsr.mocap.states import Side, StepState
    from gaitfsr.report.assess_figures import exfsr_strip_figure

    limits = FSRLimits(
        PolynomialLimit(0.0, -0.3, -0.3), PolynomialLimit(0.0, -0.25, 0.0), "test", {}
    )
    panels = []
    for k in range(14):
        t = np.linspace(0.0, 0.5, 20) + k
        x = np.linspace(-0.5, 0.8, 20)
        step = StepState(
            k,
            Side.LEFT if k % 2 else Side.RIGHT,
            t,
            x,
            np.full(20, 0.1),
            np.zeros(20),
            t[0],
            t[10],
            t[-1],
            0.2,
        )
        m_lower = -0.01 if k == 3 else 0.05  # step 3 left the region
        panels.append((step, extended_fsr(limits, 0.2), m_lower, 0.02))
    fig = exfsr_strip_figure(panels, per_row=12)
    top, bottom = fig.axes  # 14 steps in rows of 12
    labels = [t.get_text() for t in top.get_xticklabels()]
    assert labels[:3] == ["0R", "1L", "2R"] and len(labels) == 12
    assert [t.get_text() for t in bottom.get_xticklabels()] == ["12R", "13L"]
    legend = [t.get_text() for t in top.get_legend().get_texts()]
    assert legend == [
        "lower limit L(x)",
        "upper limit U_ex(x)",
        "stayed inside",
        "left the ExFSR",
        "toe-off",
    ]
    red = [ln for ln in top.get_lines() if ln.get_label() == "left the ExFSR"]
    assert len(red) == 1 and np.count_nonzero(np.isfinite(red[0].get_ydata())) == 20
    green = [ln for ln in bottom.get_lines() if ln.get_label() == "stayed inside"]
    assert np.count_nonzero(np.isfinite(green[0].get_ydata())) == 40  # both steps of row 2
    # over step 0's slot the dashed lower line is L(x) = -0.3 x - 0.3 at the slot's own
    # x_nd: drawn at x + 1.2 (the slot starts at x_lo = -1.2)
    lower = top.get_lines()[0]
    xs, ys = np.asarray(lower.get_xdata()[:60]), np.asarray(lower.get_ydata()[:60])
    np.testing.assert_allclose(ys, -0.3 * (xs - 1.2) - 0.3)


def test_report_header_rounds_the_subject_as_a_lab_records_it() -> None:
    from gaitfsr.report.html import assessment_report

    subject = {"height_m": 1.7197099609375, "mass_kg": 55.32619857788086, "source": "file"}
    page = render_report(assessment_report({"subject": subject}, [], figures=()))
    assert "1.72 m, 55.3 kg (file)" in page
    assert "1.7197" not in page and "55.326" not in page
    unknown = render_report(assessment_report({"subject": {"source": "x"}}, [], figures=()))
    assert "? m, ? kg (x)" in unknown
