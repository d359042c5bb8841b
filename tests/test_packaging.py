"""Installs: the test venv is an editable install (README's set-up); a wheel carries cli/,
schemas/ and trees/ inside the package; neither installs a top-level ``cli`` module."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import b3py

ROOT = Path(__file__).resolve().parent.parent


def test_editable_install_runs_the_source_tree():
    # the README's set-up is `pip install -e`: the package, its command line, its schemas and
    # trees must all come from this checkout
    assert Path(b3py.__file__).resolve().parent == ROOT / "b3py"
    import b3py.cli.main as climain
    from b3py.schemas import schema_dir
    from b3py.trees import tree_dir
    assert Path(climain.__file__).resolve() == ROOT / "cli" / "main.py"
    assert schema_dir().resolve() == ROOT / "schemas"
    assert tree_dir().resolve() == ROOT / "trees"
    out = subprocess.run([str(Path(sys.executable).parent / "b3py"), "--version"],
                         capture_output=True, text=True, cwd="/")
    assert out.returncode == 0 and b3py.__version__ in out.stdout, out.stderr
    no_cli = subprocess.run([sys.executable, "-c", "import cli"], capture_output=True, text=True,
                            cwd="/")
    assert no_cli.returncode != 0 and "No module named 'cli'" in no_cli.stderr


def test_wheel_puts_cli_schemas_and_trees_inside_the_package(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path),
                    str(ROOT)], check=True, capture_output=True, timeout=300)
    whl = next(tmp_path.glob("b3py-*.whl"))
    names = zipfile.ZipFile(whl).namelist()
    assert "b3py/cli/main.py" in names and "b3py/schemas/experiment.schema.json" in names
    assert "b3py/trees/fire-scenario-2.json" in names
    assert "b3py/traces/viewer.html" in names and "b3py/py.typed" in names  # (issue 21: moved)
    tops = {n.split("/")[0] for n in names}
    assert tops == {"b3py", f"{whl.name.split('-py3')[0]}.dist-info"}, tops
    unpacked = tmp_path / "site"
    zipfile.ZipFile(whl).extractall(unpacked)
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import b3py, b3py.cli.main as m;"
            "from b3py.schemas import schema_dir; from b3py.trees import tree_dir;"
            "print(b3py.__file__, m.__file__, schema_dir(), tree_dir(), sep='\\n')")
    out = subprocess.run([sys.executable, "-c", code, str(unpacked)], capture_output=True,
                         text=True, cwd="/", check=True).stdout.split()
    assert all(p.startswith(str(unpacked)) for p in out), out
