"""Figures: PNG and SVG written atomically, byte-identical on rewrite, no version or date,
whatever the caller's matplotlib settings."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from datlan.io.figures import save_figure  # noqa: E402


def _figure():
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1, 2], [1000, 980, 990], label="gsl")
    ax.set_title("learning curve")
    ax.legend()
    return fig


def test_both_formats_by_default(tmp_path):
    written = save_figure(_figure(), tmp_path / "fig5")
    assert [p.name for p in written] == ["fig5.png", "fig5.svg"]
    assert written[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in written[1].read_bytes()


def test_suffix_names_one_format(tmp_path):
    assert [p.name for p in save_figure(_figure(), tmp_path / "a.svg")] == ["a.svg"]
    assert [p.name for p in save_figure(_figure(), tmp_path / "b", formats=["png"])] == ["b.png"]
    with pytest.raises(ValueError, match="subset of"):
        save_figure(_figure(), tmp_path / "c", formats=["pdf"])
    with pytest.raises(ValueError, match="suffix already names"):
        save_figure(_figure(), tmp_path / "d.png", formats=["svg"])


def test_same_figure_same_bytes(tmp_path):
    a = save_figure(_figure(), tmp_path / "a")
    b = save_figure(_figure(), tmp_path / "b")
    for x, y in zip(a, b):
        assert x.read_bytes() == y.read_bytes(), x.name


def test_caller_settings_neither_change_the_bytes_nor_are_changed(tmp_path):
    # save_figure fixes the SVG id salt and draws text as paths whatever the caller's rcParams,
    # and leaves the caller's rcParams as they were
    reference = [p.read_bytes() for p in save_figure(_figure(), tmp_path / "ref")]
    with matplotlib.rc_context({"svg.hashsalt": "another salt", "svg.fonttype": "none"}):
        fig = _figure()
        written = save_figure(fig, tmp_path / "other")
        assert matplotlib.rcParams["svg.hashsalt"] == "another salt"
        assert matplotlib.rcParams["svg.fonttype"] == "none"
    assert [p.read_bytes() for p in written] == reference


def test_svg_text_is_drawn_as_paths(tmp_path):
    (svg,) = save_figure(_figure(), tmp_path / "f.svg")
    text = svg.read_text()
    # no <text> element (matplotlib only keeps the string as a comment beside the glyphs)
    assert "<text" not in text and "<!-- learning curve -->" in text
    assert "<use xlink:href=" in text  # the glyphs, drawn from path definitions


def test_only_the_targets_are_left(tmp_path):
    # written atomically: no temporary file stays beside the figures
    save_figure(_figure(), tmp_path / "fig")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png", "fig.svg"]


def test_no_version_or_date_in_files(tmp_path):
    png, svg = save_figure(_figure(), tmp_path / "f")
    assert b"Matplotlib" not in png.read_bytes() and b"matplotlib" not in png.read_bytes()
    text = svg.read_text()
    assert "<dc:date>" not in text and "Matplotlib v" not in text


def test_dpi(tmp_path):
    import struct
    (png,) = save_figure(_figure(), tmp_path / "f.png", dpi=50)
    width, height = struct.unpack(">II", png.read_bytes()[16:24])
    assert (width, height) == (150, 100)
