"""Stage the smoke book's sources so that Jupyter Book renders the notebooks nbmake has executed.

``make test`` runs every notebook once: nbmake executes copies of them under
``.executed/notebooks/`` (git-ignored; ``--overwrite`` keeps their outputs there, so no output
reaches a committed notebook; nbmake skips any path through a ``_build`` folder), and the smoke
book is built from
``_build/smoke-src/``, which this script fills with links to the repository's pages, package,
results and contributing guide, the executed notebooks in place of the committed ones, and a copy
of ``_config.yml`` that does not execute anything. Usage:
``python tools/stage_smoke_book.py <executed notebooks folder> <staging folder>``.
"""

import re
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINKED = ("book", "thesislib", "results", "CONTRIBUTING.md", "_toc.yml")


def stage(executed: Path, staging: Path) -> Path:
    executed, staging = executed.resolve(), staging.resolve()
    missing = sorted(p.name for p in (ROOT / "notebooks").glob("*.ipynb") if not (executed / p.name).is_file())
    if missing:
        raise SystemExit(f"{executed} lacks executed copies of {', '.join(missing)}: run `make notebooks` first")
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    for name in LINKED:
        (staging / name).symlink_to(ROOT / name)
    (staging / "notebooks").symlink_to(executed)
    config = (ROOT / "_config.yml").read_text()
    config, n = re.subn(r"(?m)^(\s*execute_notebooks:\s*)\S+", r'\1"off"', config)
    if n != 1:
        raise SystemExit("_config.yml has no execute_notebooks line to switch off")
    (staging / "_config.yml").write_text(config)
    return staging


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    print(f"staged {stage(Path(sys.argv[1]), Path(sys.argv[2]))}")
