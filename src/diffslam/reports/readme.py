"""The README's Results section, written from the table files so that it always shows what the run measured.

`results_markdown` renders each table (ours mean ± std over seeds beside the paper's value, for the slam and
baseline variants) with its computed verdict, after a line saying at which CPU level the benchmark was made
(`summary.cpu_line`: under the CPU pin, what a reader on another CPU gets); `update_readme` replaces the text
between the two markers `<!-- results:start -->` and `<!-- results:end -->` of README.md with it.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from diffslam.atomic import atomic_write
from diffslam.errors import DataError
from diffslam.reports.informative import reference_summary, uninformative_reason
from diffslam.reports.paired import paired_differences, verdict
from diffslam.reports.summary import cpu_line
from diffslam.results.records import load_records, load_table, records_path

START, END = "<!-- results:start -->", "<!-- results:end -->"
TABLES = {"table1_gndnet": "Table 1: GndNet (MSE m², mIoU, precision, recall)",
          "table2_dslr_chamfer": "Table 2: DSLR, Chamfer distance",
          "tableA1_dslr_chamfer_runs": "Table A1: DSLR, Chamfer distance per run",
          "table3_dslr_slam": "Table 3: KISS-ICP on DSLR's output (ATE m, RPE m / deg)",
          "table4_ae_chamfer": "Table 4: AE_lidar, Chamfer distance",
          "tableA2_ae_chamfer_runs": "Table A2: AE_lidar, Chamfer distance per run"}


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


def results_markdown(tables_dir: str | Path = "tables", records_dir: str | Path = "metrics/records",
                     trajectories_dir: str | Path = "metrics/trajectories",
                     stats_path: str | Path = "metrics/dataset.json") -> str:
    """The Results section's body for every table file found (missing ones are named); a verdict is
    "uninformative" where the baseline does not beat a reference (`informative`). It opens with the CPU level of
    the dataset statistics at `stats_path` (nothing where they or their record are missing)."""
    cpu = cpu_line(stats_path)
    parts = [cpu] if cpu else []
    for stem, title in TABLES.items():
        path = Path(tables_dir) / f"{stem}.csv"
        if not path.is_file():
            parts.append(f"**{title}**: not produced (`{path}` is missing).")
            continue
        table = load_table(path)
        name = str(table["table"].iloc[0])
        records = load_records(records_path(path, records_dir))
        differences = paired_differences(records)
        reason = uninformative_reason(table, records, trajectories_dir)
        summary = reference_summary(table, records, trajectories_dir)
        parts.append(f"**{title}** (`{path}`)\n\n{table_markdown(table)}\n\n{summary}\n\n"
                     f"*Verdict:* {verdict(differences[differences['table'] == name], name, reason)}")
    return "\n\n".join(parts)


def update_readme(readme: str | Path = "README.md", tables_dir: str | Path = "tables",
                  records_dir: str | Path = "metrics/records",
                  trajectories_dir: str | Path = "metrics/trajectories") -> Path:
    """Rewrite README.md's results block (between the markers) from the table files."""
    readme = Path(readme)
    text = readme.read_text()
    if START not in text or END not in text:
        raise DataError(f"{readme}: no '{START}' ... '{END}' block to fill")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    body = results_markdown(tables_dir, records_dir, trajectories_dir)
    return atomic_write(readme, lambda tmp: tmp.write_text(f"{head}{START}\n{body}\n{END}{tail}"))
