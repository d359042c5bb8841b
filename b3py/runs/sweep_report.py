"""The files of a sweep: sweep.json, sweep.md, points.csv, best.yaml and the plots.

Nothing in them depends on where the trials ran or how long they took (timings go to the
terminal), so the same sweep gives the same files on one process, many, or a cluster.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path
from typing import Any

from b3py.base.atomic import write_json, write_text
from b3py.runs.report import _clean, code, csv_cell, md, save_figure


def _f(v: Any) -> str:
    """An objective value (4 decimals), or – for none."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.4f}" if isinstance(v, float) else str(v)


def _p(v: Any) -> str:
    """A parameter value (4 significant digits)."""
    if v is None:
        return "–"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def points_csv(result: dict) -> str:
    names = [f"{d['node']}/{d['key']}" for d in result["sweep"]["space"]]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["point", "batch", "state", "value", "trials", *names])
    for p in result["points"]:
        w.writerow([p["number"], p["batch"], p["state"], csv_cell(p["value"]), p["trials"],
                    *[csv_cell(p["params"].get(n)) for n in names]])
    return buf.getvalue()


def best_yaml(result: dict, out: Path) -> str | None:
    """An experiment file with the best point's settings as overrides: `b3py trials best.yaml`
    runs it (on the first held-out seed, with the held-out trial count)."""
    import yaml
    best = result["best"]
    if best is None:
        return None
    s = result["sweep"]
    tree = s["tree"]
    try:
        tree = os.path.relpath(tree, out.resolve())
    except ValueError:  # another drive (Windows): keep it absolute
        pass
    doc: dict[str, Any] = {"scenario": s["scenario"], "tree": tree}
    if s.get("tree_name"):
        doc["tree_name"] = s["tree_name"]
    gym = s["scenario"].startswith("gym:")  # (its trials are episodes; its baseline flat-q)
    baseline: str | None = "random"
    if gym:  # (where flat Q-learning can learn a table over the observations)
        from b3py.runs.gym.envs import EnvSpec
        from b3py.runs.gym.training import flat_fits
        baseline = "flat-q" if flat_fits(EnvSpec.parse(s["scenario"][4:]).make()) else None
    doc.update({"trials": s["holdout_trials"], ("episodes" if gym else "iterations"):
                s["iterations"], "seed": s["holdout_seeds"][0],
                **({"baseline": baseline} if baseline else {}),
                "out": "best-trials", "overrides": best["overrides"]})
    head = (f"# The best point of the sweep (point {best['number']}, objective "
            f"{_f(best['value'])} on the training seeds).\n# b3py trials {out / 'best.yaml'}\n")
    return head + yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


def _objective(s: dict) -> str:
    if s["scenario"].startswith("gym:"):
        return ("the greedy tree's return after the episodes, exact (sampled where the "
                "environment has no transition table; mean over trials)")
    return "the mean of the accuracies" if s["objective"] == "mean" else md(s["objective"])


def markdown(result: dict, plots: list[str]) -> str:
    s = result["sweep"]
    space = s["space"]
    names = [f"{d['node']}/{d['key']}" for d in space]
    lines = [f"# Sweep: {s['scenario']} on {code(Path(s['tree']).name)}", ""]
    lines.append(f"{result['points_done']} of {s['points']} points "
                 f"({s['sampler']} sampler, seed {s['seed']}, batches of {s['batch']}), each "
                 f"{s['trials_per_point']} trial(s) × {len(s['train_seeds'])} training seed(s) "
                 f"× {s['iterations']} "
                 f"{'episodes' if s['scenario'].startswith('gym:') else 'iterations'}; objective: "
                 f"{_objective(s)}"
                 f"{'' if result['complete'] else ' (not finished: run the same command to go on)'}.")
    lines.append("")
    done = [p for p in result["points"] if p["state"] == "complete"]
    pruned = sum(p["state"] == "pruned" for p in result["points"])
    if pruned:
        lines += [f"{pruned} point(s) pruned after part of their trials (median rule).", ""]
    lines += ["## Best points", "", "| point | objective | " + " | ".join(map(md, names)) + " |",
              "|---" * (len(names) + 2) + "|"]
    for p in sorted(done, key=lambda p: (-p["value"], p["number"]))[:10]:
        lines.append(f"| {p['number']} | {_f(p['value'])} | " +
                     " | ".join(_p(p["params"].get(n)) for n in names) + " |")
    h = result.get("holdout")
    lines += ["", "## Held-out evaluation", ""]
    if not h:
        lines.append("Not run yet (the search has not finished).")
    else:
        seeds = h["seeds"]
        shown = (f"{seeds[0]}–{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1))
                 else ", ".join(map(str, seeds)))
        lines += [f"The best point ({h['point']}) against the tree's own settings on held-out "
                  f"seeds {shown} ({h['trials_per_seed']} trials each; the spread is across "
                  "seeds):", "",
                  "| settings | mean | std across seeds | worst seed | best seed | "
                  + " | ".join(map(md, names)) + " |", "|---" * (len(names) + 5) + "|"]
        best_params = result["best"]["params"] if result["best"] else {}
        for label, arm, params in (("best point", "best", best_params),
                                   ("the tree's own", "tree", h["tree"].get("settings", {}))):
            a = h[arm]
            lines.append(f"| {label} | {_f(a['mean'])} | {_f(a['std'])} | {_f(a['min'])} | "
                         f"{_f(a['max'])} | " + " | ".join(_p(params.get(n)) for n in names) + " |")
    imp = result.get("importance")
    if imp:
        lines += ["", "## Which parameters mattered", "",
                  "Optuna's PED-ANOVA importance over the finished points (sums to 1):", ""]
        for k, v in sorted(imp.items(), key=lambda kv: -kv[1]):
            lines.append(f"- {md(k)}: {v:.3f}")
    for p in plots:
        if p.endswith(".png"):
            lines += ["", f"![{Path(p).stem}]({Path(p).name})"]
    lines += ["", "`best.yaml` runs the best settings as an experiment: "
              "`b3py trials best.yaml`."]
    return "\n".join(lines) + "\n"


def plot(result: dict, out: Path) -> list[Path]:
    """objective.png/svg (each point's objective and the best so far) and params.png/svg (the
    objective against each parameter); [] without matplotlib."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    pts = [p for p in result["points"] if p["value"] is not None]
    if not pts:
        return []
    paths: list[Path] = []
    with matplotlib.rc_context({"svg.hashsalt": "b3py", "svg.fonttype": "path"}):
        fig, ax = plt.subplots(figsize=(7, 3.8), dpi=110)
        xs = [p["number"] for p in pts]
        ys = [p["value"] for p in pts]
        done = [(p["number"], p["value"]) for p in pts if p["state"] == "complete"]
        colours = ["tab:blue" if p["state"] == "complete" else "tab:gray" for p in pts]
        ax.scatter(xs, ys, c=colours, s=18, label="point (grey: pruned)")
        if done:
            best, run = [], -math.inf
            for _, v in done:
                run = max(run, v)
                best.append(run)
            ax.step([n for n, _ in done], best, where="post", color="tab:orange",
                    label="best so far")
        ax.set_xlabel("point")
        ax.set_ylabel("objective (training seeds)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, frameon=False)
        fig.tight_layout()
        paths += save_figure(fig, out, "objective")
        plt.close(fig)
        space = result["sweep"]["space"]
        n = len(space)
        fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2), dpi=110, squeeze=False)
        for ax, d in zip(axes[0], space):
            name = f"{d['node']}/{d['key']}"
            vals = [(p["params"].get(name), p["value"]) for p in pts]
            if d.get("choices") is not None:
                labels = [str(c) for c in d["choices"]]
                ax.scatter([labels.index(str(v)) for v, _ in vals], [y for _, y in vals], s=14,
                           c=colours)
                ax.set_xticks(range(len(labels)), labels)
            else:
                ax.scatter([v for v, _ in vals], [y for _, y in vals], s=14, c=colours)
                if d.get("log"):
                    ax.set_xscale("log")
            ax.set_xlabel(name, fontsize=8)
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel("objective")
        fig.tight_layout()
        paths += save_figure(fig, out, "params")
        plt.close(fig)
    return paths


def write(result: dict, out: str | Path, plots: bool = True) -> list[Path]:
    """Every file of the sweep into ``out``; returns the files written."""
    out = Path(out)
    result = _clean(result)
    written = [out / "sweep.json", out / "points.csv"]
    write_json(out / "sweep.json", result)
    write_text(out / "points.csv", points_csv(result))
    drawn = plot(result, out) if plots else []
    written += drawn
    write_text(out / "sweep.md", markdown(result, [str(p) for p in drawn]))
    written.append(out / "sweep.md")
    text = best_yaml(result, out)
    if text is not None:
        write_text(out / "best.yaml", text)
        written.append(out / "best.yaml")
    return written
