"""Long-form tables laid out like the paper's: one row per (dataset, run) or per variant, ours beside the paper's.

Cells read "mean ± std (n)" over seeds (std is left out for a single seed); the paper's number stands in
its own column next to ours, for the variants the paper reports (slam = with the SLAM loss, baseline =
without). Reference variants (e.g. Table 3's dynamic_input and true_static) get only our columns.
"""

from __future__ import annotations

import math

import pandas as pd

VARIANT_ORDER = ["baseline", "slam", "dynamic_input", "true_static", "constant_elevation", "ransac_plane",
                 "copy_input", "mean_scan", "pooled_code", "ae_paper", "dslr_paper", "oracle_fill", "oracle_delete",
                 "dufomap", "visibility"]


def format_cell(mean: float, std: float, n_seeds: int) -> str:
    """`mean ± std (n)`, three significant digits; the spread only when there are two seeds or more; "failed"
    where no seed has a value (a reference that could not run: its reason is in the stage's log and JSON)."""
    if n_seeds == 0 or math.isnan(mean):
        return "failed"
    if n_seeds < 2 or math.isnan(std):
        return f"{mean:.4g} (n={n_seeds})"
    return f"{mean:.4g} ± {std:.2g} (n={n_seeds})"


def _ordered(values: list[str], order: list[str]) -> list[str]:
    return [v for v in order if v in values] + sorted(v for v in values if v not in order)


def paper_layout(table: pd.DataFrame, rows: str = "dataset_run", metrics: list[str] | None = None) -> pd.DataFrame:
    """Pivot a long-form table into the paper's layout.

    rows="dataset_run": one row per (dataset, run), columns (metric, variant / variant (paper)) — Tables 2-4, A1, A2.
    rows="variant": one row per variant, columns (metric, ours / paper) — Table 1's layout.
    `metrics` fixes the column order (default: order of appearance).
    """
    table = table.copy()
    cells = zip(table["mean"], table["std"], table["n_seeds"], strict=True)
    table["cell"] = [format_cell(m, s, int(n)) for m, s, n in cells]
    metrics = metrics or list(dict.fromkeys(table["metric"]))
    table = table[table["metric"].isin(metrics)]
    variants = _ordered(list(dict.fromkeys(table["variant"])), VARIANT_ORDER)
    if rows == "variant":
        out = pd.DataFrame(index=pd.Index(variants, name="variant"))
        for metric in metrics:
            part = table[table["metric"] == metric].groupby("variant").first()
            out[(metric, "ours")] = part["cell"].reindex(variants)
            out[(metric, "paper")] = part["paper"].reindex(variants)
    elif rows == "dataset_run":
        index = list(dict.fromkeys(zip(table["dataset"], table["run"], strict=False)))
        out = pd.DataFrame(index=pd.MultiIndex.from_tuples(index, names=["dataset", "run"]))
        keyed = table.set_index(["dataset", "run", "metric", "variant"])
        for metric in metrics:
            for variant in variants:
                key = [(d, r, metric, variant) for d, r in index]
                if not any(k in keyed.index for k in key):
                    continue
                out[(metric, variant)] = [keyed["cell"].get(k) for k in key]
                paper = [keyed["paper"].get(k) for k in key]
                if any(p is not None and not pd.isna(p) for p in paper):
                    out[(metric, f"{variant} (paper)")] = paper
    else:
        raise ValueError(f"rows must be 'dataset_run' or 'variant', not {rows!r}")
    out.columns = pd.MultiIndex.from_tuples(out.columns, names=["metric", "column"])
    return out.astype(object).where(out.notna(), "")
