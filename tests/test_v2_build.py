"""`b3py build` writes what the editors' own build writes, byte for byte (issue 24): each
generation of v2 files as the editor that writes that generation builds it. The references were
made with the editors' own code (tests/data/v2-build-reference/README.md says how)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from helpers import DATA

REF = DATA / "v2-build-reference"
SAMPLES = DATA / "behavior3-v2-samples"
B3PY = str(Path(sys.executable).parent / "b3py")
SOURCES = {"codetypess-vscode-behavior3": SAMPLES / "codetypess-vscode-behavior3@c4779a0/sample",
           "zhandouxiaojiji-behavior3editor": SAMPLES / "zhandouxiaojiji-behavior3editor@9d0261f/sample",
           "zhongfq-behavior3-ts": SAMPLES / "zhongfq-behavior3-ts@f905669/example"}
# (sample, the editor build that speaks for its files' generation)
CASES = [("zhandouxiaojiji-behavior3editor", "electron-9d0261f"),   # 1.8.0, 1.8.1
         ("zhongfq-behavior3-ts", "electron-9d0261f"),              # no version: pre-1.8
         ("codetypess-vscode-behavior3", "vscode-c4779a0"),         # 2.0.0: $id, $override
         ("zhandouxiaojiji-behavior3editor", "vscode-c4779a0"),     # (it builds 1.8 the same)
         ("codetypess-vscode-behavior3", "vscode-de7c9d9"),         # 2.2.0 (sources-2.2)
         ("zhandouxiaojiji-behavior3editor", "vscode-de7c9d9"),
         ("zhongfq-behavior3-ts", "vscode-de7c9d9")]


def _build(src: Path, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run([B3PY, "build", str(src), "-o", str(out)], capture_output=True,
                          text=True, timeout=300)


@pytest.mark.parametrize("sample, editor", CASES)
def test_build_equals_the_editors_build_byte_for_byte(tmp_path, sample, editor):
    src = REF / "sources-2.2" / sample if editor == "vscode-de7c9d9" else SOURCES[sample]
    p = _build(src, tmp_path / "out")
    assert "Traceback" not in p.stderr, p.stderr
    want = sorted(f.relative_to(REF / editor / sample) for f in (REF / editor / sample).rglob("*.json"))
    assert want, "no reference files"
    differ = [str(f) for f in want
              if (tmp_path / "out" / f).read_bytes() != (REF / editor / sample / f).read_bytes()]
    assert not differ, f"{len(differ)} of {len(want)} differ from {editor}: {differ}"


def test_the_electron_build_ignores_overrides_which_b3py_applies():
    """Why the 2.0 files are held to the VS Code editor of their time: the Electron editor's
    build (1.9.0) leaves `$override` patches out, b3py and the editor that wrote them apply
    them."""
    a = (REF / "electron-9d0261f/codetypess-vscode-behavior3/vars/test-vars.json").read_text()
    b = (REF / "vscode-c4779a0/codetypess-vscode-behavior3/vars/test-vars.json").read_text()
    assert '"message": "hello"' in a and '"message": "helloxxxx"' in b


def test_a_variable_named_like_a_javascript_keyword_is_a_warning(tmp_path):
    import json
    (tmp_path / "t.json").write_text(json.dumps({"name": "t", "version": "2.1.0", "root": {
        "id": "1", "name": "Let", "args": {"value": 1}, "input": [""], "output": ["in"]}}))
    p = _build(tmp_path, tmp_path / "out")
    assert p.returncode == 0, p.stderr
    assert "'in' is a JavaScript keyword: an expression cannot name this variable" in p.stderr
    assert (tmp_path / "out" / "t.json").is_file()
