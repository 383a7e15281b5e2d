"""The docs build with mkdocs in strict mode (a warning fails), and the API reference
covers every public name."""

import re
import subprocess
import sys
from pathlib import Path

import spherebot_mj as sb

ROOT = Path(__file__).resolve().parents[1]


def test_docs_build_without_warnings_and_document_the_public_api(tmp_path):
    res = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                          str(tmp_path / "site")], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "WARNING" not in res.stderr, res.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text(encoding="utf-8")
    aliases = {"laws": "names", "resolve_law": "resolve", "DEFAULT_SCENARIOS": "DEFAULT_SCENARIOS"}
    missing = [name for name in sb.__all__ if name != "__version__"
               and f'id="{_anchor(name, aliases)}' not in api]
    assert not missing, f"not in docs/api.md: {missing}"


def _anchor(name, aliases):
    obj = getattr(sb, name)
    module = getattr(obj, "__module__", None) or f"spherebot_mj.{sb._WHERE[name]}"  # a constant
    return f"{module}.{aliases.get(name, getattr(obj, '__name__', name))}" if module else name


def test_the_slope_closed_forms_say_where_they_hold():
    """g sin(alpha) / (1 + k) holds for rolling about a principal axis across the slope, and the
    paper's offset m g sin(alpha) / kp is a linearisation: every paragraph of the README and the
    docs that states one says so."""
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for p in re.split(r"\n\s*\n", path.read_text()):
            flat = " ".join(p.split())
            if "sin α / (1 + k)" in flat:
                assert "principal" in flat, (path.name, flat[:120])
            if "m g sin α / kp" in flat:
                assert "linearis" in flat, (path.name, flat[:120])
