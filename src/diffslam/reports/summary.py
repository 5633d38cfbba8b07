"""The one-screen summary that opens each report: a table of claim / ours / paper / verdict, coloured by outcome.

Each row is one paired slam - baseline comparison of `paired.paired_differences` (a table, dataset and
metric): the claim is the paper's ("the SLAM loss lowers the MSE on semantickitti"), ours and the paper's
are the slam and baseline means with their difference, and the verdict is the first words of the full verdict
below the summary (`paired.verdict`), from the same computation: "uninformative" for every row of a table whose
baseline does not beat a reference on its primary metric (`informative.uninformative_reason`), else the
comparison's `paired.short_verdict` (holds / contradicted / not established, with the measured share of the
paper's effect where the interval excludes zero). A line under the table says at which CPU level the benchmark
was made (the CPU pin, read from the dataset statistics).
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Iterable
from pathlib import Path

import pandas as pd

from diffslam.reports.informative import uninformative_reason
from diffslam.reports.paired import (
    BELOW_PRACTICAL,
    METRIC_LABELS,
    PRACTICAL_FRACTION,
    paired_differences,
    short_verdict,
    verdict,
)
from diffslam.results.records import aggregate_seeds, load_records
from diffslam.results.tables import paper_value, primary_metrics

SUMMARY_COLUMNS = ["table", "claim", "ours", "paper", "verdict"]
OUTCOME_COLOURS = {"holds": "#c8e6c9", "contradicted": "#ffcdd2", "not established": "#fff3c4",
                   BELOW_PRACTICAL: "#fff3c4", "uninformative": "#e0e0e0", "untestable": "#e0e0e0"}
LEGEND = ("green: the claim holds; red: contradicted; yellow: not established (the interval contains zero, or the "
          f"difference is below {PRACTICAL_FRACTION:.0%} of the paper's relative effect at our scale); grey: "
          "uninformative (the baseline does not beat a reference on the table's primary metric) or untestable")


def outcome_of(summary_verdict: str) -> str:
    """The outcome a summary verdict starts with ("holds: 45 % of the paper's effect" -> "holds")."""
    return max((o for o in OUTCOME_COLOURS if summary_verdict.startswith(o)), key=len, default=summary_verdict)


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


def judgements(records: pd.DataFrame, trajectories_dir: str | Path | None = None) -> dict[str, str | None]:
    """{table: why its comparison is uninformative, or None} for every table of `records`, from the long form
    the records aggregate to (`tables.aggregate_seeds`), the same rule the full verdicts use."""
    out = {}
    for name, rows in records.groupby("table", sort=False):
        out[str(name)] = uninformative_reason(aggregate_seeds(rows), rows, trajectories_dir)
    return out


def summary_rows(records: pd.DataFrame, primary_only: bool = False,
                 trajectories_dir: str | Path | None = None) -> pd.DataFrame:
    """One row per paired comparison with a better direction: table, claim, ours, paper, verdict (the full
    verdict's first words: "uninformative" for a table that is, else `paired.short_verdict`).

    `primary_only` keeps each table's primary metric (its declaration's, `results.tables`): the overview's summary of
    every table then still fits one screen. `trajectories_dir`: Table 3's navigation trajectories (its rule).
    """
    differences = paired_differences(records)
    differences = differences[differences["lower_is_better"].notna()]
    if primary_only:
        differences = differences[differences["metric"] == differences["table"].map(primary_metrics())]
    reasons = judgements(records, trajectories_dir)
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
            "verdict": "uninformative" if reasons.get(d["table"]) else short_verdict(d)})
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def cpu_line(stats_path: str | Path | None) -> str:
    """At which CPU level the benchmark was made, from the dataset statistics' `runtime_figures` (the CPU pin);
    empty where the file or its record is missing."""
    path = Path(stats_path) if stats_path else None
    if path is None or not path.is_file():
        return ""
    try:
        stats = json.loads(path.read_text())
        figures = next(s["summary"] for s in stats.values() if "cpu_isa" in s.get("summary", {}))
    except (ValueError, StopIteration, AttributeError, TypeError):
        return ""
    level = figures["cpu_isa"]
    detail = f"numpy {figures.get('numpy_simd')}, OpenBLAS {figures.get('openblas_core')}"
    if level == "native":
        return (f"Made without the CPU pin (runtime.cpu_isa: native; {detail}): the bits, and the models trained "
                "on them, depend on the CPU they were made on.")
    return (f"Made under the CPU pin at {level} ({detail}, {figures.get('threads')} thread(s)): an x86-64 CPU "
            f"with {level} makes the same bits (docs/reproducibility.md says what remains CPU-dependent).")


def summary_html(rows: pd.DataFrame, cpu: str = "") -> str:
    """`summary_rows` as an HTML table, each row's background the colour of its verdict; the legend and `cpu`
    (`cpu_line`) under it."""
    head = "".join(f"<th style='text-align:left;padding:4px 8px'>{c}</th>" for c in SUMMARY_COLUMNS)
    body = []
    for _, row in rows.iterrows():
        colour = OUTCOME_COLOURS.get(outcome_of(row["verdict"]), "#ffffff")
        cells = "".join(f"<td style='text-align:left;padding:4px 8px'>{html.escape(str(row[c]))}</td>"
                        for c in SUMMARY_COLUMNS)
        body.append(f"<tr style='background:{colour}'>{cells}</tr>")
    note = ("ours and paper: slam vs baseline, Δ = slam - baseline [its 95% CI over the n paired seeds and runs]; "
            + LEGEND + (f". {cpu}" if cpu else ""))
    return (f"<table style='border-collapse:collapse;font-size:14px'><thead><tr>{head}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table><p style='font-size:12px;color:#555'>{html.escape(note)}</p>")


def report_summary(records_paths: Iterable[str | Path], primary_only: bool = False,
                   trajectories_dir: str | Path | None = None,
                   stats_path: str | Path | None = None) -> tuple[str, dict[str, str]]:
    """The summary of the records files `records_paths` (concatenated): its HTML table (`summary_rows`), and
    {table: its full verdict (`paired.verdict`)} for every table present, to print below it."""
    records = pd.concat([load_records(p) for p in records_paths], ignore_index=True)
    differences = paired_differences(records)
    reasons = judgements(records, trajectories_dir)
    verdicts = {name: verdict(differences, name, reason) for name, reason in reasons.items()}
    return summary_html(summary_rows(records, primary_only, trajectories_dir), cpu_line(stats_path)), verdicts


def show_summary(*records_paths: str | Path, primary_only: bool = False, trajectories_dir: str | Path | None = None,
                 stats_path: str | Path | None = None) -> None:
    """Display `report_summary`'s coloured table in a notebook. Its full verdicts are not repeated here: each
    notebook prints each verdict once, beside its table (the overview all of them below the summary)."""
    from IPython.display import HTML, display

    table, _verdicts = report_summary(records_paths, primary_only, trajectories_dir, stats_path)
    display(HTML(f"<h3>Summary</h3>{table}"))
