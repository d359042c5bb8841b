"""The mutation run (issue 26): cosmic-ray plants one-line defects in the modules where one
wrong line changes what a tree means, and runs the tests that should catch each.

    .venv/bin/pip install -e ".[mutation]"
    .venv/bin/python tools/mutation.py                 # every module below
    .venv/bin/python tools/mutation.py core/actions    # one (a path under b3py/, no .py)
    .venv/bin/python tools/mutation.py --sample 40 --seed 1 v2/nodes   # a seeded sample

``--sample N`` keeps N mutants of each module, drawn with ``numpy.random.default_rng(seed)``
(the same seed gives the same sample): a whole module can hold 700 mutants, hours of tests.

It mutates the source files in place (cosmic-ray restores each), so run it in a clone of its
own, not in a working tree you are editing (with the README's set-up done there: the oracle
tests need ``npm ci --prefix tests/oracle``; the run stops if the tests fail unmutated). Each
module's sessions are kept in ``mutation/<module>.sqlite``; ``cr-report
mutation/<module>.sqlite`` lists the survivors. Slow (a minute a mutant or less, sequentially):
not in CI. The scores of the last run are in
CHANGES.md and docs/testing.md.
"""

from __future__ import annotations

import argparse
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np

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
    "v2/nodes": "tests/test_mutation_survivors.py tests/test_v2_runtime.py",
    "v2/data_nodes": "tests/test_mutation_survivors.py tests/test_v2_runtime.py tests/test_round3.py",
    "v2/runtime": "tests/test_mutation_survivors.py tests/test_v2_runtime.py tests/test_v2_learning.py",
    "v2/compiled": "tests/test_mutation_survivors.py tests/test_v2_runtime.py",
    "learning/nodes": "tests/test_mutation_survivors.py tests/test_learning.py tests/test_v2_learning.py",
    "learning/qtable": "tests/test_mutation_survivors.py tests/test_learning.py tests/test_v2_learning.py",
    "learning/fused": "tests/test_learning.py tests/test_draws.py",
    "learning/draws": "tests/test_draws.py tests/test_learning.py",
    "classic/formats": "tests/test_mutation_survivors.py tests/test_loader.py tests/test_validity.py",
    "batch/learning": "tests/test_batch_trials.py",
    "batch/streams": "tests/test_batch_trials.py",
}


def sample(db: Path, n: int, seed: int) -> None:
    """Keep a seeded sample of ``n`` pending mutants in a fresh session, drop the rest."""
    con = sqlite3.connect(db)
    jobs = sorted(r[0] for r in con.execute(
        "select job_id from work_items where job_id not in (select job_id from work_results)"))
    if len(jobs) > n:
        keep = set(np.random.default_rng(seed).choice(jobs, n, replace=False).tolist())
        drop = [(j,) for j in jobs if j not in keep]
        con.executemany("delete from mutation_specs where job_id = ?", drop)
        con.executemany("delete from work_items where job_id = ?", drop)
        con.commit()
    con.close()


def survivors(db: Path) -> str:
    """The diffs of the mutants that no test killed."""
    con = sqlite3.connect(db)
    rows = con.execute("select job_id, diff from work_results where upper(test_outcome) = 'SURVIVED'")
    return "\n".join(f"-- {j}\n{d}" for j, d in rows)


def run(module: str, n: int | None = None, seed: int = 1) -> str:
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
    # the tests must pass unmutated first: a suite that fails for another reason (a missing
    # oracle file in a fresh clone) would "kill" every mutant
    base = subprocess.run(f"{PY} -m pytest {FAST} {MODULES[module]}".split(), cwd=ROOT,
                          capture_output=True, text=True)
    if base.returncode != 0:
        tail = "\n".join(base.stdout.strip().splitlines()[-5:])
        raise SystemExit(f"b3py/{module}.py: its tests fail without a mutant, so no mutant "
                         f"can be scored:\n{tail}")
    if not db.exists():
        subprocess.run([str(BIN / "cosmic-ray"), "init", str(cfg), str(db)], check=True, cwd=ROOT)
        if n is not None:
            sample(db, n, seed)
    subprocess.run([str(BIN / "cosmic-ray"), "exec", str(cfg), str(db)], check=True, cwd=ROOT)
    rep = subprocess.run([str(BIN / "cr-report"), str(db), "--show-pending"], capture_output=True,
                         text=True, cwd=ROOT).stdout
    (out / f"{name}.survivors.txt").write_text(survivors(db))
    return "\n".join(rep.strip().splitlines()[-3:])


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("modules", nargs="*", help="paths under b3py/ without .py (default: all)")
    ap.add_argument("--sample", type=int, help="mutants kept per module (a fresh session only)")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    for m in a.modules or list(MODULES):
        print(f"== b3py/{m}.py", flush=True)
        print(run(m, a.sample, a.seed), flush=True)
