"""The one-screen summary that opens each report: a table of claim / ours / paper / verdict, coloured by outcome.

Each row is one paired slam - baseline comparison of `paired.paired_differences` (a table, dataset and
metric): the claim is the paper's ("the SLAM loss lowers the MSE on semantickitti"), ours and the paper's
are the slam and baseline means with their difference, and the verdict is the comparison's outcome, the
same outcome `paired.verdict` words at length below the summary.
"""

from __future__ import annotations

import html
import math
from collections.abc import Iterable
from pathlib import Path

import pandas as pd

from diffslam.reports.headline import PRIMARY_METRIC
from diffslam.reports.load import load_records
from diffslam.reports.paired import METRIC_LABELS, paired_differences, verdict
from diffslam.reports.paper import paper_value

SUMMARY_COLUMNS = ["table", "claim", "ours", "paper", "verdict"]
OUTCOME_COLOURS = {"holds": "#c8e6c9", "contradicted": "#ffcdd2", "not established": "#fff3c4",
                   "untestable": "#e0e0e0"}


def _fmt(value: float) -> str:
    return "–" if value is None or math.isnan(value) else f"{value:.3g}"


def _paper_means(table: str, dataset: str, metric: str, runs: list[str]) -> tuple[float, float]:
    """The paper's slam and baseline means over those of `runs` it reports both for (NaN where none)."""
    pairs = [(paper_value(table, dataset, r, metric, "slam"), paper_value(table, dataset, r, metric, "baseline"))
             for r in runs]
    pairs = [p for p in pairs if None not in p]
    if not pairs:
        return math.nan, math.nan
    return sum(s for s, _ in pairs) / len(pairs), sum(b for _, b in pairs) / len(pairs)


def summary_rows(records: pd.DataFrame, primary_only: bool = False) -> pd.DataFrame:
    """One row per paired comparison with a better direction: table, claim, ours, paper, verdict (the outcome).

    `primary_only` keeps each table's primary metric (`headline.PRIMARY_METRIC`): the overview's summary of
    every table then still fits one screen.
    """
    differences = paired_differences(records)
    differences = differences[differences["lower_is_better"].notna()]
    if primary_only:
        differences = differences[differences["metric"] == differences["table"].map(PRIMARY_METRIC)]
    rows = []
    for _, d in differences.iterrows():
        runs = d["runs"].split(",")
        mine = records[(records["table"] == d["table"]) & (records["dataset"] == d["dataset"])
                       & (records["metric"] == d["metric"]) & records["run"].isin(runs)]
        means = mine.groupby("variant")["value"].mean()
        slam, base = float(means.get("slam", math.nan)), float(means.get("baseline", math.nan))
        paper_slam, paper_base = _paper_means(d["table"], d["dataset"], d["metric"], runs)
        label = METRIC_LABELS.get(d["metric"], d["metric"])
        direction = "lowers" if d["lower_is_better"] else "raises"
        ci = "" if math.isnan(d["ci_low"]) else f" [{_fmt(d['ci_low'])}, {_fmt(d['ci_high'])}]"
        rows.append({
            "table": d["table"],
            "claim": f"SLAM loss {direction} {label} ({d['dataset']})",
            "ours": f"{_fmt(slam)} vs {_fmt(base)}, Δ {_fmt(d['mean_diff'])}{ci}, n={int(d['n_pairs'])}",
            "paper": ("–" if math.isnan(paper_slam)
                      else f"{_fmt(paper_slam)} vs {_fmt(paper_base)}, Δ {_fmt(paper_slam - paper_base)}"),
            "verdict": d["outcome"]})
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def summary_html(rows: pd.DataFrame) -> str:
    """`summary_rows` as an HTML table, each row's background the colour of its verdict."""
    head = "".join(f"<th style='text-align:left;padding:4px 8px'>{c}</th>" for c in SUMMARY_COLUMNS)
    body = []
    for _, row in rows.iterrows():
        colour = OUTCOME_COLOURS.get(row["verdict"], "#ffffff")
        cells = "".join(f"<td style='text-align:left;padding:4px 8px'>{html.escape(str(row[c]))}</td>"
                        for c in SUMMARY_COLUMNS)
        body.append(f"<tr style='background:{colour}'>{cells}</tr>")
    note = ("ours and paper: slam vs baseline, Δ = slam - baseline [its 95% CI over the n paired seeds and runs]; "
            "green: the claim holds, red: contradicted, yellow: not established, grey: untestable")
    return (f"<table style='border-collapse:collapse;font-size:14px'><thead><tr>{head}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table><p style='font-size:12px;color:#555'>{note}</p>")


def report_summary(records_paths: Iterable[str | Path], primary_only: bool = False) -> tuple[str, list[str]]:
    """The summary of the records files `records_paths` (concatenated): its HTML table (`summary_rows`), and
    the long verdicts (`paired.verdict`, one per table present) to print below it."""
    records = pd.concat([load_records(p) for p in records_paths], ignore_index=True)
    differences = paired_differences(records)
    tables = list(dict.fromkeys(records["table"]))
    return summary_html(summary_rows(records, primary_only)), [verdict(differences, t) for t in tables]


def show_summary(*records_paths: str | Path, primary_only: bool = False) -> None:
    """Display `report_summary` in a notebook: the coloured table, then the long verdicts, folded."""
    from IPython.display import HTML, display

    table, verdicts = report_summary(records_paths, primary_only)
    long = "".join(f"<p style='font-size:12px'>{html.escape(v)}</p>" for v in verdicts)
    display(HTML(f"<h3>Summary</h3>{table}<details><summary>Verdicts in full</summary>{long}</details>"))
