"""The built-book check: a page that shows the build path fails; progress bars fail only when strict;
an image without words fails, and its rule holds for every figure cell of the notebooks."""

import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("check_book_html", ROOT / "tools" / "check_book_html.py")
check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check)


def test_the_build_path_fails_and_bars_fail_only_when_strict(tmp_path):
    (tmp_path / "clean.html").write_text("<p>F1 0.42</p>")
    assert check.main([str(tmp_path)]) == 0 and check.main([str(tmp_path), "--strict"]) == 0
    (tmp_path / "bar.html").write_text("<pre>100%|██████████| 3/3 [00:00&lt;00:00, 93.33it/s]</pre>")
    assert check.main([str(tmp_path)]) == 0 and check.main([str(tmp_path), "--strict"]) == 1
    (tmp_path / "path.html").write_text(f"<pre>{ROOT}/.venv/lib/python3.11/site-packages/tqdm/auto.py:21: TqdmWarning</pre>")
    assert check.main([str(tmp_path)]) == 1
    paths, bars = check.problems(tmp_path, ROOT)
    assert [p.split(":")[0] for p in paths] == ["path.html"] and [b.split(":")[0] for b in bars] == ["bar.html"]
    assert check.main([str(tmp_path / "missing")]) == 2


def test_an_image_without_words_fails_and_names_its_page_and_image(tmp_path):
    good = '<img alt="F1 against training iteration, one line per model" src="../_images/ab12.png" />'
    assert check.page_alt_problems(f"<p>{good}</p>", "notebooks/a.html") == []
    default = f"../_images/{'0' * 64}.png"
    bad = {"missing": '<img src="x.png">', "empty": '<img alt=" " src="x.png">',
           "file name": '<img alt="figure.svg" src="../_images/f.svg">',
           "its own name": '<img alt="forest-plot" src="../_images/forest-plot.png">',
           "myst-nb's default": f'<img alt="{default}" src="{default}" />'}
    for why, tag in bad.items():
        lines = check.page_alt_problems(f"<div>{good}{tag}</div>", "notebooks/a.html")
        assert len(lines) == 1 and lines[0].startswith("notebooks/a.html: image 2 ("), (why, lines)
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "notebooks" / "a.html").write_text(f"<p>{good}</p>")
    assert check.main([str(tmp_path), "--strict"]) == 0
    (tmp_path / "notebooks" / "b.html").write_text(f"<p>{good}{bad['empty']}</p>")
    assert check.main([str(tmp_path)]) == 1
    assert [line.split(":")[0] for line in check.alt_problems(tmp_path)] == ["notebooks/b.html"]


NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
# a cell that shows a figure: plt.show(), a new figure, or a helper of thesislib that returns one
# (binpicking.report's *_figure, the figures modules of close_calls and picking)
DRAWS = re.compile(r"\bplt\.(show|subplots|figure)\(|\bfigures\.\w+\(|\b\w+_figure\(")
MIN_ALT = 40


def figure_cells(path: Path) -> list[tuple[str, dict]]:
    """``(cell id, cell)`` of every code cell of a notebook that draws a figure."""
    code = [c for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code"]
    return [(c.get("id", "?"), c) for c in code if DRAWS.search("".join(c["source"]))]


def cell_alt(cell: dict):
    """The alt text that myst-nb gives every image output of ``cell`` (``None`` where it has none)."""
    return cell.get("metadata", {}).get("mystnb", {}).get("image", {}).get("alt")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_figure_cell_says_what_it_plots(path):
    """Every figure a notebook shows has alt text in its cell's metadata (``mystnb.image.alt``,
    applied by myst-nb to each image output of the cell): a sentence or two of at least 40
    characters, not a file name; and only a cell that draws a figure carries one."""
    cells = figure_cells(path)
    assert cells, f"{path.name}: no cell draws a figure (every chapter shows one)"
    for cell_id, cell in cells:
        alt = cell_alt(cell)
        assert isinstance(alt, str), f"{path.name}: cell {cell_id} draws a figure without alt text"
        why = check.alt_problem(alt)
        assert why is None, f"{path.name}: cell {cell_id} {why}"
        assert len(alt.strip()) >= MIN_ALT, f"{path.name}: cell {cell_id}'s alt text is too short to describe it"
    drawing = {cell_id for cell_id, _ in cells}
    code = [c for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code"]
    stray = [c.get("id") for c in code if cell_alt(c) is not None and c.get("id") not in drawing]
    assert not stray, f"{path.name}: cells {stray} carry alt text but draw no figure"


def test_the_figure_rule_finds_the_cells_that_draw():
    assert DRAWS.search("fig, ax = plt.subplots()") and DRAWS.search("figures.roc(onsets)\nplt.show()")
    assert DRAWS.search("report.timing_figure(timing, device)")
    assert not DRAWS.search("def curves(axes, runs, split):\n    ax.plot(x, y)")
