"""tools/execute_notebooks.py, the one way every build executes the notebooks: its order, its key,
a copy served only while current, atomic writes and a failure that names its notebook; and, with
``--execute-notebooks DIR`` (``make test``, ``make notebooks``), every notebook executed at
``THESISLIB_PROFILE`` into DIR, longest first, so that the short tests fill in around them."""

import importlib.util
import os
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("execute_notebooks", ROOT / "tools" / "execute_notebooks.py")
tool = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tool)

# Their smoke times on two workers (03 about 115 s, 07 and 05 65 s, the others 20-45 s): the longest
# first, so that neither worker is left with a long one at the end; 09, which reads 03's models (a job
# that another process runs is waited for, thesislib.jobs), last. Any other notebook follows.
SMOKE_ORDER = ("03", "07", "05", "06", "04", "02", "01", "08", "09")


def _longest_first(names):
    return sorted(names, key=lambda n: SMOKE_ORDER.index(n[:2]) if n[:2] in SMOKE_ORDER else len(SMOKE_ORDER))


@pytest.mark.notebooks
@pytest.mark.parametrize("name", _longest_first(tool.toc_notebooks()))
def test_notebook_executes(name, request):
    out = Path(request.config.getoption("--execute-notebooks")).resolve()
    profile = os.environ.get("THESISLIB_PROFILE", "smoke")
    tool.execute(name, profile, out, force=True)
    stamp = tool.stamp_of(out / "notebooks" / f"{name}.ipynb")
    assert stamp["profile"] == profile and stamp["results"]  # a copy that names the results files its run wrote
    for path, digest in stamp["results"].items():
        assert Path(path).name.startswith(name) and tool._sha256(tool.ROOT / path) == digest


def test_the_order_is_the_books_reading_order_and_09_comes_after_03():
    names = tool.toc_notebooks()
    assert sorted(names) == sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert names.index("09_picking_order") > names.index("03_relationship_models")
    assert sorted(n[:2] for n in names) == sorted(SMOKE_ORDER)  # every notebook has its place in the smoke order


def _root(tmp_path, code):
    """A repository with one notebook ``a`` that runs ``code`` and a package of one file."""
    root = tmp_path / "repo"
    (root / "notebooks").mkdir(parents=True)
    (root / "thesislib").mkdir()
    (root / "thesislib" / "m.py").write_text("x = 1\n")
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code)])
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(notebook, root / "notebooks" / "a.ipynb")
    return root


def test_the_key_changes_with_the_notebook_the_code_the_profile_the_threads_and_the_environment(tmp_path, monkeypatch):
    root = _root(tmp_path, "1 + 1")
    first = tool.execution_key("a", "book", root, environment="env-1")
    assert tool.execution_key("a", "book", root, environment="env-1") == first
    assert tool.execution_key("a", "smoke", root, environment="env-1") != first
    assert tool.execution_key("a", "book", root, environment="env-2") != first
    monkeypatch.setenv("OMP_NUM_THREADS", "7")  # another count of threads sums in another order
    assert tool.execution_key("a", "book", root, environment="env-1") != first
    monkeypatch.undo()
    (root / "thesislib" / "m.py").write_text("x = 2\n")
    second = tool.execution_key("a", "book", root, environment="env-1")
    assert second != first
    (root / "notebooks" / "a.ipynb").write_text((root / "notebooks" / "a.ipynb").read_text().replace("1 + 1", "1 + 2"))
    assert tool.execution_key("a", "book", root, environment="env-1") != second


def test_a_copy_is_served_only_while_its_key_and_its_results_file_hold(tmp_path):
    results = tmp_path / "repo" / "results" / "book" / "a.json"
    root = _root(tmp_path, f"from pathlib import Path\np = Path({str(results)!r})\np.parent.mkdir(parents=True, exist_ok=True)\n"
                           "p.write_text('{\"n\": 1}')\nprint('ran')")
    out = tmp_path / "executed"
    assert tool.execute("a", "book", out, root, environment="e")[0] == "executed"
    copy = out / "notebooks" / "a.ipynb"
    notebook = nbformat.read(copy, as_version=4)
    assert notebook.cells[0].outputs[0]["text"] == "ran\n"
    stamp = notebook["metadata"]["thesislib"]["execution"]
    assert stamp["profile"] == "book" and stamp["key"] == tool.execution_key("a", "book", root, environment="e")
    assert not list((out / "notebooks").glob(".*partial*"))  # the temporary name is gone
    assert tool.execute("a", "book", out, root, environment="e")[0] == "current"  # served, not run
    assert tool.execute("a", "book", out, root, environment="other")[0] == "executed"  # another environment
    assert stamp["results"] == {"results/book/a.json": tool._sha256(results)}
    results.write_text('{"n": 2}')  # another run rewrote the results file the copy came with
    assert tool.execute("a", "book", out, root, environment="other")[0] == "executed"
    results.unlink()  # or removed it
    assert not tool.is_current("a", "book", tool.execution_key("a", "book", root, environment="other"), out, root)
    assert tool.execute("a", "book", out, root, environment="other", force=True)[0] == "executed"


def test_a_failure_names_the_notebook_and_leaves_no_copy_a_build_would_trust(tmp_path):
    root = _root(tmp_path, "raise ValueError('seed must be an integer')")
    out = tmp_path / "executed"
    with pytest.raises(RuntimeError, match=r"(?s)notebook a failed at smoke: .*seed must be an integer"):
        tool.execute("a", "smoke", out, root, environment="e")
    assert not (out / "notebooks" / "a.ipynb").exists() and not list(out.rglob("*.ipynb"))


def test_a_run_that_writes_no_results_file_is_an_error_and_the_profile_is_restored(tmp_path, monkeypatch):
    root = _root(tmp_path, "import os\nprint(os.environ['THESISLIB_PROFILE'])")
    monkeypatch.setenv("THESISLIB_PROFILE", "smoke")
    with pytest.raises(RuntimeError, match=r"notebook a ran at book but wrote no results file a\*\.json"):
        tool.execute("a", "book", tmp_path / "executed", root, environment="e")
    assert os.environ["THESISLIB_PROFILE"] == "smoke"  # the caller's, not the notebook's
    assert not (tmp_path / "executed" / "notebooks" / "a.ipynb").exists()


def test_bad_arguments_are_refused_before_anything_runs(tmp_path):
    root = _root(tmp_path, "1")
    with pytest.raises(ValueError, match="profile must be one of smoke, book, full; got 'fast'"):
        tool.execute("a", "fast", tmp_path / "x", root, environment="e")
    with pytest.raises(ValueError, match="notebook must be one of a; got 'b'"):
        tool.execute("b", "book", tmp_path / "x", root, environment="e")
    with pytest.raises(SystemExit):
        tool.main(["--profile", "book", "--out", str(tmp_path / "x"), "99_nothing"])
    assert not (tmp_path / "x").exists()
