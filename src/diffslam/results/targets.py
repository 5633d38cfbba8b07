"""What the rest of the code knows of a target of the overview's checklist: its declaration (`TargetSpec`) and the
declared targets.

Each experiment package declares the targets its results must meet beside its tables (`TARGETS` in its `tables`
module: the checklist group, the wording, how it is measured) and `diffslam.experiments.declared` declares them
here on import, in the checklist's order. The checklist (`diffslam.reports.targets`) measures each declaration by
the measure it names, so that it names no model: a new experiment's targets reach it through their declarations
alone. This module sits below the experiments (it imports none); a lookup when nothing is declared is an error
(`NoTargetsDeclared`) rather than a silently empty checklist.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from diffslam.errors import DataError, ParamsError

SECTIONS = ("models learn", "translators, SLAM branch", "benchmark")
"""The checklist's groups, in its order: each model beats the references by the stated margins (so that a slam -
baseline difference means something); the translators' outputs and the SLAM branch on every model's outputs are
good enough for odometry; the benchmark's task is hard and its odometry runs are sound."""

MEASURES = ("ratio", "at_least", "navigation", "beats_on_runs", "travel", "slam_branch", "reference_floor",
            "tracked", "reference_gap", "gap_recovered", "dataset_statistics")
"""How a target is measured: the checklist's measure of that name (`diffslam.reports.targets.MEASURES`), whose
docstring names the parameters it takes."""


@dataclass(frozen=True)
class TargetSpec:
    """One target of an experiment or of the benchmark, one line of the checklist.

    section:  its group (one of `SECTIONS`).
    target:   its wording; it may name the navigation rule's thresholds (`diffslam.reports.informative`) as the
              format fields `{tracked_ate_m}` and `{length_tolerance}`, which the checklist fills in.
    measure:  how it is measured (one of `MEASURES`).
    params:   the measure's keyword arguments (the table, metric and reference variant, the factor, ...).
    required: whether it must hold (False: aimed for, reported but not required).
    """

    section: str
    target: str
    measure: str
    params: Mapping[str, object] = field(default_factory=dict)
    required: bool = True

    def __post_init__(self) -> None:
        if self.section not in SECTIONS:
            raise ParamsError(f"target '{self.target}': unknown section '{self.section}' "
                              f"(known: {', '.join(SECTIONS)})")
        if self.measure not in MEASURES:
            raise ParamsError(f"target '{self.target}': unknown measure '{self.measure}' "
                              f"(known: {', '.join(MEASURES)})")
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))


class NoTargetsDeclared(DataError):
    """A target lookup before any target was declared: the caller has not imported `diffslam.experiments.declared`."""


_DECLARED: dict[str, TargetSpec] = {}


def declare_targets(*specs: TargetSpec) -> tuple[TargetSpec, ...]:
    """Add `specs` to the declared targets, in this order (again declaring an equal one is a no-op); a
    `ParamsError` when another target with the same wording is already declared."""
    for spec in specs:
        known = _DECLARED.get(spec.target)
        if known is not None and known != spec:
            raise ParamsError(f"target '{spec.target}' is already declared (measured by '{known.measure}')")
        _DECLARED[spec.target] = spec
    return specs


def declared_targets() -> list[TargetSpec]:
    """The declared targets, in declaration order (the checklist's order)."""
    if not _DECLARED:
        raise NoTargetsDeclared("no checklist targets are declared (import diffslam.experiments.declared first)")
    return list(_DECLARED.values())
