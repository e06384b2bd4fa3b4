"""tools/readme_figure.py: the README's picture is what notebook 04 draws, and the README (at most
80 lines) shows it with words."""

import importlib.util
import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("readme_figure", ROOT / "tools" / "readme_figure.py")
readme_figure = importlib.util.module_from_spec(spec)
spec.loader.exec_module(readme_figure)


def test_the_committed_picture_is_what_the_notebook_draws(tmp_path):
    from matplotlib.image import imread

    drawn = imread(readme_figure.draw(tmp_path / "figure.png"))
    committed = imread(readme_figure.OUTPUT)
    assert drawn.shape == committed.shape, ("the notebook's figure changed size: redraw it with "
                                            "`.venv/bin/python tools/readme_figure.py` and commit it")
    differ = np.abs(drawn.astype(float) - committed.astype(float)).max(axis=-1) > 2 / 255
    assert differ.mean() <= 1e-3, (f"{differ.mean():.2%} of the pixels differ: redraw the picture with "
                                   "`.venv/bin/python tools/readme_figure.py` and commit it")


def test_the_code_is_the_notebooks_own():
    code = readme_figure.figure_code()
    imports, cells = code[0], code[1:]
    assert "thesislib.notebook" not in imports and "from thesislib.projection.distortion import" in imports
    assert all(line.startswith(("import ", "from ")) for line in imports.splitlines())
    assert "boxes_under_pixels" in cells[-1] and "plt.subplots" in cells[-1]
    assert not any("params" in cell or "rng" in cell for cell in cells)  # nothing the profile or a seed decides


def test_the_readme_shows_it_with_alt_text():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 80, "the README is a front door: at most 80 lines"
    path = readme_figure.OUTPUT.relative_to(ROOT).as_posix()
    shown = re.findall(r"!\[([^\]]*)\]\(" + re.escape(path) + r"\)", readme)
    assert len(shown) == 1, f"the README shows {path} {len(shown)} times, not once"
    alt = shown[0].strip()
    assert len(alt.split()) >= 5 and not alt.lower().endswith((".png", ".svg")), alt
