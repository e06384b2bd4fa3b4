"""The built-book check: a page that shows the build path fails; progress bars fail only when strict."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("check_book_html", ROOT / "tools" / "check_book_html.py")
check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check)


def test_the_build_path_fails_and_bars_fail_only_when_strict(tmp_path):
    (tmp_path / "clean.html").write_text("<p>F1 0.42</p>")
    assert check.main([str(tmp_path)]) == 0 and check.main([str(tmp_path), "--strict"]) == 0
    (tmp_path / "bar.html").write_text("<pre>100%|██████████| 3/3 [00:00&lt;00:00, 93.33it/s]</pre>")
    assert check.main([str(tmp_path)]) == 0 and check.main([str(tmp_path), "--strict"]) == 1
    (tmp_path / "path.html").write_text(f"<pre>{ROOT}/.venv/lib/python3.11/site-packages/tqdm/auto.py:21: TqdmWarning</pre>")
    assert check.main([str(tmp_path)]) == 1
    paths, bars = check.problems(tmp_path, ROOT)
    assert [p.split(":")[0] for p in paths] == ["path.html"] and [b.split(":")[0] for b in bars] == ["bar.html"]
    assert check.main([str(tmp_path / "missing")]) == 2
