"""Stage a book's sources so that Jupyter Book renders the executed copies of the notebooks.

Every build executes the notebooks first (``tools/execute_notebooks.py``: copies under
``.executed/<profile>/notebooks/``, git-ignored, never the committed notebooks) and renders them
with execution off (``_config.yml``'s ``execute_notebooks: "off"``). This script fills the staging
folder with links to the repository's pages, package, results, configuration and contributing
guide, and a ``notebooks`` link to the executed copies, so that nothing is copied or rewritten.
Usage: ``python tools/stage_book.py <executed notebooks folder> <staging folder>``.
"""

import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINKED = ("book", "thesislib", "results", "CONTRIBUTING.md", "_toc.yml", "_config.yml")


def stage(executed: Path, staging: Path) -> Path:
    executed, staging = executed.resolve(), staging.resolve()
    missing = sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb") if not (executed / p.name).is_file())
    if missing:
        raise SystemExit(f"{executed} lacks executed copies of {', '.join(missing)}: "
                         "run tools/execute_notebooks.py (make book, make notebooks) first")
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    for name in LINKED:
        (staging / name).symlink_to(ROOT / name)
    (staging / "notebooks").symlink_to(executed)
    return staging


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    print(f"staged {stage(Path(sys.argv[1]), Path(sys.argv[2]))}")
