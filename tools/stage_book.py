"""Stage a book's sources so that Jupyter Book renders the executed copies of the notebooks.

Every build executes the notebooks first (``tools/execute_notebooks.py``: copies under
``.executed/<profile>/notebooks/``, git-ignored, never the committed notebooks) and renders them
with execution off (``_config.yml``'s ``execute_notebooks: "off"``). This script first refuses an
executed tree with a copy that is missing or not current (made under another notebook, code,
profile or environment, or whose results file changed since), then fills the staging folder with
links to the repository's pages, package, results, configuration and contributing guide, and a
``notebooks`` link to the executed copies, so that nothing is copied or rewritten. Usage:
``python tools/stage_book.py <profile> <executed tree> <staging folder>``.
"""

import importlib.util
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINKED = ("book", "thesislib", "results", "CONTRIBUTING.md", "_toc.yml", "_config.yml")

_spec = importlib.util.spec_from_file_location("execute_notebooks", ROOT / "tools" / "execute_notebooks.py")
execute_notebooks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(execute_notebooks)


def stage(profile: str, executed: Path, staging: Path, check: bool = True) -> Path:
    """Link the sources of a book at ``profile`` that renders the copies of ``executed``
    (``<executed>/notebooks/``) into ``staging``; ``check``: refuse a tree with a copy that is not
    current (:func:`execute_notebooks.stale_copies`)."""
    if profile not in execute_notebooks.PROFILES:
        raise SystemExit(f"profile must be one of {', '.join(execute_notebooks.PROFILES)}; got {profile!r}")
    executed, staging = executed.resolve(), staging.resolve()
    stale = execute_notebooks.stale_copies(executed, profile) if check else []
    if stale:
        raise SystemExit(f"{executed} cannot be rendered at {profile}: {'; '.join(stale)}. "
                         "Execute them first (make book, make notebooks)")
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    for name in LINKED:
        (staging / name).symlink_to(ROOT / name)
    (staging / "notebooks").symlink_to(executed / "notebooks")
    return staging


if __name__ == "__main__":
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    print(f"staged {stage(sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3]))}")
