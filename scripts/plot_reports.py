#!/usr/bin/env python3
"""Draws the evaluation's figures from the CSV tables `evaluate` writes.

    /usr/bin/python3 scripts/plot_reports.py reports/

Reads replay.csv, t_hit_sweep.csv, capacity_sweep.csv, table1_by_task.csv
and table1.csv in that folder and writes replay, t_hit_sweep,
capacity_sweep, table1_by_task and table1 there, each as .png and .svg (the SVG
keeps its text as text). A column "X" with a spread has its standard
deviation over the noise seeds in "X std"; those are drawn as error bars.
The success rate of Table 1's first row (base NFE 10, no cache) is drawn
as a dashed reference line on the sweeps; the source paper's own figures
(pi0.5 on VLABench, another task suite and model: its shape, not its
level, is what this fleet reproduces) are drawn where the paper has them:
per Table 1 method, and as bands for output and input keys on the T_hit
sweep. Needs Debian's python3-matplotlib (scripts/install_deps.sh).
"""
import argparse
import csv
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend)

plt.rcParams.update({
    "svg.fonttype": "none",        # text stays <text>, searchable
    "svg.hashsalt": "actioncache",  # the same CSV files give the same SVG
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
})

SR, HIT = "SR %", "hit rate %"
REFERENCE_STYLE = dict(color="0.35", linestyle="--", linewidth=1.2)

# The ActionCache paper's figures for pi0.5 on VLABench (docs/DESIGN.md):
# SR % by Table 1 method (NFE 1 after a hit is N_hit = 1, NFE 0 is
# N_hit = 0), and the SR range of keys from VLM output and input
# embeddings.
PAPER = "paper: pi0.5 on VLABench"
PAPER_SR = {"Base NFE=10": 38.8, "Base NFE=1": 6.8,
            "ActionCache N_hit=1": 41.0, "ActionCache N_hit=0": 40.9}
PAPER_KEY_SR = {"encoder outputs": (34.7, 39.7), "encoder inputs": (7.3, 19.7)}
PAPER_STYLE = dict(color="C3", linestyle="--", linewidth=1.6)


def read_csv(folder, name):
    path = os.path.join(folder, name + ".csv")
    if not os.path.exists(path):
        sys.exit(f"plot_reports: {path} is missing (run evaluate first)")
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def number(cell):
    """The cell as a float; None for '-' or an empty cell."""
    try:
        return float(cell)
    except (TypeError, ValueError):
        return None


def mean_std(row, column):
    return number(row[column]), number(row.get(column + " std")) or 0.0


def grouped(rows, column):
    """Rows by the value of `column`, in order of first appearance."""
    groups = {}
    for row in rows:
        groups.setdefault(row[column], []).append(row)
    return groups


def slug(text):
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def tag_error_bars(container, name):
    """Names the error bars' SVG group errorbars-<name>."""
    for bars in container.lines[2]:
        bars.set_gid("errorbars-" + slug(name))


def errorbar(ax, xs, rows, column, label, **style):
    """The rows' mean of `column` against xs, with std error bars."""
    pairs = [mean_std(r, column) for r in rows]
    tag_error_bars(ax.errorbar(xs, [m for m, _ in pairs],
                               yerr=[s for _, s in pairs], label=label,
                               capsize=3, markersize=5, **style), label)


def reference_line(ax, table1):
    """Table 1's first row (the base policy): its SR as a dashed line."""
    if not table1:
        return
    base = table1[0]
    mean, std = mean_std(base, SR)
    if mean is None:
        return
    ax.axhline(mean, label=f"SR, {base['Method']} (no cache)",
               gid="reference-sr", **REFERENCE_STYLE)
    if std:
        ax.axhspan(mean - std, mean + std, color="0.35", alpha=0.1, lw=0)


def percent_axes(ax, title, xlabel, ylabel):
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_ylim(0, 105)


def save(fig, ax, folder, name, legend_title=None):
    ax.legend(title=legend_title, loc="upper left", bbox_to_anchor=(1.02, 1),
              borderaxespad=0, fontsize=9)
    written = []
    for ext in ("png", "svg"):
        path = os.path.join(folder, f"{name}.{ext}")
        fig.savefig(path, dpi=150, bbox_inches="tight",
                    metadata={"Date": None} if ext == "svg" else None)
        written.append(path)
    plt.close(fig)
    print("plot_reports: wrote " + ", ".join(written))


def plot_replay(folder, tables):
    rows = tables["replay"]
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for policy, group in grouped(rows, "policy").items():
        offline = policy.startswith("Belady")  # a reference, not a policy
        ax.plot([number(r["T_hit"]) for r in group],
                [number(r[HIT]) for r in group], marker="o", label=policy,
                linestyle="--" if offline else "-")
    capacity = rows[0]["C"] if rows else "?"
    percent_axes(ax, f"Hit rate vs T_hit per replacement policy at C = "
                 f"{capacity} (offline trace replay)",
                 "T_hit (cosine similarity threshold)", "hit rate (%)")
    save(fig, ax, folder, "replay", "policy")


def sr_and_hit(ax, xs, rows, name, color):
    errorbar(ax, xs, rows, SR, f"SR, {name}", color=color, marker="o")
    errorbar(ax, xs, rows, HIT, f"hit rate, {name}", color=color, marker="s",
             linestyle=":", markerfacecolor="white")


def plot_sweep(folder, tables, name, curves, title, xlabel, log_x=False,
               extra=None):
    """SR and hit rate of each (label, xs, rows) curve, with the reference
    (and whatever `extra` draws on the axes)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for i, (label, xs, rows) in enumerate(curves):
        sr_and_hit(ax, xs, rows, label, f"C{i}")
    reference_line(ax, tables["table1"])
    if extra:
        extra(ax)
    if log_x:
        ax.set_xscale("log")
        ax.set_xticks(xs, [f"{x:g}" for x in xs])
        ax.minorticks_off()
    percent_axes(ax, title, xlabel,
                 "SR and hit rate (%, mean ± std over noise seeds)")
    save(fig, ax, folder, name)


def setting(rows, *columns):
    return ", ".join(f"{c} = {rows[0][c]}" for c in columns) if rows else ""


def paper_key_bands(ax, keys):
    """The paper's SR range for each kind of key on the sweep, as a band."""
    for i, kind in enumerate(keys):
        if kind not in PAPER_KEY_SR:
            continue
        lo, hi = PAPER_KEY_SR[kind]
        ax.axhspan(lo, hi, color=f"C{i}", alpha=0.12, lw=0, hatch="//",
                   label=f"SR, {PAPER}, keys from VLM "
                         f"{kind.split()[-1]} ({lo:g}-{hi:g})",
                   gid="paper-" + slug(kind))


def plot_t_hit_sweep(folder, tables):
    rows = tables["t_hit_sweep"]
    by_keys = grouped(rows, "keys")
    curves = [(f"keys from {keys}", [number(r["T_hit"]) for r in group], group)
              for keys, group in by_keys.items()]
    plot_sweep(folder, tables, "t_hit_sweep", curves,
               f"SR and hit rate vs T_hit ({setting(rows, 'N_hit', 'C')})",
               "T_hit (cosine similarity threshold)",
               extra=lambda ax: paper_key_bands(ax, list(by_keys)))


def plot_capacity_sweep(folder, tables):
    rows = tables["capacity_sweep"]
    curves = [("keys from encoder outputs", [number(r["C"]) for r in rows], rows)]
    plot_sweep(folder, tables, "capacity_sweep", curves,
               "SR and hit rate vs cache size "
               f"({setting(rows, 'T_hit', 'N_hit')})",
               "cache capacity C (entries, log scale)", log_x=True)


def tick_label(method):
    """A Table 1 method on short lines: "ActionCache\nN_hit=1,\nnear cache"."""
    return method.replace("ActionCache ", "ActionCache\n").replace(", ", ",\n")


def plot_table1_by_task(folder, tables):
    by_method = grouped(tables["table1_by_task"], "Method")
    methods = list(by_method)
    tasks = list(grouped(tables["table1_by_task"], "task"))
    fig, ax = plt.subplots(figsize=(max(7, 1.4 * len(methods) + 1), 4.8))
    width = 0.8 / max(1, len(tasks))
    for i, task in enumerate(tasks):
        rows = [next(r for r in by_method[m] if r["task"] == task)
                for m in methods]
        pairs = [mean_std(r, SR) for r in rows]
        xs = [j + (i - (len(tasks) - 1) / 2) * width for j in range(len(methods))]
        bars = ax.bar(xs, [m for m, _ in pairs], width, label=task,
                      yerr=[s for _, s in pairs], capsize=2)
        tag_error_bars(bars.errorbar, task)
    ax.set_xticks(range(len(methods)), [tick_label(m) for m in methods])
    ax.grid(axis="x", visible=False)
    percent_axes(ax, "Success rate per task (Table 1 rows)", "method",
                 "SR (%, mean ± std over noise seeds)")
    save(fig, ax, folder, "table1_by_task", "task")


def paper_sr(method):
    """The paper's SR for a Table 1 method (near-cache rows as their N_hit)."""
    return PAPER_SR.get(method.split(",")[0])


def plot_table1(folder, tables):
    rows = tables["table1"]
    methods = [r["Method"] for r in rows]
    pairs = [mean_std(r, SR) for r in rows]
    fig, ax = plt.subplots(figsize=(max(7, 1.2 * len(methods) + 1), 4.8))
    bars = ax.bar(range(len(methods)), [m for m, _ in pairs], 0.6,
                  yerr=[s for _, s in pairs], capsize=3, color="C0",
                  label="SR, this fleet (mean ± std over noise seeds)")
    tag_error_bars(bars.errorbar, "sr")
    marked = [(i, paper_sr(m)) for i, m in enumerate(methods)
              if paper_sr(m) is not None]
    if marked:
        ax.hlines([y for _, y in marked], [i - 0.4 for i, _ in marked],
                  [i + 0.4 for i, _ in marked], label=f"SR, {PAPER}",
                  gid="paper-sr", **PAPER_STYLE)
    ax.set_xticks(range(len(methods)), [tick_label(m) for m in methods])
    ax.grid(axis="x", visible=False)
    percent_axes(ax, "Success rate per method (Table 1), with the paper's",
                 "method", "SR (%)")
    save(fig, ax, folder, "table1")


FIGURES = [plot_replay, plot_t_hit_sweep, plot_capacity_sweep,
           plot_table1_by_task, plot_table1]
TABLES = ["replay", "t_hit_sweep", "capacity_sweep", "table1_by_task", "table1"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", help="the folder evaluate wrote (--out_dir)")
    folder = parser.parse_args().reports
    tables = {name: read_csv(folder, name) for name in TABLES}
    for figure in FIGURES:
        figure(folder, tables)


if __name__ == "__main__":
    main()
