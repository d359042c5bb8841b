"""The report of gym trials: the tree beside flat Q-learning, every score exact.

``report.json`` (schemas/gym-report.schema.json), ``report.md`` (the table), ``curves.csv``
(the exact greedy return at each checkpoint, per arm and trial) and, with the plot extra,
``curves.png``/``curves.svg``.
"""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Any

from b3py.base.atomic import write_json, write_text

FORMAT = "b3py-gym-report"
VERSION = 1
ARMS = (("tree", "the tree"), ("flat", "flat Q-learning"))


def _f(v: Any) -> float | None:
    return None if v is None else float(v)


def _i(v: Any) -> int | None:
    return None if v is None else int(v)


def _arm(results: list[dict], key: str, optimum: float | None) -> dict | None:
    rows = [{**r[key], "final": _f(r[key]["final"]), "first_optimal": _i(r[key]["first_optimal"]),
             "steps": int(r[key]["steps"]), "illegal": int(r[key]["illegal"])}
            for r in results if key in r]
    if not rows:
        return None
    finals = [r["final"] for r in rows if r["final"] is not None]
    firsts = [r["first_optimal"] for r in rows]
    from b3py.runs.gym.training import is_optimal
    # (a final score holding a draw of some ties may read as the optimum by luck: not counted)
    optimal = [optimum is not None and r["final"] is not None and not r.get("tie_draws") and
               is_optimal(r["final"], optimum) for r in rows]
    reached = [f for f in firsts if f is not None]
    return {
        "final_mean": statistics.fmean(finals) if finals else None,
        "final_min": min(finals) if finals else None,
        "final_max": max(finals) if finals else None,
        "optimal_at_end": sum(optimal),
        "reached_optimal": len(reached),
        "first_optimal_median": statistics.median(reached) if reached else None,
        "first_optimal_max": max(reached) if reached else None,
        "steps_mean": statistics.fmean(r["steps"] for r in rows),
        "illegal_total": sum(r["illegal"] for r in rows),
        "cpu_seconds": sum(r["cpu"] for r in rows),
        "trials": [{"final": r["final"], "first_optimal": r["first_optimal"],
                    "steps": r["steps"], "illegal": r["illegal"],
                    "curve": [[int(e), float(v)] for e, v in r["curve"]],
                    **({"markov": bool(r["markov"])} if r.get("markov") is not None else {}),
                    **({"final_se": float(r["final_se"])} if "final_se" in r else {}),
                    **({"tie_draws": int(r["tie_draws"])} if "tie_draws" in r else {}),
                    **({"checkpoint_draws": int(r["checkpoint_draws"])}
                       if "checkpoint_draws" in r else {})}
                   for r in rows],
    }


def build(run: dict) -> dict:
    res = run["results"]
    opt = run["optimum"]
    return {"format": FORMAT, "version": VERSION, "env": run["env"],
            "settings": run["settings"], "optimum": _f(opt),
            "best_stationary": _f(res[0].get("stationary")) if res else None,
            "deterministic": bool(res[0].get("deterministic")) if res else False,
            "scoring": res[0].get("scoring", "exact") if res else "exact",
            "interrupted": bool(run.get("interrupted")),
            "arms": {key: a for key, _ in ARMS
                     for a in [_arm(res, key, opt)] if a is not None}}


def _num(v: Any, fmt: str = ".4f") -> str:
    return "–" if v is None else format(v, fmt)


def markdown(rep: dict) -> str:
    s = rep["settings"]
    flat = s.get("flat_episodes")
    sampled = rep.get("scoring") == "sampled"
    n = len((rep["arms"].get("tree") or {"trials": []})["trials"])
    head = [f"# {rep['env']}: {n if rep.get('interrupted') else s['trials']} trials × "
            f"{s['episodes']:,} episodes" + (f" (flat Q-learning: {flat:,})" if flat else "")
            + f", seed {s['seed']}" + (f" (interrupted: {n} of {s['trials']} trials finished)"
                                       if rep.get("interrupted") else ""), ""]
    if sampled:
        return "\n".join(head + _sampled_markdown(rep))
    lines = [*head,
             f"Optimum (value iteration on the environment's transition table, "
             f"{'within the time limit' if rep['optimum'] is not None else 'none: no table'}): "
             f"**{_num(rep['optimum'])}**"
             + (f"; best stationary policy found {_num(rep['best_stationary'])}"
                if rep.get("best_stationary") is not None else "") + ".",
             "", "| | exact greedy return (mean, min–max) | optimal at the end | episodes until "
             "optimal (median, max) | environment steps (mean) | illegal actions | CPU s |",
             "|---|---|---|---|---|---|---|"]
    for key, label in ARMS:
        a = rep["arms"].get(key)
        if a is None:
            continue
        n = len(a["trials"])
        first = (f"{_num(a['first_optimal_median'], ',.0f')}, {_num(a['first_optimal_max'], ',.0f')}"
                 f" ({a['reached_optimal']} of {n} reached it)")
        lines.append(f"| {label} | {_num(a['final_mean'])} ({_num(a['final_min'])}–"
                     f"{_num(a['final_max'])}) | {a['optimal_at_end']} of {n} | {first} | "
                     f"{a['steps_mean']:,.0f} | {a['illegal_total']:,} | {a['cpu_seconds']:.1f} |")
    every = s["eval_every"]
    tree_arm = rep["arms"].get("tree") or {"trials": []}
    drawn = sum(1 for t in tree_arm["trials"] if t.get("tie_draws"))
    cdrawn = sum(1 for t in tree_arm["trials"] if t.get("checkpoint_draws"))
    lines += ["", f"The greedy policy is scored on the environment's own model every {every} "
              "episodes and at the end (`docs/gym.md`: how); \"episodes until optimal\" is the "
              "first such checkpoint where it is optimal. At the end, and at any checkpoint that "
              "may be optimal, every tie the frozen tree meets is broken every way it can be, "
              "each way weighted by its chance, so a checkpoint counts as optimal only if its "
              "exact score is"
              + (f"; in {drawn} of {len(tree_arm['trials'])} trials some start states had "
                 "more ways than the limit and are one draw at the end (`tie_draws`; such a "
                 "final score is not counted as optimal)" if drawn
                 else "")
              + (f"; in {cdrawn} trials a checkpoint whose score reads as the optimum holds "
                 "such a draw and is not counted as optimal (`checkpoint_draws`)" if cdrawn
                 else "")
              + (". A checkpoint first runs each start once with its ties drawn; where that "
                 "falls short of the optimum the curve shows that draw (every way scores at "
                 "most the optimum, so the exact score is short of it too)"
                 if rep.get("deterministic") else "")
              + ". The tree's learned Q-tables: `qtables/trial-NNN.json` "
              "(`b3py.gym.load(tree, qtables=...)`)."
              + (" Illegal actions: Taxi's −10 steps during learning."
                 if rep["env"].startswith("Taxi") else ""), ""]
    return "\n".join(lines)


def _sampled_markdown(rep: dict) -> list[str]:
    """The report of an environment with no transition table: its scores are sampled."""
    s = rep["settings"]
    n_eval = s.get("eval_episodes", 100)
    lines = [f"{rep['env'].split(',')[0]} has no transition table (`env.unwrapped.P`) to score "
             f"on: each greedy return below is the mean over {n_eval:,} seeded episodes of "
             "the frozen greedy tree, the same episodes at every checkpoint of a trial. It "
             "is an estimate, not exact, and there is no optimum to reach.", "",
             "| | greedy return, sampled (mean, min–max) | standard error (mean) | "
             "environment steps (mean) | CPU s |", "|---|---|---|---|---|"]
    for key, label in ARMS:
        a = rep["arms"].get(key)
        if a is None:
            continue
        ses = [t["final_se"] for t in a["trials"] if "final_se" in t]
        se = statistics.fmean(ses) if ses else None
        lines.append(f"| {label} | {_num(a['final_mean'])} ({_num(a['final_min'])}–"
                     f"{_num(a['final_max'])}) | {_num(se)} | {a['steps_mean']:,.0f} | "
                     f"{a['cpu_seconds']:.1f} |")
    lines += ["", f"The greedy policy is scored every {s['eval_every']} episodes and at the "
              "end. The tree's learned Q-tables: `qtables/trial-NNN.json` "
              "(`b3py.gym.load(tree, qtables=...)`).", ""]
    return lines


def curves_csv(rep: dict) -> str:
    out = ["arm,trial,episode," + ("sampled_return" if rep.get("scoring") == "sampled"
                                   else "exact_return")]
    for key, _ in ARMS:
        a = rep["arms"].get(key)
        if a is None:
            continue
        for i, t in enumerate(a["trials"]):
            out += [f"{key},{i},{e},{v!r}" for e, v in t["curve"]]
    return "\n".join(out) + "\n"


def plot(rep: dict, out: Path) -> list[Path]:
    """The mean exact greedy return at each checkpoint, per arm, and the optimum."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    import numpy as np

    from b3py.runs.report import save_figure
    with matplotlib.rc_context({"svg.hashsalt": "b3py", "svg.fonttype": "path"}):
        fig, ax = plt.subplots(figsize=(8, 4.2), dpi=120)
        for key, label in ARMS:
            a = rep["arms"].get(key)
            if a is None or not a["trials"] or not a["trials"][0]["curve"]:
                continue
            x = [e for e, _ in a["trials"][0]["curve"]]
            y = np.mean([[v for _, v in t["curve"]] for t in a["trials"]], axis=0)
            ax.plot(x, y, label=label, linestyle="-" if key == "tree" else "--")
        if rep["optimum"] is not None:
            ax.axhline(rep["optimum"], color="grey", linewidth=0.8, label="optimum")
        ax.set_xlabel("episode")
        ax.set_ylabel(("sampled" if rep.get("scoring") == "sampled" else "exact")
                      + " greedy return (mean over trials)")
        ax.set_title(f"{rep['env']}: {rep['settings']['trials']} trials, seed "
                     f"{rep['settings']['seed']}", fontsize=10)
        if ax.get_legend_handles_labels()[0]:  # (no checkpoint at all: nothing to name)
            ax.legend(fontsize=8, frameon=False)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        paths = save_figure(fig, out, "curves")
        plt.close(fig)
    return paths


def write(run: dict, out: str | Path, plots: bool = True) -> tuple[dict, list[Path]]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rep = build(run)
    write_json(out / "report.json", rep)
    drawn = plot(rep, out) if plots else []
    write_text(out / "report.md", markdown(rep))
    write_text(out / "curves.csv", curves_csv(rep))
    written = [out / "report.json", *drawn, out / "report.md", out / "curves.csv"]
    for r in run["results"]:  # each trial's learned tables, for b3py.gym.load(qtables=...)
        if "qtable" in r:
            q = out / "qtables" / f"trial-{r['trial']:03d}.json"
            write_json(q, r["qtable"])
            written.append(q)
    return rep, written
