"""Check that a built book's pages show neither the build machine's path nor progress bars.

A rendered page holds results, figures and deliberate messages only: no warning that prints where
the book was built (a package's path under the virtual environment) and no tqdm bar. Run by
``make book-smoke`` (part of ``make test``) on the smoke book:
``python tools/check_book_html.py _build/smoke/_build/html --strict``. A build path always fails
the check; progress bars are listed, and fail it with ``--strict`` (which ``make book-smoke``
passes: tqdm bars are drawn on terminals only, ``disable=None``).
"""

import re
import sys
from pathlib import Path

BAR = re.compile(r"\d+%\|[^|<]*\|\s*\d+/\d+\s*\[")  # tqdm's "42%|████      | 5/12 [" in any output


def problems(html_root: Path, repo_root: Path) -> tuple[list[str], list[str]]:
    """``(paths, bars)``: one line per page that shows ``repo_root``, and per page with bars."""
    paths, bars = [], []
    for page in sorted(html_root.rglob("*.html")):
        text = page.read_text(encoding="utf-8", errors="replace")
        if str(repo_root) in text:
            paths.append(f"{page.relative_to(html_root)}: shows the build path {repo_root}")
        found = BAR.findall(text)
        if found:
            bars.append(f"{page.relative_to(html_root)}: shows {len(found)} progress bar line(s), e.g. {found[0]!r}")
    return paths, bars


def main(argv: list[str]) -> int:
    strict = "--strict" in argv
    argv = [a for a in argv if a != "--strict"]
    if len(argv) != 1 or not Path(argv[0]).is_dir():
        print("usage: check_book_html.py HTML_FOLDER [--strict] (the html folder of a built book)", file=sys.stderr)
        return 2
    paths, bars = problems(Path(argv[0]), Path(__file__).resolve().parent.parent)
    for line in paths + bars:
        print(line, file=sys.stderr)
    return 1 if paths or (strict and bars) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
