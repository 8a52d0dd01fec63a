"""Experiment 1 results: success with 95 % Wilson intervals, time to insert, the largest
forces, where failures end; CSV, JSON, Table II beside the paper's, and a plot."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from trantac.evaluation.exp1_protocol import TASKS
from trantac.evaluation.exp1_rollout import OUTCOMES, Exp1RolloutResult
from trantac.evaluation.paper import TABLE_II, TABLE_II_ROWS, TASK_NAMES, table_ii
from trantac.evaluation.report import write_csv, write_json
from trantac.evaluation.stats import wilson_interval


def summarise_exp1(results: Sequence[Exp1RolloutResult], force_limit_n: float = 5.0) -> dict:
    """One task's rollouts -> success (%), its 95 % Wilson interval (%), the mean time to
    insert, the largest contact and wrist forces at any control tick, how many rollouts
    went over 1.1 x the force limit, and the outcome counts and the failures' shares."""
    if not results:
        raise ValueError("no results to summarise")
    n, ok = len(results), int(sum(r.success for r in results))
    lo, hi = wilson_interval(ok, n)
    outcomes = Counter(r.outcome for r in results)
    failures = n - ok
    limit = 1.1 * force_limit_n
    times = [r.time_s for r in results if r.success]
    return {
        "tasks": sorted({r.task for r in results}, key=TASKS.index),
        "n_rollouts": n, "successes": ok, "success_rate": 100.0 * ok / n,
        "wilson95": [100.0 * lo, 100.0 * hi],
        "mean_time_to_insert_s": float(np.mean(times)) if times else None,
        "max_contact_force_n": float(max(r.max_contact_force_n for r in results)),
        "max_wrist_force_n": float(max(r.max_wrist_force_n for r in results)),
        "max_torsion_nm": float(max(r.max_torsion_nm for r in results)),
        "rollouts_over_limit": {"threshold_n": limit,
                                "contact": int(sum(r.max_contact_force_n > limit for r in results)),
                                "wrist": int(sum(r.max_wrist_force_n > limit for r in results))},
        "outcomes": {k: int(outcomes.get(k, 0)) for k in OUTCOMES},
        "failure_share": {k: (outcomes.get(k, 0) / failures if failures else None) for k in OUTCOMES[1:]},
        "inference_mean_s": float(np.mean([r.inference_mean_s for r in results])),
    }


def save_exp1_run(results: Sequence[Exp1RolloutResult], out_dir: str | Path, name: str, meta: dict) -> dict:
    """Write <name>.csv and <name>.json (meta + summary + rows) under out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarise_exp1(results)
    write_csv(results, out / f"{name}.csv")
    write_json({"meta": meta, "summary": summary, "rollouts": [r.row() for r in results]}, out / f"{name}.json")
    return summary


def format_run(name: str, variant: str, task: str, summary: dict, wall_s: float | None = None) -> str:
    """One run's lines: success with its interval beside the paper's, times, forces, failures."""
    ref = table_ii(variant, task)
    lo, hi = summary["wilson95"]
    t = summary["mean_time_to_insert_s"]
    over = summary["rollouts_over_limit"]
    fails = ", ".join(f"{k} {v}" for k, v in summary["outcomes"].items() if k != "success" and v) or "none"
    head = f"Experiment 1: {TASK_NAMES.get(task, task)} ({task}), {name} [{variant}], {summary['n_rollouts']} rollouts"
    return "\n".join([
        head + (f", {wall_s:.0f} s" if wall_s is not None else ""),
        f"  success {summary['successes']}/{summary['n_rollouts']} = {summary['success_rate']:.1f}% "
        f"(95% Wilson {lo:.1f}-{hi:.1f}%)" + (f"   paper {ref:.0f}%" if ref is not None else ""),
        f"  time to insert {'-' if t is None else f'{t:.1f} s'} (mean of successes); "
        f"inference {1e3 * summary['inference_mean_s']:.1f} ms per call",
        f"  largest contact force {summary['max_contact_force_n']:.2f} N, wrist {summary['max_wrist_force_n']:.2f} N, "
        f"torsion {summary.get('max_torsion_nm', 0.0):.3f} N m; "
        f"rollouts over {over['threshold_n']:.1f} N: {over['contact']} (contact), {over['wrist']} (wrist)",
        f"  failures end: {fails}",
    ])


ROW_ORDER = ("vision", "vision_force", "trantac")  # Table II's


def _rows(cells: dict[tuple[str, str], dict]) -> list[str]:
    """The rows of cells in Table II's order, each variant's controls after it."""
    def rank(row: str) -> tuple:
        variant = row.split("/")[0]
        return ROW_ORDER.index(variant) if variant in ROW_ORDER else len(ROW_ORDER), "/" in row, row

    return sorted(dict.fromkeys(r for r, _ in cells), key=rank)


def _beside_paper(row: str) -> bool:
    """Whether a row is one of the paper's: a variant as it is, or with the gripper latch
    alone (a runtime rule that reads no sensor, so any row of the paper may have it)."""
    return "/" not in row or row.split("/", 1)[1] == "gripper latch"


def format_table_ii(cells: dict[tuple[str, str], dict]) -> str:
    """Table II's layout from {(row, task): summary}; rows are variant names (possibly with a
    suffix, e.g. "trantac/imu_zeroed"); each cell reads `ours [lo-hi] (paper)`."""
    rows = _rows(cells)
    tasks = [t for t in TASKS if any(k[1] == t for k in cells)]
    head = ["policy"] + [TASK_NAMES[t] for t in tasks] + ["average"]
    lines = []
    for row in rows:
        variant = row.split("/")[0]
        label = TABLE_II_ROWS.get(variant, variant) + (f" ({row.split('/', 1)[1]})" if "/" in row else "")
        out, rates = [label], []
        for t in tasks:
            s = cells.get((row, t))
            if s is None:
                out.append("-")
                continue
            rates.append(s["success_rate"])
            ref = table_ii(variant, t) if _beside_paper(row) else None
            lo, hi = s["wilson95"]
            out.append(f"{s['success_rate']:.0f}% [{lo:.0f}-{hi:.0f}]" + (f" ({ref:.0f})" if ref is not None else ""))
        paper = TABLE_II.get(variant) if _beside_paper(row) else None
        avg = f"{np.mean(rates):.0f}%" if rates else "-"
        if paper and rates:
            avg += f" ({np.mean([table_ii(variant, t) for t in tasks]):.0f})"
        lines.append(out + [avg])
    widths = [max(len(str(c[i])) for c in [head] + lines) for i in range(len(head))]
    fmt = lambda cs: "  ".join(str(c).ljust(w) for c, w in zip(cs, widths))  # noqa: E731
    rule = "-" * (sum(widths) + 2 * len(widths))
    title = "Experiment 1 (Table II)   [ours [95% Wilson] (paper)]"
    return "\n".join([title, fmt(head), rule] + [fmt(c) for c in lines])


def plot_exp1(cells: dict[tuple[str, str], dict], path: str | Path, title: str = "Experiment 1") -> None:
    """Grouped bars per task: each row's success with its 95 % interval, and the paper's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = _rows(cells)
    tasks = [t for t in TASKS if any(k[1] == t for k in cells)]
    series = [(r, [cells.get((r, t)) for t in tasks]) for r in rows]
    beside = dict.fromkeys(r.split("/")[0] for r in rows if _beside_paper(r) and r.split("/")[0] in TABLE_II)
    paper = [(f"paper: {TABLE_II_ROWS[v]}", [table_ii(v, t) for t in tasks]) for v in beside]
    x = np.arange(len(tasks))
    width = 0.8 / (len(series) + len(paper))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.8 * len(tasks) + 2), 3.8))
    for i, (label, vals) in enumerate(series):
        pos = x + (i - (len(series) + len(paper) - 1) / 2) * width
        v = np.array([np.nan if s is None else s["success_rate"] for s in vals])
        err = np.array([[0, 0] if s is None else [s["success_rate"] - s["wilson95"][0],
                                                  s["wilson95"][1] - s["success_rate"]] for s in vals]).T
        ax.bar(pos, v, width, yerr=err, capsize=2, label=label)
    for j, (label, vals) in enumerate(paper):
        pos = x + (len(series) + j - (len(series) + len(paper) - 1) / 2) * width
        ax.bar(pos, [np.nan if v is None else v for v in vals], width, label=label, hatch="//", alpha=0.5)
    ax.set_xticks(x, [TASK_NAMES[t] for t in tasks])
    ax.set_ylabel("success (%), 95% Wilson interval")
    ax.set_ylim(0, 105)
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
