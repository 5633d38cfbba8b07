"""What the rest of the code knows of a result table: its declaration (`TableSpec`) and the declared tables.

Each experiment package declares its tables in its `tables` module (name, file stem, caption, primary metric,
reference predictors, the paper's values) and `diffslam.experiments.declared` declares them here on import.
The reports, the README's results block, the headline step and `records.aggregate_seeds` read them from here,
so that none of them names a model: a new experiment's table reaches them through its declaration alone.
This module sits below the experiments (it imports none); what is declared depends on what was imported, so a
lookup when nothing at all is declared is an error (`NoTablesDeclared`) rather than a silently empty answer.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from diffslam.errors import DataError, ParamsError

PaperCell = tuple[str, str, str, str]
"""(dataset, run, metric, variant) of one of a table's cells; variant "slam" (with the SLAM loss) or
"baseline" (without), as the paper reports them."""

RULES = ("references", "navigation")
"""How a table's comparison is judged informative (`reports.informative`): "references", the baseline beats
each reference predictor on the primary metric; "navigation", the odometry rule on the baseline's trajectories
(Table 3: odometry on a translator's outputs, which no reference predictor stands in for)."""


@dataclass(frozen=True)
class TableSpec:
    """One result table of an experiment.

    name:       the `table` column of its rows and records ('table1').
    stem:       its files: `tables/<stem>.csv`, `metrics/records/<stem>.csv` ('table1_gndnet').
    title:      its caption in the README block and docs/results.md; up to the first comma or parenthesis it is
                the table's short name ('Table 1: GndNet (MSE m², mIoU, precision, recall)').
    primary:    the metric its verdict and headline are on ('mse').
    references: the reference predictors (variants) the baseline must beat for its verdict to mean something.
    paper:      the paper's values, (dataset, run, metric, variant) -> value (`PaperCell`).
    headline:   whether the headline step writes `metrics/headline/<stem>.json` for it (dvc.yaml's matrix).
    rule:       how it is judged informative (one of `RULES`).
    """

    name: str
    stem: str
    title: str
    primary: str
    references: tuple[str, ...] = ()
    paper: Mapping[PaperCell, float] = field(default_factory=dict)
    headline: bool = False
    rule: str = "references"

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ParamsError(f"table '{self.name}': unknown rule '{self.rule}' (known: {', '.join(RULES)})")
        object.__setattr__(self, "paper", MappingProxyType(dict(self.paper)))
        object.__setattr__(self, "references", tuple(self.references))


def paper_pairs(dataset: str, run: str, metric: str, slam: float, baseline: float) -> dict[PaperCell, float]:
    """The paper's two values of one (dataset, run, metric) cell, keyed for `TableSpec.paper`."""
    return {(dataset, run, metric, "slam"): slam, (dataset, run, metric, "baseline"): baseline}


class NoTablesDeclared(DataError):
    """A table lookup before any table was declared: the caller has not imported `diffslam.experiments.declared`."""


_DECLARED: dict[str, TableSpec] = {}


def declare(*specs: TableSpec) -> tuple[TableSpec, ...]:
    """Add `specs` to the declared tables (again declaring an equal one is a no-op); a `ParamsError` when a name
    or stem is already declared by another table."""
    for spec in specs:
        known = _DECLARED.get(spec.name)
        if known is not None and known != spec:
            raise ParamsError(f"table '{spec.name}' is already declared (as '{known.stem}')")
        clash = [other.name for other in _DECLARED.values() if other.stem == spec.stem and other.name != spec.name]
        if clash:
            raise ParamsError(f"table '{spec.name}': stem '{spec.stem}' is already declared by '{clash[0]}'")
        _DECLARED[spec.name] = spec
    return specs


def withdraw(name: str) -> None:
    """Remove the declared table `name` (a test's own table, declared for its duration)."""
    _DECLARED.pop(name, None)


def declared() -> list[TableSpec]:
    """The declared tables, in declaration order (the README block's order)."""
    if not _DECLARED:
        raise NoTablesDeclared("no result tables are declared (import diffslam.experiments.declared first)")
    return list(_DECLARED.values())


def find_table(name: str) -> TableSpec | None:
    """The declared table `name`, None for a table nobody declared (an ablation's, a test's)."""
    return {spec.name: spec for spec in declared()}.get(name)


def primary_metrics() -> dict[str, str]:
    """{table name: its primary metric} of the declared tables."""
    return {spec.name: spec.primary for spec in declared()}


def paper_value(table: str, dataset: str, run: str, metric: str, variant: str) -> float | None:
    """The paper's number for one cell of a declared table, or None where the paper has none."""
    spec = find_table(table)
    return None if spec is None else spec.paper.get((dataset, run, metric, variant))
