"""Check that a built book's pages show neither the build machine's path nor progress bars, and that
every image says what it shows.

A rendered page holds results, figures and deliberate messages only: no warning that prints where
the book was built (a package's path under the virtual environment) and no tqdm bar. Run with ``--strict`` as
the last step of ``make book`` (``_build/html``) and of the smoke book (``make test``, ``make
book-smoke``: ``python tools/check_book_html.py _build/smoke/_build/html --strict``). A build path always fails
the check; progress bars are listed, and fail it with ``--strict`` (which every build
passes: tqdm bars are drawn on terminals only, ``disable=None``).

Every ``<img>`` of every page needs alt text that describes it (issue 47): an image whose alt is
missing, empty, a file name (``….png``, the image's own file) or myst-nb's default (the output's
path, ``../_images/<sha256>.png``) always fails the check. A notebook's figure gets its words from
its cell's metadata, ``"mystnb": {"image": {"alt": "..."}}`` (CONTRIBUTING.md); :func:`alt_problem`
is the one rule, which ``tests/test_check_book_html.py`` also applies to the notebooks' cells.
"""

import re
import sys
from html.parser import HTMLParser
from pathlib import Path, PurePosixPath

BAR = re.compile(r"\d+%\|[^|<]*\|\s*\d+/\d+\s*\[")  # tqdm's "42%|████      | 5/12 [" in any output
IMAGE_SUFFIXES = (".png", ".svg", ".jpg", ".jpeg", ".gif", ".webp", ".pdf")
DEFAULT_ALT = re.compile(r"(^|/)_images/|^[0-9a-f]{64}(\.\w+)?$")  # myst-nb's: the written output's path


def alt_problem(alt: str | None, src: str | None = None) -> str | None:
    """Why ``alt`` does not describe the image at ``src`` (``None`` where it does): missing, empty,
    a file name or path, myst-nb's default, or the image's own file name."""
    if alt is None:
        return "has no alt text"
    text = alt.strip()
    if not text:
        return "has empty alt text"
    if DEFAULT_ALT.search(text):
        return "has myst-nb's default alt text (its file's path)"
    if text.lower().endswith(IMAGE_SUFFIXES):
        return f"has a file name as alt text {text!r}"
    if src:
        name = PurePosixPath(src.split("?")[0].split("#")[0])
        if text in {src, name.name, name.stem}:
            return f"has its own file name as alt text {text!r}"
    return None


class _Images(HTMLParser):
    """The ``(src, alt)`` of every ``<img>`` of a page (``alt`` ``None`` where the tag has none)."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.images: list[tuple[str, str | None]] = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            found = dict(attrs)
            self.images.append((found.get("src") or "", found.get("alt")))

    handle_startendtag = handle_starttag


def images(text: str) -> list[tuple[str, str | None]]:
    """The ``(src, alt)`` of every ``<img>`` in the HTML ``text``."""
    parser = _Images()
    parser.feed(text)
    parser.close()
    return parser.images


def page_alt_problems(text: str, page: str) -> list[str]:
    """One line per image of the page ``page`` (its HTML ``text``) whose alt text fails :func:`alt_problem`."""
    lines = []
    for k, (src, alt) in enumerate(images(text), 1):
        if why := alt_problem(alt, src):
            lines.append(f"{page}: image {k} ({src}) {why}: say what it plots (a notebook's figure: "
                         "\"mystnb\": {\"image\": {\"alt\": \"...\"}} in its cell's metadata)")
    return lines


def alt_problems(html_root: Path) -> list[str]:
    """One line per image of any page under ``html_root`` without alt text that describes it."""
    lines = []
    for page in sorted(html_root.rglob("*.html")):
        text = page.read_text(encoding="utf-8", errors="replace")
        lines += page_alt_problems(text, str(page.relative_to(html_root)))
    return lines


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
    alts = alt_problems(Path(argv[0]))
    for line in paths + alts + bars:
        print(line, file=sys.stderr)
    return 1 if paths or alts or (strict and bars) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
