"""Checks of the committed notebooks and of the book's wiring (tests/test_execute_notebooks.py executes them)."""

import ast
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
CONVENTIONAL_ORDER = ("profile", "seed", "results_dir", "device")
CONVENTIONAL = set(CONVENTIONAL_ORDER)


def cells(path):
    return json.loads(path.read_text())["cells"]


def test_every_notebook_has_a_chapter_and_every_chapter_a_notebook():
    from thesislib.profiles import chapters

    assert sorted(p.stem for p in NOTEBOOKS) == sorted(chapters())


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_without_outputs(path):
    for cell in cells(path):
        if cell["cell_type"] == "code":
            assert not cell.get("outputs"), f"{path.name} has outputs; run nbstripout"
            assert cell.get("execution_count") is None, f"{path.name} has execution counts; run nbstripout"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_parameters_cell(path):
    code = [c for c in cells(path) if c["cell_type"] == "code"]
    first = code[0]
    assert "parameters" in first.get("metadata", {}).get("tags", []), "the first code cell must be tagged 'parameters'"
    source = "".join(first["source"])
    tree = ast.parse(source)
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        assert isinstance(node, ast.AnnAssign), f"only annotated assignments belong in the parameters cell: {ast.unparse(node)}"
        assert "|" not in ast.unparse(node.annotation), "papermill cannot parse 'X | None': write Optional[X]"
        names.add(node.target.id)
    assert CONVENTIONAL <= names
    for line in source.splitlines():
        if re.match(r"^\w+\s*:", line):
            assert "#" in line, f"parameter without a comment: {line}"


MAX_CELL_LINES, MAX_LINE = 25, 100  # the conventions: short cells, no line that scrolls sideways in the book


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_code_cells_are_short_and_narrow(path):
    """Every code cell but the generated parameters cell has at most 25 lines of at most 100
    characters; the generated resolve line is the one line allowed to be longer."""
    code = [c for c in cells(path) if c["cell_type"] == "code"][1:]
    for k, cell in enumerate(code, 1):
        lines = "".join(cell["source"]).splitlines()
        assert len(lines) <= MAX_CELL_LINES, f"{path.name}: code cell {k} has {len(lines)} lines"
        long = [l for l in lines if len(l) > MAX_LINE and not l.startswith("nb = start(")]
        assert not long, f"{path.name}: code cell {k} has lines over {MAX_LINE} characters: {long[0]!r}"


# code lines besides the parameters cell: notebook 03, once a program of 522 lines (issue 28)
MAX_NOTEBOOK_LINES = {"03_relationship_models": 200, "08_close_calls": 150, "09_picking_order": 150}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebooks_are_narrative_not_programs(path):
    """No notebook defines a function or a class (its library code lives in thesislib; 06's helper
    of its two learning-curve figures aside), and notebook 03 holds under 250 code lines besides
    its parameters cell."""
    code = ["".join(c["source"]) for c in cells(path) if c["cell_type"] == "code"][1:]
    lines = [line for source in code for line in source.splitlines()]
    limit = MAX_NOTEBOOK_LINES.get(path.stem)
    assert limit is None or len(lines) < limit, f"{path.name} has {len(lines)} code lines"
    defined = [line for line in lines if re.match(r"\s*(def|class) ", line)]
    assert len(defined) <= ALLOWED_DEFINITIONS.get(path.stem, 0), f"{path.name} defines {defined}"


ALLOWED_DEFINITIONS = {"06_vehicle_distances": 1}  # the helper of its two learning-curve figures

# no notebook names a lambda (issue 44); these also key nothing by a tuple, their library code giving
# them mappings by name (per family, per arm). The others index numpy arrays and matplotlib's axes by
# several axes (a[:, 0], axes[row, col]) and notebook 01 keys ordered pairs of objects, the graph's
# own encoding (c4_from_c2), which the check below cannot tell from bookkeeping keys
NO_TUPLE_KEYS = {"03_relationship_models", "08_close_calls", "09_picking_order"}


def code_trees(path) -> list[ast.Module]:
    """Each code cell of a notebook but its parameters cell, parsed."""
    return [ast.parse("".join(c["source"])) for c in cells(path) if c["cell_type"] == "code"][1:]


def named_lambdas(tree: ast.AST) -> list[str]:
    """The assignments of a lambda to a name (``name = lambda ...``): a function without a docstring."""
    return [ast.unparse(node) for node in ast.walk(tree)
            if isinstance(node, (ast.Assign, ast.AnnAssign)) and isinstance(node.value, ast.Lambda)]


def tuple_keys(tree: ast.AST) -> list[str]:
    """The uses of tuples as keys: a subscript by a tuple (``d[family, kind, k]``, numpy's indexing by
    several axes too), a dict literal or comprehension with a tuple key, and a loop or comprehension
    that unpacks a nested tuple from ``.items()`` (``for (family, kind, k), v in d.items()``)."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Tuple):
            found.append(ast.unparse(node))
        elif isinstance(node, ast.Dict) and any(isinstance(k, ast.Tuple) for k in node.keys):
            found.append(ast.unparse(node))
        elif isinstance(node, ast.DictComp) and isinstance(node.key, ast.Tuple):
            found.append(ast.unparse(node))
        elif isinstance(node, (ast.For, ast.comprehension)) and isinstance(node.target, ast.Tuple) \
                and any(isinstance(e, ast.Tuple) for e in node.target.elts) \
                and any(isinstance(n, ast.Attribute) and n.attr == "items" for n in ast.walk(node.iter)):
            found.append(f"{ast.unparse(node.target)} in {ast.unparse(node.iter)}")
    return found


def test_the_checks_find_named_lambdas_and_every_kind_of_tuple_key():
    assert named_lambdas(ast.parse("f = lambda x: x\ng: object = lambda: 0\nh = sorted(a, key=lambda x: x)")) == [
        "f = lambda x: x", "g: object = lambda: 0"]
    found = tuple_keys(ast.parse("d[(f, k)]\nd[f, k]\n{(f, k): 1}\n{(f, k): v for f, k in x}\n"
                                 "for (f, k), v in d.items(): pass\n[v for (f, k), v in sorted(d.items())]\n"
                                 "d[f][k]\n{f: 1}\nfor f, v in d.items(): pass\nfor (f, k) in pairs: pass"))
    assert len(found) == 6 and "((f, k), v) in sorted(d.items())" in found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_names_no_lambda(path):
    """A notebook calls thesislib's functions; it defines none, not even as a named lambda."""
    named = [line for tree in code_trees(path) for line in named_lambdas(tree)]
    assert not named, f"{path.name} names lambdas: {named}"


@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if p.stem in NO_TUPLE_KEYS], ids=lambda p: p.name)
def test_notebook_uses_no_tuple_keys(path):
    """The notebook's data are nested dicts (``models[family][kind][k]``), never keyed by tuples."""
    keys = [key for tree in code_trees(path) for key in tuple_keys(tree)]
    assert not keys, f"{path.name} keys by tuples: {keys}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_is_in_the_toc_and_writes_its_chapters_results(path):
    assert f"notebooks/{path.stem}" in (ROOT / "_toc.yml").read_text()
    source = "".join("".join(c["source"]) for c in cells(path))
    assert f'nb = start("{path.stem}", globals())' in source and "nb.run.write(" in source


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_parameters_cell_is_the_chapters(path):
    """The cell declares exactly the chapter's parameters, None (the profile's value) for each
    profile-dependent one, each option's default, and the chapter's meanings as comments, which
    papermill shows: tools/parameters_cell.py writes it."""
    import papermill

    from thesislib.profiles import chapters

    chapter = chapters()[path.stem]
    first = [c for c in cells(path) if c["cell_type"] == "code"][0]
    assert "".join(first["source"]) == chapter.parameters_cell(), "run: python tools/parameters_cell.py"
    shown = papermill.inspect_notebook(str(path))
    assert list(shown) == [*CONVENTIONAL_ORDER, *chapter.all_options, *chapter.params]
    for name, param in chapter.params.items():
        assert shown[name]["default"] == "None" and shown[name]["help"].startswith(param.help)
        assert shown[name]["inferred_type_name"] == f"Optional[{param.kind.__name__}]"
    for name, option in chapter.all_options.items():
        assert shown[name]["help"] == option.help and ast.literal_eval(shown[name]["default"]) == option.default
    assert shown["seed"]["inferred_type_name"] == "Optional[int]" and shown["seed"]["default"] == "None" \
        and shown["seed"]["help"] == f"{chapter.seed_help}; None: the profile's block"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_opens_with_the_thesis_and_its_computed_run_time(path):
    first = cells(path)[0]
    assert first["cell_type"] == "markdown" and "".join(first["source"]).startswith("# ")
    assert "{cite}`thesis`" in "".join(first["source"])
    assert f"```{{run-time}} {path.stem}\n```" in "".join(first["source"])


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_setup_cells_collapse_in_the_book(path):
    code = [c for c in cells(path) if c["cell_type"] == "code"]
    assert "hide-cell" in code[0]["metadata"]["tags"] and "hide-input" in code[1]["metadata"]["tags"]
    from thesislib.profiles import chapter

    # the resolving cell opens with the generated call, which refuses unknown names before any work
    assert "".join(code[1]["source"]).startswith(chapter(path.stem).resolve_lines() + "\n")


def test_readme_shows_the_ci_command():
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci and "make test" in (ROOT / "README.md").read_text()


def test_book_cache_key_changes_with_code_and_profile(tmp_path):
    import sys

    sys.path.insert(0, str(ROOT / "book" / "_ext"))
    from companion import code_hash

    (tmp_path / "thesislib").mkdir()
    (tmp_path / "thesislib" / "a.py").write_text("x = 1\n")
    first = code_hash(tmp_path, "book")
    assert code_hash(tmp_path, "book") == first
    assert code_hash(tmp_path, "smoke") != first
    (tmp_path / "thesislib" / "a.py").write_text("x = 2\n")
    assert code_hash(tmp_path, "book") != first


@pytest.mark.parametrize("source", ["vmrd", "coco"])
def test_notebook_03_runs_on_real_data(tmp_path, source):
    """Notebook 03 end to end at smoke on the hand-made VMRD tree and COCO-style file."""
    import papermill
    from real_data import VMRD_SPLITS, write_coco, write_vmrd

    root = write_vmrd(tmp_path / "VMRD") if source == "vmrd" else write_coco(tmp_path / "coco")
    papermill.execute_notebook(str(ROOT / "notebooks" / "03_relationship_models.ipynb"), str(tmp_path / "out.ipynb"),
                               parameters={"profile": "smoke", "data_source": source, "data_root": str(root),
                                           "results_dir": str(tmp_path / "results")},
                               cwd=str(ROOT / "notebooks"), progress_bar=False)
    record = json.loads((tmp_path / "results" / "smoke" / f"03_relationship_models-{source}.json").read_text())
    assert record["notebook"] == f"03_relationship_models-{source}"
    assert record["params"]["data_source"] == source and record["params"]["families"] == source
    assert set(record["metrics"]["f1"]) == {source}
    data = record["metrics"]["data"][source]
    if source == "vmrd":
        assert data["train_scenes"] == len(VMRD_SPLITS["trainval"])
        assert data["val_scenes"] + data["test_scenes"] == len(VMRD_SPLITS["test"]) and data["test_scenes"] >= 1
        assert record["metrics"]["by_difficulty"]["cycles"][source]["gn"]["f1"] is None  # VMRD has no 2-cycle
    assert record["metrics"]["physical"] == {}  # the lift label needs the simulator
    assert not (tmp_path / "results" / "smoke" / "03_relationship_models.json").exists()


def test_notebook_03_refuses_a_bad_data_root_before_any_work(tmp_path):
    import papermill

    with pytest.raises(papermill.PapermillExecutionError, match="data_root must be a COCO-style JSON file"):
        papermill.execute_notebook(str(ROOT / "notebooks" / "03_relationship_models.ipynb"), str(tmp_path / "out.ipynb"),
                                   parameters={"profile": "smoke", "data_source": "coco", "data_root": str(tmp_path),
                                               "results_dir": str(tmp_path / "results")},
                                   cwd=str(ROOT / "notebooks"), progress_bar=False)
    assert not (tmp_path / "results").exists()


def test_run_time_table_reads_the_results_files_provenance():
    import sys

    sys.path.insert(0, str(ROOT / "book" / "_ext"))
    from companion import _duration, _run_cell

    assert _duration(42.4) == "42 s" and _duration(60) == "1 min 00 s" and _duration(3725.6) == "62 min 06 s"
    record = {"provenance": {"elapsed_s": 148.2, "device": "cpu", "started": "2026-12-15T05:37:05+00:00"}}
    assert _run_cell(record) == "2 min 28 s (cpu, 2026-12-15)"
    assert _run_cell(None) == "not in this build"
