"""Draw the README's picture, ``book/_static/readme_figure.png``: notebook 04's figure
``fig-04-views`` (the same car-sized box at four places of a nearly orthographic image and of the
simulator's 150° rectilinear image, the thesis's Figures 4.2 and 4.3).

The picture is drawn by the notebook's own code, read from the committed notebook: the import
statements of its setup cell (the cell that calls ``thesislib.notebook.start``), then every code
cell of the figure's section, from the section's heading down to the figure's cell, in the book's
plotting style (``thesislib.style.use``, as ``start`` applies it). Those cells read no parameter and
draw nothing at random, so the picture is the one the book shows at every profile; it needs no
training and no data. ``tests/test_readme_figure.py`` draws it again and compares it with the
committed file, so a notebook edit that changes the figure fails until the picture is redrawn.

Usage: ``python tools/readme_figure.py [output.png]`` (default: ``book/_static/readme_figure.png``).
"""

from __future__ import annotations

import ast
import json
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOK = ROOT / "notebooks" / "04_projection_invariance.ipynb"
FIGURE = "fig-04-views"
OUTPUT = ROOT / "book" / "_static" / "readme_figure.png"
DPI = 100  # the README's width; the book's own figures are saved at the style's 150


def _source(cell) -> str:
    return "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]


def _figure_name(cell) -> str | None:
    return cell.get("metadata", {}).get("mystnb", {}).get("figure", {}).get("name")


def setup_imports(source: str) -> str:
    """The import statements of a notebook's setup cell, without ``thesislib.notebook`` (the run,
    its parameters and its results file are not needed to draw)."""
    keep = [node for node in ast.parse(source).body
            if isinstance(node, (ast.Import, ast.ImportFrom))
            and not (isinstance(node, ast.ImportFrom) and node.module == "thesislib.notebook")]
    return "\n".join(ast.unparse(node) for node in keep)


def figure_code(notebook: Path = NOTEBOOK, figure: str = FIGURE) -> list[str]:
    """The code that draws ``figure``: the setup cell's imports, then the code cells of the
    figure's section up to and including the figure's cell."""
    cells = json.loads(notebook.read_text())["cells"]
    setup = [c for c in cells if c["cell_type"] == "code" and "from thesislib.notebook import start" in _source(c)]
    at = [k for k, c in enumerate(cells) if c["cell_type"] == "code" and _figure_name(c) == figure]
    if len(setup) != 1 or len(at) != 1:
        raise SystemExit(f"{notebook.name}: expected one setup cell and one cell of figure {figure}; "
                         f"found {len(setup)} and {len(at)}")
    start = at[0]
    while start > 0 and not (cells[start]["cell_type"] == "markdown"
                             and any(line.startswith("#") for line in _source(cells[start]).splitlines())):
        start -= 1
    section = [_source(c) for c in cells[start:at[0] + 1] if c["cell_type"] == "code"]
    return [setup_imports(_source(setup[0])), *section]


def draw(output: Path = OUTPUT) -> Path:
    """Run the figure's code and save the figure it draws to ``output`` (PNG, opaque)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from thesislib import style

    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    plt.close("all")
    namespace: dict = {"__name__": "readme_figure"}
    with matplotlib.rc_context(), warnings.catch_warnings():  # the style is undone afterwards
        style.use()
        warnings.filterwarnings("ignore", message=".*non-interactive.*")  # plt.show() under Agg
        for code in figure_code():
            exec(compile(code, f"{NOTEBOOK.name}:{FIGURE}", "exec"), namespace)
        numbers = plt.get_fignums()
        if len(numbers) != 1:
            raise SystemExit(f"the cells of {FIGURE} drew {len(numbers)} figures, not one")
        plt.figure(numbers[0]).savefig(output, dpi=DPI, bbox_inches="tight", metadata={"Software": None})
        plt.close("all")
    return output


if __name__ == "__main__":
    if len(sys.argv) > 2:
        raise SystemExit(__doc__)
    print(f"wrote {draw(Path(sys.argv[1]) if len(sys.argv) == 2 else OUTPUT)}")
