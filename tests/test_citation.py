"""How to cite the companion: ``CITATION.cff`` names pyproject's version, and the BibTeX of the
book's cite page parses, is the README's, and cites the thesis as the bibliography does."""

import re
import tomllib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
ENTRY = re.compile(r"@(\w+)\s*\{\s*([^,\s]+)\s*,(.*?)\n\}", re.S)
FIELD = re.compile(r"(\w+)\s*=\s*\{((?:[^{}]|\{[^{}]*\})*)\}\s*,?")


def parse_bibtex(text: str) -> dict[str, tuple[str, dict[str, str]]]:
    """``{key: (type, {field: value})}`` of ``@type{key, field = {...}, ...}`` entries, every
    field in braces; anything else in an entry fails."""
    entries = {}
    for kind, key, body in ENTRY.findall(text):
        left = FIELD.sub("", body).strip()
        assert not left, f"BibTeX entry {key}: cannot parse {left!r}"
        assert key not in entries, f"BibTeX key {key} twice"
        entries[key] = (kind.lower(), {name.lower(): value.strip() for name, value in FIELD.findall(body)})
    return entries


def bibtex_of(markdown: str) -> dict[str, tuple[str, dict[str, str]]]:
    blocks = re.findall(r"```bibtex\n(.*?)```", markdown, re.S)
    assert blocks, "no ```bibtex block"
    text = "\n".join(blocks)
    entries = parse_bibtex(text)
    assert len(entries) == text.count("@"), "an entry did not parse"
    return entries


def project_version() -> str:
    """The version ``pyproject.toml`` gives thesislib: its own, or the attribute it reads."""
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    if "version" in pyproject["project"]:
        return pyproject["project"]["version"]
    module, name = pyproject["tool"]["setuptools"]["dynamic"]["version"]["attr"].rsplit(".", 1)
    path = ROOT.joinpath(*module.split("."))
    source = (path / "__init__.py" if path.is_dir() else path.with_suffix(".py")).read_text()
    return re.search(rf"^{name}\s*=\s*[\"']([^\"']+)[\"']", source, re.M).group(1)


def test_citation_cff_names_the_version_and_the_thesis():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    version = project_version()
    assert str(cff["version"]) == version and str(cff["preferred-citation"]["version"]) == version
    assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", str(cff["date-released"]))
    assert len(cff["abstract"].split()) >= 40 and len(cff["keywords"]) >= 3
    thesis = [ref for ref in cff["references"] if ref["type"] == "thesis"]
    assert len(thesis) == 1
    cited = bibtex_of((ROOT / "book" / "cite.md").read_text())["thesis"][1]
    assert thesis[0]["title"] == cited["title"]


def test_the_cite_page_bibtex_parses():
    entries = bibtex_of((ROOT / "book" / "cite.md").read_text())
    kinds = {kind for kind, _ in entries.values()}
    assert {"software", "mastersthesis"} <= kinds
    for key, (_, fields) in entries.items():
        assert fields.get("title") and fields.get("year"), key
        assert fields.get("author") or fields.get("note"), key
    software = [fields for kind, fields in entries.values() if kind == "software"]
    assert [fields["version"] for fields in software] == [project_version()]


def test_the_readme_and_the_bibliography_cite_as_the_cite_page_does():
    page = bibtex_of((ROOT / "book" / "cite.md").read_text())
    assert bibtex_of((ROOT / "README.md").read_text()) == page
    bibliography = re.search(r"@\w+\{thesis,.*?\n\}", (ROOT / "book" / "references.bib").read_text(), re.S)
    assert parse_bibtex(bibliography.group(0))["thesis"] == page["thesis"]
    assert "book/cite" in (ROOT / "_toc.yml").read_text()


def test_the_changelog_has_the_version():
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert re.search(rf"^## {re.escape(project_version())} \(\d{{4}}-\d{{2}}-\d{{2}}\)$", changelog, re.M)


def test_the_parser_refuses_what_it_cannot_read():
    assert parse_bibtex("@misc{k,\n  title = {A {B} c},\n  year = {2026}\n}") == \
        {"k": ("misc", {"title": "A {B} c", "year": "2026"})}
    try:
        parse_bibtex("@misc{k,\n  title = A,\n}")
    except AssertionError as err:
        assert "cannot parse" in str(err)
    else:
        raise AssertionError("an unbraced field was read")
