"""The pipeline's result files, below the experiments and the reports: the long-form tables, their per-seed
records (`records`) and what the rest of the code knows of each table: its declaration, the paper's values
included (`tables`; each experiment declares its own).

The evaluation stages write these files and the report stages read them; both import from here, so that an
edit to a report (a plot, the README generator) leaves every training and evaluation stage unchanged.
"""
