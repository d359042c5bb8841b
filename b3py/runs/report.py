"""Accuracy reports of ``b3py trials``: report.json, report.md, curves.csv, plots, Q-tables."""

from __future__ import annotations

import csv
import io
import math
import platform
from pathlib import Path
from typing import Any

import numpy as np

from b3py._version import __version__
from b3py.base.atomic import write_json, write_text
from b3py.runs import scenarios
from b3py.runs.trials import mean_curves, mean_table, moving_mean, moving_means

WINDOW = 20


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, np.generic):
        return _clean(v.item())
    return v


def build(run: dict) -> dict:
    """The report document (see schemas/report.schema.json)."""
    s = run["settings"]
    scn = scenarios.make(s.scenario)
    res = run["results"]
    arms = sorted({r["arm"] for r in res}, key=lambda a: a != "learning")
    tables = {a: mean_table(res, a, scn.behaviours) for a in arms}
    curves = {a: mean_curves(res, a) for a in arms}
    learning = [r for r in res if r["arm"] == "learning"]
    differs = run.get("paper_differences", [])
    return _clean({
        "format": "b3py-report", "version": 1,
        "settings": {"tree": s.tree, "tree_name": s.tree_name, "scenario": s.scenario,
                     "trials": s.trials, "iterations": s.iterations, "seed": s.seed,
                     "jobs": s.jobs, "baseline": s.baseline, "overrides": s.overrides,
                     "batch": s.batch},
        "versions": {"b3py": __version__, "python": platform.python_version(),
                     "numpy": np.__version__},
        "interrupted": run["interrupted"],
        "trials_done": len(learning),
        # the only values that differ between two runs with the same seed
        "measured": {"cpu_seconds": run["cpu_seconds"], "wall_seconds": run["wall_seconds"]},
        "behaviours": list(scn.behaviours),
        "paper": None if differs else scn.paper_table,
        "paper_differences": differs,
        "mean": tables,
        "per_trial": [{"trial": r["trial"], "arm": r["arm"], "accuracy": r["accuracy"],
                       "expected_ticks": r["counts"], "policy_ok": r["policy_ok"],
                       **({"measures": r["measures"]} if r.get("measures") else {})}
                      for r in res],
        "policies": [{"trial": r["trial"], "nodes": r["policies"]} for r in learning],
        # None: the scenario has no expert policy to compare with (policy_ok gives nothing)
        "policies_ok": (sum(all(r["policy_ok"].values()) for r in learning)
                        if any(r["policy_ok"] for r in learning) else None),
        "measures": {a: _mean_measures(res, a) for a in arms
                     if any(r.get("measures") for r in res if r["arm"] == a)},
        "curves": {a: {t: {"mean": v, "moving_mean": moving_mean(v, WINDOW),
                           "band": _band(res, a, t)}
                       for t, v in c.items()} for a, c in curves.items()},
    })


def _mean_measures(results: list[dict], arm: str) -> dict[str, float]:
    """The mean over an arm's trials of each of the scenario's own measures."""
    rows = [r.get("measures") or {} for r in results if r["arm"] == arm]
    names = list(dict.fromkeys(k for m in rows for k in m))
    return {k: float(np.mean([m[k] for m in rows if k in m])) for k in names}


def _band(results: list[dict], arm: str, title: str) -> dict[str, list[float]]:
    """The spread across trials: 25th and 75th percentiles of the per-trial moving means."""
    rows = [r["curves"][title] for r in results if r["arm"] == arm and title in r["curves"]]
    if not rows or not len(rows[0]):
        return {"p25": [], "p75": []}
    m = moving_means(rows, WINDOW)
    lo = np.full(m.shape[1], np.nan)
    hi = np.full(m.shape[1], np.nan)
    full = ~np.isnan(m).any(axis=0)  # most iterations: every trial has a value (vectorised)
    if full.any():
        lo[full], hi[full] = percentiles(m[:, full], (25, 75))
    for j in np.flatnonzero(~full):  # the rest as nanpercentile would, column by column
        col = m[:, j][~np.isnan(m[:, j])]
        if col.size:
            lo[j], hi[j] = percentiles(col[:, None], (25, 75))[:, 0]
    return {"p25": [float(x) for x in lo], "p75": [float(x) for x in hi]}


def percentiles(m: np.ndarray, qs: tuple[float, ...]) -> np.ndarray:
    """``np.percentile(m, qs, axis=0)`` of columns without NaN, bit for bit (its default,
    linear method, with its two-sided interpolation), without what np.percentile imports on
    first use (numpy.ma: ~10 ms of a short command's start-up)."""
    s = np.sort(m, axis=0)
    n = s.shape[0]
    out = np.empty((len(qs), s.shape[1]))
    for i, q in enumerate(qs):
        v = (n - 1) * (np.float64(q) / 100)
        lo = int(np.floor(v))
        hi = min(lo + 1, n - 1)
        g = v - lo
        a, b = s[lo], s[hi]
        d = b - a
        out[i] = b - d * (1 - g) if g >= 0.5 else a + d * g
    return out


def markdown(rep: dict, plot_file: str | None = None) -> str:
    s = rep["settings"]
    beh = rep["behaviours"]
    from b3py.runs.trees import tree_dir
    tree = code(s["tree"])
    if Path(s["tree"]).resolve().parent == tree_dir().resolve():
        tree = f"{code(Path(s['tree']).name)} (shipped with b3py)"
    lines = [f"# {s['scenario']}: accuracy of behaviour usage", "",
             f"Tree {tree}, {rep['trials_done']} trials × {s['iterations']} iterations, "
             f"seed {s['seed']}" + (" (interrupted: finished trials only)" if rep["interrupted"]
                                    else "") + ".", "",
             "| | " + " | ".join(beh) + " |", "|---" * (len(beh) + 1) + "|"]

    def row(label: str, table: dict) -> str:
        return f"| {label} | " + " | ".join("–" if table.get(b) is None else f"{table[b]:.3f}"
                                          for b in beh) + " |"

    lines.append(row("b3py", rep["mean"]["learning"]))
    if rep.get("paper"):
        lines.append(row("paper", rep["paper"]))
    differs = rep.get("paper_differences") or []
    if "random" in rep["mean"]:
        lines.append(row("random baseline", rep["mean"]["random"]))
    if differs and differs != ["the scenario has no published results"]:
        lines += ["", "The paper's row is not shown: this is not the paper's experiment ("
                  + "; ".join(differs) + ")."]
    if rep.get("policies_ok") is None:
        lines += ["", f"No expert policy to compare with: the {s['scenario']} scenario's "
                  "policy_ok gives none."]
    else:
        lines += ["", f"Greedy policies equal to the expert's in {rep['policies_ok']} of "
                  f"{rep['trials_done']} trials."]
    for arm, ms in (rep.get("measures") or {}).items():
        lines += ["", f"The scenario's own measures ({arm}, mean over the trials): "
                  + ", ".join(f"{md(k)} {v:.3f}" for k, v in ms.items()) + "."]
    lines += ["", "Learning-node accuracy (moving mean of "
              f"{WINDOW} iterations) at iterations 20, 50, 100 and the last:", ""]
    for arm, curves in rep["curves"].items():
        for title, c in curves.items():
            mm = c["moving_mean"]
            pts = [mm[i] if i < len(mm) else None for i in (19, 49, 99, len(mm) - 1)]
            lines.append(f"- {arm} · {md(title)}: " + ", ".join("–" if p is None else f"{p:.3f}"
                                                           for p in pts))
    if plot_file:
        lines += ["", f"![learning curves against the random baseline]({plot_file})"]
    return "\n".join(lines) + "\n"


def csv_cell(v: Any) -> Any:
    """A text cell a spreadsheet will not run: a leading = + - @ (or tab, CR) gets a quote."""
    if isinstance(v, str) and v[:1] in ("=", "+", "-", "@", "\t", "\r"):
        return "'" + v
    return v


def md(text: Any) -> str:
    """Text safe inside Markdown: its special characters escaped, control characters shown."""
    from b3py.classic.display import terminal_safe
    s = terminal_safe(str(text))
    for ch in "\\`*_[]<>|~":
        s = s.replace(ch, "\\" + ch)
    return s


def code(text: Any) -> str:
    """Text as a Markdown code span (backticks inside it become quotes)."""
    from b3py.classic.display import terminal_safe
    return "`" + terminal_safe(str(text)).replace("`", "'") + "`"


def curves_csv(rep: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["arm", "node", "iteration", "accuracy", "moving_mean"])
    for arm, curves in rep["curves"].items():
        for title, c in curves.items():
            for i, (v, m) in enumerate(zip(c["mean"], c["moving_mean"])):
                w.writerow([arm, csv_cell(title), i, "" if v is None else f"{v:.6g}",
                            "" if m is None else f"{m:.6g}"])
    return buf.getvalue()


def plot_title(rep: dict) -> str:
    s = rep["settings"]
    return (f"{s['scenario']}: {rep['trials_done']} trials × {s['iterations']} iterations, "
            f"seed {s['seed']} (band: 25–75 % of trials)")


def plot(rep: dict, out: Path) -> list[Path]:
    """PNG and SVG of the learning curves (moving mean, with the 25–75 % band across trials)
    against the baseline; [] without matplotlib. Same report, same bytes."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    rep["settings"]
    with matplotlib.rc_context({"svg.hashsalt": "b3py", "svg.fonttype": "path"}):
        fig, ax = plt.subplots(figsize=(8, 4.2), dpi=120)
        colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        k = 0
        for arm, curves in rep["curves"].items():
            for title, c in curves.items():
                col = colours[k % len(colours)]
                k += 1
                y = np.array([np.nan if v is None else v for v in c["moving_mean"]], dtype=float)
                ax.plot(y, label=f"{title} ({arm})", color=col,
                        linestyle="-" if arm == "learning" else "--")
                band = c.get("band") or {}
                if band.get("p25"):
                    lo = np.array([np.nan if v is None else v for v in band["p25"]], dtype=float)
                    hi = np.array([np.nan if v is None else v for v in band["p75"]], dtype=float)
                    ax.fill_between(np.arange(len(lo)), lo, hi, color=col, alpha=0.15,
                                    linewidth=0)
        ax.set_xlabel("iteration")
        ax.set_ylabel(f"decision accuracy ({WINDOW}-iteration moving mean)")
        ax.set_ylim(0, 1.05)
        ax.set_title(plot_title(rep), fontsize=10)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        paths = save_figure(fig, out, "curves")
        plt.close(fig)
    return paths


def save_figure(fig: Any, out: Path, stem: str) -> list[Path]:
    """``stem.png`` and ``stem.svg``, each through a temp file in the folder, without the dates
    and versions that would make the same figure differ byte for byte."""
    from b3py.base.atomic import atomic_path
    paths = []
    meta = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None}}
    for ext in ("png", "svg"):
        p = out / f"{stem}.{ext}"
        with atomic_path(p) as tmp:
            fig.savefig(tmp, format=ext, metadata=meta[ext])
        paths.append(p)
    return paths


def write(run: dict, out: str | Path, plots: bool = True) -> tuple[dict, list[Path]]:
    """Write every report file into ``out``; return the report document and the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rep = build(run)
    written = []
    write_json(out / "report.json", rep)
    written.append(out / "report.json")
    drawn = plot(rep, out) if plots else []
    written += drawn
    write_text(out / "report.md", markdown(rep, "curves.png" if drawn else None))
    write_text(out / "curves.csv", curves_csv(rep))
    written += [out / "report.md", out / "curves.csv"]
    rep["_plots"] = [str(p) for p in drawn]
    qdir = out / "qtables"
    for r in run["results"]:
        if "qtable" in r:
            q = qdir / f"trial-{r['trial']:03d}.json"
            write_json(q, r["qtable"])
            written.append(q)
    return rep, written
