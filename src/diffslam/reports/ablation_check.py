"""Can the ablations inform? The tables' rule (`informative`) applied to the ablations' base model.

An ablation panel compares settings of the SLAM loss on a model; it says which choice matters only when that
model has learned its task. The rule is the tables' own, computed by the same function: the ablations' default
setting (the reference run, one value per seed) stands as the `baseline` of the ablated model's main table
(Table 1 for GndNet), beside that table's reference predictors from `metrics/references/<model>.csv`; the table's
primary metric decides (Table 1: MSE against `constant_elevation` and `ransac_plane`), so the ablations are
"uninformative" exactly when that table would be with this baseline. Every panel of the report then carries the
mark, so that no figure is read without it.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from diffslam.reports.informative import reference_comparisons, uninformative_reason
from diffslam.results.records import aggregate_seeds
from diffslam.results.tables import find_table

UNINFORMATIVE_MARK = "uninformative: the base model does not beat the references"
"""The title every ablation panel carries when the rule fails (the full reason is printed beside)."""


@dataclass(frozen=True)
class AblationJudgement:
    """The long-form table built from the default setting and the references, the comparison of each reference
    cell (`informative.reference_comparisons`), and why the ablations are uninformative (None when they inform)."""

    table: pd.DataFrame
    comparisons: pd.DataFrame
    reason: str | None


def judge_ablations(results: pd.DataFrame, references: pd.DataFrame) -> AblationJudgement:
    """The tables' rule on the ablations: `results` as `load_ablations` reads them, `references` the model's
    reference records (columns table, dataset, run, metric, variant, seed, value); their first table is the
    model's main table (Table 1, 2 or 4), whose first (dataset, run) cell the ablations evaluate on."""
    if references.empty:
        raise ValueError("no reference records to judge the ablations against")
    name = str(references["table"].iloc[0])
    refs = references[references["table"] == name]
    spec = find_table(name)
    if spec is not None:
        refs = refs[refs["variant"].isin(spec.references)]
    dataset, run = str(refs["dataset"].iloc[0]), str(refs["run"].iloc[0])
    refs = refs[(refs["dataset"] == dataset) & (refs["run"].astype(str) == run)]
    default = results[results["is_default"]].drop_duplicates(["seed", "metric"])  # once per factor in the CSV
    base = pd.DataFrame({"table": name, "dataset": dataset, "run": run, "metric": default["metric"].to_numpy(),
                         "variant": "baseline", "seed": default["seed"].to_numpy(),
                         "value": default["value"].to_numpy(dtype=float)})
    columns = ["table", "dataset", "run", "metric", "variant", "seed", "value"]
    table = aggregate_seeds(pd.concat([base, refs[columns]], ignore_index=True))
    reason = uninformative_reason(table)
    if reason is not None:
        reason = reason.replace("the baseline", "the ablations' default setting", 1)
        reason = reason.replace(": baseline ", ": default ")
    return AblationJudgement(table, reference_comparisons(table), reason)


def mark_panels(fig, judgement: AblationJudgement):
    """Title every panel of an ablation figure with `UNINFORMATIVE_MARK` (and grey it) when the ablations do
    not inform; the figure unchanged otherwise. Returns `fig`."""
    if judgement.reason is None:
        return fig
    for ax in fig.axes:
        ax.set_title(f"{ax.get_title()}\n{UNINFORMATIVE_MARK.split(':')[0].upper()}", fontsize=9, color="#b00020")
        ax.set_facecolor("#eeeeee")
    fig.suptitle(UNINFORMATIVE_MARK, fontsize=10, color="#b00020")
    fig.tight_layout()
    return fig
