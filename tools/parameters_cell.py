"""Write each notebook's parameters cell from its chapter object (``thesislib/<topic>/chapters.py``).

    python tools/parameters_cell.py            # rewrite the cells that differ, and name them
    python tools/parameters_cell.py --check    # exit 1 when a cell differs (the tests do the same)

The chapter object is the one source of a notebook's parameters: their names, that ``None`` means
the profile's value (for ``seed``, the profile's block of seeds: ``thesislib.profiles.SEED_BLOCKS``),
and the comment that ``papermill --help-notebook`` shows as their meaning. The
next cell opens with the generated setup call (``nb = start(notebook, globals())``, from
:mod:`thesislib.notebook`), which resolves them, refusing a name that is no parameter (naming the
closest one), then opens the run, sets the seeds and picks the device.
The setup cells collapse in the book but stay in the notebook for a re-runner: the parameters cell
is tagged ``hide-cell`` and the next code cell (resolution, imports) ``hide-input``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


SETUP_TAGS = (("parameters", "hide-cell"), ("hide-input",))  # of the first and the second code cell


def parameters_cell(notebook: dict) -> dict:
    """The notebook's cell tagged ``parameters``."""
    for cell in notebook["cells"]:
        if "parameters" in cell.get("metadata", {}).get("tags", []):
            return cell
    raise ValueError("no cell is tagged 'parameters'")


def setup_cells(notebook: dict) -> list[dict]:
    """The first two code cells: the parameters and the cell that resolves them."""
    return [c for c in notebook["cells"] if c["cell_type"] == "code"][:2]


def main(argv=None) -> int:
    from thesislib.profiles import chapters

    parser = argparse.ArgumentParser(description="Write each notebook's parameters cell from its chapter object.")
    parser.add_argument("--check", action="store_true", help="only report cells that differ (exit 1 if any)")
    args = parser.parse_args(argv)
    differ = []
    for name, chapter in chapters().items():
        path = ROOT / "notebooks" / f"{name}.ipynb"
        notebook = json.loads(path.read_text())
        cell = parameters_cell(notebook)
        wanted = chapter.parameters_cell()
        resolving = setup_cells(notebook)[1]
        opening = chapter.resolve_lines()
        resolved = "".join(resolving["source"]).startswith(opening + "\n")
        tagged = all(set(tags) <= set(c.get("metadata", {}).get("tags", [])) for c, tags in zip(setup_cells(notebook), SETUP_TAGS))
        if "".join(cell["source"]) == wanted and tagged and resolved:
            continue
        differ.append(path.relative_to(ROOT).as_posix())
        if not args.check:
            cell["source"] = wanted.splitlines(keepends=True) if isinstance(cell["source"], list) else wanted
            if not resolved:  # the resolving cell opens with the generated lines, then the notebook's own code
                source = "".join(resolving["source"])
                source = source[len(opening):] if source.startswith(opening) else source
                source = opening + "\n" + source.lstrip("\n")
                resolving["source"] = source.splitlines(keepends=True) if isinstance(resolving["source"], list) else source
            for c, tags in zip(setup_cells(notebook), SETUP_TAGS):
                have = c.setdefault("metadata", {}).setdefault("tags", [])
                have += [t for t in tags if t not in have]
            path.write_text(json.dumps(notebook, indent=1, ensure_ascii=False) + "\n")
    for path in differ:
        print(("differs: " if args.check else "rewrote: ") + path)
    return 1 if differ and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
