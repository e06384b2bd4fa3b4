"""tools/uv_flags.py: pip's package sources, as uv's flags."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _flags():
    spec = importlib.util.spec_from_file_location("uv_flags", ROOT / "tools" / "uv_flags.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.flags


def test_pip_config_becomes_uv_flags_once_each(tmp_path):
    constraints = tmp_path / "constraints.txt"
    constraints.write_text("torch<=2.14.1\n")
    listed = "\n".join([":env:.find-links='/opt/wheels'", "global.find-links='/opt/wheels'",
                        "global.extra-index-url='file:///a/simple file:///b/simple'",
                        f"global.constraint='{constraints}'", "global.constraint='/no/such/file'",
                        "global.cert='/etc/ssl/certs/ca.crt'", "global.index-url='https://mirror/simple'"])
    assert _flags()(listed) == ["--index-strategy", "unsafe-best-match", "--find-links", "/opt/wheels",
                                "--extra-index-url", "file:///a/simple", "--extra-index-url", "file:///b/simple",
                                "--constraint", str(constraints), "--index-url", "https://mirror/simple"]
    assert _flags()("") == ["--index-strategy", "unsafe-best-match"]  # no configuration: uv's defaults
    # make setup's install of the hashed lock: the constraint files left out (uv refuses them there)
    assert "--constraint" not in _flags()(listed, constraints=False)
    assert _flags()(listed, constraints=False)[-2:] == ["--index-url", "https://mirror/simple"]
