"""The README's results block and docs/results.md, written from the table files so that they show what the run measured.

The tables are the declared ones (`diffslam.results.tables`: each experiment's, in the catalogue's order), each
under its caption. `results_markdown` gives the README's block: a line saying at which CPU level the benchmark was made
(`summary.cpu_line`: under the CPU pin, what a reader on another CPU gets), then one line per table with its
computed verdict on the table's primary metric (`LEGEND`), or why it is uninformative; at most 30
lines, so the README stays a guide. `results_detail` renders each table whole (ours mean ± std over seeds beside
the paper's value, for the slam and baseline variants, the reference comparison and the full verdict) for
docs/results.md. `update_readme` replaces the text between the two markers `<!-- results:start -->` and
`<!-- results:end -->` of README.md with the block and, given a path, writes the detail there.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import pandas as pd

from diffslam.atomic import atomic_write
from diffslam.errors import DataError
from diffslam.reports.informative import reference_summary, uninformative_reason
from diffslam.reports.paired import BELOW_PRACTICAL, METRIC_LABELS, paired_differences, verdict
from diffslam.reports.summary import cpu_line
from diffslam.results.records import load_records, load_table, records_path
from diffslam.results.tables import declared, primary_metrics

START, END = "<!-- results:start -->", "<!-- results:end -->"


def _num(value: float, spread: float | None = None) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    text = f"{value:.4g}"
    return text if spread is None or math.isnan(spread) else f"{text} ± {spread:.2g}"


def table_markdown(table: pd.DataFrame) -> str:
    """One markdown table: a row per (dataset, run, metric), ours and the paper's for baseline and slam."""
    lines = ["| dataset | run | metric | without SLAM (ours) | paper | with SLAM (ours) | paper | seeds |",
             "|---|---|---|---|---|---|---|---|"]
    keyed = table.set_index(["dataset", "run", "metric", "variant"])
    for dataset, run, metric in dict.fromkeys(zip(table["dataset"], table["run"], table["metric"], strict=True)):
        cells, seeds = [], 0
        for variant in ("baseline", "slam"):
            key = (dataset, run, metric, variant)
            if key in keyed.index:
                row = keyed.loc[key]
                cells += [_num(float(row["mean"]), float(row["std"])), _num(float(row["paper"]))]
                seeds = max(seeds, int(row["n_seeds"]))
            else:
                cells += ["", ""]
        lines.append(f"| {dataset} | {run} | {metric} | " + " | ".join(cells) + f" | {seeds} |")
    return "\n".join(lines)


def _short_reason(reason: str) -> str:
    """An uninformative reason without its listed cells ("uninformative: the baseline does not beat copy_input on
    Chamfer distance (ard16 run 3: ...)" -> its words before the parenthesis)."""
    return reason.split(" (", 1)[0].rstrip(":")


LEGEND = ("Per table, the verdict on its primary metric, per dataset: whether \"the SLAM loss improves it\" holds, "
          "is contradicted\nor is not established (with the measured share of the paper's effect where the interval "
          "excludes zero), Δ = slam - baseline (paired), n pairs.")


def _outcome(row: pd.Series) -> str:
    """A comparison's outcome, short: "holds (45.3 %; Δ -0.12, n=3)" (the share of the paper's effect)."""
    outcome = "below practical size" if row["outcome"] == BELOW_PRACTICAL else str(row["outcome"])
    share = row.get("effect_share", math.nan)
    shown = (f"{100 * share:.3g} %; " if row["outcome"] in ("holds", "contradicted", BELOW_PRACTICAL)
             and share is not None and math.isfinite(share) else "")
    return f"{row['dataset']} {outcome} ({shown}Δ {row['mean_diff']:.3g}, n={int(row['n_pairs'])})"


def table_line(title: str, path: Path, records: pd.DataFrame, trajectories_dir: str | Path) -> str:
    """One line of the README's block (`LEGEND`): the table (its title up to the first comma or parenthesis), then
    its verdict on the primary metric per dataset (`_outcome`), or why it is uninformative."""
    title = title.split(" (", 1)[0].split(",", 1)[0]
    reason = uninformative_reason(load_table(path), records, trajectories_dir)
    if reason is not None:
        return f"- **{title}**: {_short_reason(reason)}; the SLAM loss's effect is not judged."
    differences = paired_differences(records)
    rows = differences[(differences["metric"] == differences["table"].map(primary_metrics()))
                       & differences["lower_is_better"].notna()]
    if rows.empty:
        return f"- **{title}**: untestable: no paired slam/baseline results."
    first = rows.iloc[0]
    label = METRIC_LABELS.get(first["metric"], first["metric"])
    claim = f"SLAM loss {'lowers' if first['lower_is_better'] else 'raises'} {label}"
    return f"- **{title}**: {claim}: " + "; ".join(_outcome(d) for _, d in rows.iterrows()) + "."


def results_markdown(tables_dir: str | Path = "tables", records_dir: str | Path = "metrics/records",
                     trajectories_dir: str | Path = "metrics/trajectories",
                     stats_path: str | Path = "metrics/dataset.json", detail: str = "docs/results.md") -> str:
    """The README's results block: the CPU level of the dataset statistics at `stats_path` (nothing where they or
    their record are missing), one line per table file (missing ones are named) and a link to `detail`."""
    cpu = cpu_line(stats_path)
    lines = ([cpu, ""] if cpu else []) + [LEGEND, ""]
    for spec in declared():
        title, path = spec.title, Path(tables_dir) / f"{spec.stem}.csv"
        if not path.is_file():
            lines.append(f"- **{title}**: not produced (`{path}` is missing).")
            continue
        lines.append(table_line(title, path, load_records(records_path(path, records_dir)), trajectories_dir))
    lines += ["", f"Every table in full, with its reference comparison and its verdict: [{detail}]({detail})."]
    return "\n".join(lines)


def results_detail(tables_dir: str | Path = "tables", records_dir: str | Path = "metrics/records",
                   trajectories_dir: str | Path = "metrics/trajectories",
                   stats_path: str | Path = "metrics/dataset.json") -> str:
    """docs/results.md: every table file found (missing ones are named) in full, with its reference summary and
    its verdict; a verdict is "uninformative" where the baseline does not beat a reference (`informative`)."""
    cpu = cpu_line(stats_path)
    parts = ["# Results of the committed run, table by table",
             "Written by `diffslam readme-results` from `tables/` and `metrics/records/` (do not edit by hand). "
             "Mean ± sample standard deviation over seeds, beside the paper's numbers; the benchmark is a synthetic "
             "stand-in for the paper's datasets, so only the direction of an effect is comparable."]
    parts += [cpu] if cpu else []
    for spec in declared():
        title, path = spec.title, Path(tables_dir) / f"{spec.stem}.csv"
        if not path.is_file():
            parts.append(f"**{title}**: not produced (`{path}` is missing).")
            continue
        table = load_table(path)
        name = str(table["table"].iloc[0])
        records = load_records(records_path(path, records_dir))
        differences = paired_differences(records)
        reason = uninformative_reason(table, records, trajectories_dir)
        summary = reference_summary(table, records, trajectories_dir)
        parts.append(f"## {title}\n\n`{path}`\n\n{table_markdown(table)}\n\n{summary}\n\n"
                     f"*Verdict:* {verdict(differences[differences['table'] == name], name, reason)}")
    return "\n\n".join(parts) + "\n"


def update_readme(readme: str | Path = "README.md", tables_dir: str | Path = "tables",
                  records_dir: str | Path = "metrics/records",
                  trajectories_dir: str | Path = "metrics/trajectories",
                  detail: str | Path | None = None) -> Path:
    """Rewrite README.md's results block (between the markers) from the table files; with `detail`, also write
    every table in full there (docs/results.md, linked from the block by its path relative to the README)."""
    readme = Path(readme)
    text = readme.read_text()
    if START not in text or END not in text:
        raise DataError(f"{readme}: no '{START}' ... '{END}' block to fill")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    link = "docs/results.md"
    if detail is not None:
        detail = Path(detail)
        detail.parent.mkdir(parents=True, exist_ok=True)
        body = results_detail(tables_dir, records_dir, trajectories_dir)
        atomic_write(detail, lambda tmp: tmp.write_text(body))
        link = Path(os.path.relpath(detail.resolve(), readme.resolve().parent)).as_posix()
    block = results_markdown(tables_dir, records_dir, trajectories_dir, detail=link)
    return atomic_write(readme, lambda tmp: tmp.write_text(f"{head}{START}\n{block}\n{END}{tail}"), in_place=True)
