"""The toy experiment's declarations for the reports (`diffslam.experiments.declared` declares them): one table
of its constant predictor's MSE, and no target in the overview's checklist."""

from __future__ import annotations

from diffslam.results.tables import TableSpec, paper_pairs

TABLES = (
    TableSpec(name="tableZ", stem="tableZ_toy_mse", title="Table Z: Toy constant predictor (MSE)", primary="mse",
              references=("zero_guess",), paper=paper_pairs("synthetic", "0", "mse", 0.25, 0.3), headline=True),
)
"""Its table: MSE on the test split, the trained constants against the zero guess."""

TARGETS = ()
"""No checklist target: the toy checks that a new experiment reaches the reports, not what it learns."""
