"""The mutation run (issue 26): cosmic-ray plants one-line defects in the modules where one
wrong line changes what a tree means, and runs the tests that should catch each.

    .venv/bin/pip install -e ".[mutation]"
    .venv/bin/python tools/mutation.py                 # every module below
    .venv/bin/python tools/mutation.py core/actions    # one (a path under b3py/, no .py)

It mutates the source files in place (cosmic-ray restores each), so run it in a clone of its
own, not in a working tree you are editing. Each module's sessions are kept in
``mutation/<module>.sqlite``; ``cr-report mutation/<module>.sqlite`` lists the survivors. Slow
(a minute a mutant or less, sequentially): not in CI. The scores of the last run are in
CHANGES.md and docs/testing.md.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
BIN = Path(sys.executable).parent
FAST = "-x -q -p no:cacheprovider"
# module (under b3py/) -> the tests that speak for it (the whole suite takes minutes a run)
CORE = "tests/test_mutation_survivors.py tests/test_nodes.py tests/test_compiled.py tests/test_oracle.py"
MODULES = {
    "core/actions": CORE,
    "core/decorators": CORE,
    "core/composites": CORE,
    "core/compiled": CORE,
    "v2/nodes": "tests/test_v2_runtime.py",
    "v2/data_nodes": "tests/test_v2_runtime.py tests/test_round3.py",
    "v2/runtime": "tests/test_v2_runtime.py tests/test_v2_learning.py",
    "learning/nodes": "tests/test_learning.py tests/test_v2_learning.py",
    "learning/qtable": "tests/test_learning.py tests/test_v2_learning.py",
    "classic/formats": "tests/test_loader.py tests/test_validity.py",
}


def run(module: str) -> str:
    out = ROOT / "mutation"
    out.mkdir(exist_ok=True)
    name = module.replace("/", ".")
    cfg = out / f"{name}.toml"
    cfg.write_text(f"""[cosmic-ray]
module-path = "b3py/{module}.py"
timeout = 300.0
excluded-modules = []
test-command = "{PY} -m pytest {FAST} {MODULES[module]}"

[cosmic-ray.distributor]
name = "local"
""")
    db = out / f"{name}.sqlite"
    if not db.exists():
        subprocess.run([str(BIN / "cosmic-ray"), "init", str(cfg), str(db)], check=True, cwd=ROOT)
    subprocess.run([str(BIN / "cosmic-ray"), "exec", str(cfg), str(db)], check=True, cwd=ROOT)
    rep = subprocess.run([str(BIN / "cr-report"), str(db), "--show-pending"], capture_output=True,
                         text=True, cwd=ROOT).stdout
    return "\n".join(rep.strip().splitlines()[-3:])


if __name__ == "__main__":
    for m in sys.argv[1:] or list(MODULES):
        print(f"== b3py/{m}.py")
        print(run(m))
