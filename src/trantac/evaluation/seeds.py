"""One figure over several training seeds (`trantac eval seeds`): the runs of policies that
differ only in their training seed, evaluated on the same grid, summarised as the mean
with its spread, not the best seed.

A run is the `<run>.json` that `trantac eval exp1` or `trantac eval exp2` writes. The runs
must share the experiment, the grid (task or objects, rollouts, seed base, duration) and
the loop's call rate; each must come from its own policy. Per run the headline is the
success rate (Experiment 1) or the unseen objects' average (Experiment 2, with the
trained object and each object beside it); over the runs: mean, sample standard
deviation, worst and best, and for Experiment 1 the pooled successes with their Wilson
interval.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from trantac.evaluation.stats import wilson_interval

# the grid a run was measured on: what must agree between runs to average them
GRID_KEYS = {"exp1": ("task", "rollouts", "seed_base", "max_duration_s", "clearance", "aids", "imu_zeroed",
                      "ft_noise_scale"),
             "exp2": ("objects", "deltas_mm", "directions", "rollouts_per_cell", "seed_base", "max_duration_s")}


def load_run(path: str | Path) -> dict:
    """A run's JSON: a file, or a directory holding exactly one run (its *_all.json aside)."""
    p = Path(path)
    if p.is_dir():
        found = [f for f in sorted(p.glob("*.json")) if not f.name.endswith("_all.json")]
        if len(found) != 1:
            names = ", ".join(f.name for f in found) or "none"
            raise ValueError(f"{p}: expected one run JSON, found {names}; name the file")
        p = found[0]
    if not p.is_file():
        raise ValueError(f"{p}: no such run file")
    try:
        data = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p}: not JSON ({exc})") from None
    if not (isinstance(data, dict) and {"summary", "meta"} <= set(data) and "config" in data["meta"]):
        raise ValueError(f"{p}: not a run of `trantac eval exp1` or `eval exp2` (no summary, meta and config)")
    data["_file"] = str(p)
    return data


def experiment_of(run: dict) -> str:
    return "exp1" if "task" in run["meta"]["config"] else "exp2"


def _grid(run: dict) -> dict:
    cfg = run["meta"]["config"]
    grid = {k: cfg.get(k) for k in GRID_KEYS[experiment_of(run)]}
    grid["policy_hz"] = cfg.get("loop", {}).get("policy_hz", 12.0)
    return grid


def _spread(values: list[float]) -> dict:
    """Mean, sample standard deviation, worst and best of two or more values."""
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return {"mean": mean, "sd": sd, "min": min(values), "max": max(values), "n": n}


def combine_seeds(runs: list[dict]) -> dict:
    """{experiment, grid, runs: [{file, policy, figures}], spread: {figure: {mean, sd, min,
    max, n}}, pooled (Experiment 1)}; ValueError when the runs cannot be averaged."""
    if len(runs) < 2:
        raise ValueError("give the runs of at least two training seeds")
    kinds = {experiment_of(r) for r in runs}
    if len(kinds) > 1:
        raise ValueError("the runs mix Experiment 1 and Experiment 2")
    kind = kinds.pop()
    grids = [_grid(r) for r in runs]
    for r, g in zip(runs[1:], grids[1:]):
        diff = sorted(k for k in g if g[k] != grids[0][k])
        if diff:
            raise ValueError(f"{r['_file']} was measured on another grid than {runs[0]['_file']} "
                             f"({', '.join(diff)}): compare seeds on one grid")
    paths = [r["meta"].get("policy", {}).get("path") for r in runs]
    twice = sorted({p for p in paths if p is not None and paths.count(p) > 1})
    if twice:
        raise ValueError(f"the same policy twice ({', '.join(twice)}): one run per training seed")
    rows = []
    for r in runs:
        s = r["summary"]
        if kind == "exp1":
            figures = {"success": s["success_rate"]}
        else:
            figures = {"unseen": s["unseen_average"], "trained": s["trained_average"],
                       **{obj: cell["average"] for obj, cell in s["table"].items()}}
        figures["max_contact_force_n"] = s["max_contact_force_n"]
        rows.append({"file": r["_file"], "policy": r["meta"].get("policy", {}).get("path"), "figures": figures,
                     **({"successes": s["successes"], "n": s["n_rollouts"]} if kind == "exp1" else {})})
    names = [k for k in rows[0]["figures"] if all(k in row["figures"] for row in rows)]
    spread = {k: _spread([row["figures"][k] for row in rows]) for k in names if k != "max_contact_force_n"}
    spread["max_contact_force_n"] = {"max": max(row["figures"]["max_contact_force_n"] for row in rows)}
    out = {"experiment": kind, "grid": grids[0], "runs": rows, "spread": spread}
    if kind == "exp1":
        k, n = sum(row["successes"] for row in rows), sum(row["n"] for row in rows)
        lo, hi = wilson_interval(k, n)
        out["pooled"] = {"successes": k, "n": n, "rate": 100.0 * k / n, "wilson95": (100.0 * lo, 100.0 * hi)}
    return out


def _w(column: str) -> int:
    return max(9, len(column) + 2)


def format_seeds(res: dict) -> str:
    """The per-run rows and the spread, as text."""
    head = ("success",) if res["experiment"] == "exp1" else ("unseen", "trained")
    objects = [k for k in res["spread"] if k not in head and k != "max_contact_force_n"]
    cols = [*head, *objects]
    g = res["grid"]
    where = (f"{g['task']}, {g['rollouts']} rollouts" if res["experiment"] == "exp1"
             else f"{len(g['objects'])} objects x {g['rollouts_per_cell']} per cell")
    lines = [f"{len(res['runs'])} training seeds, {where}, seed base {g['seed_base']}, {g['policy_hz']:g} Hz calls",
             f"{'policy':<32}" + "".join(f"{c:>{_w(c)}}" for c in cols) + f"{'force':>8}"]
    for row in res["runs"]:
        f = row["figures"]
        lines.append(f"{str(row['policy'])[-32:]:<32}" + "".join(f"{f[c]:>{_w(c) - 1}.1f}%" for c in cols)
                     + f"{f['max_contact_force_n']:>6.2f} N")
    for stat in ("mean", "sd", "min", "max"):
        lines.append(f"{stat:<32}" + "".join(f"{res['spread'][c][stat]:>{_w(c) - 1}.1f}%" for c in cols))
    if "pooled" in res:
        p = res["pooled"]
        lines.append(f"pooled: {p['successes']}/{p['n']} = {p['rate']:.1f} % "
                     f"(95 % Wilson {p['wilson95'][0]:.1f}-{p['wilson95'][1]:.1f} %)")
    lines.append(f"largest contact force over every run: {res['spread']['max_contact_force_n']['max']:.2f} N")
    return "\n".join(lines)


def plot_seeds(res: dict, path: str | Path) -> None:
    """Each figure's mean as a bar with every seed's value as a dot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = [k for k in res["spread"] if k != "max_contact_force_n"]
    fig, ax = plt.subplots(figsize=(max(4.0, 0.9 * len(cols) + 1.5), 3.2))
    x = range(len(cols))
    ax.bar(x, [res["spread"][c]["mean"] for c in cols], color="0.8", label="mean over seeds")
    for i, c in enumerate(cols):
        ys = [row["figures"][c] for row in res["runs"]]
        ax.plot([i] * len(ys), ys, "o", color="C0", ms=4, label="a training seed" if i == 0 else None)
    ax.set_xticks(list(x), cols, rotation=30, ha="right")
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 105)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


__all__ = ["combine_seeds", "format_seeds", "load_run", "plot_seeds"]
