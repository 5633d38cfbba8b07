"""Helpers of the report notebooks: read result files, pair slam against baseline, lay out and draw tables.

The notebooks under `notebooks/` import from here and read only metrics and table files written by the
pipeline's stages; see `load`, `paired`, `layout`, `plots` (and `diffslam.results` for the tables and records).

The names below are imported from their modules when first used (PEP 562), not with the package, so that a
module such as `render` (`diffslam report`) imports without pandas and scipy.
"""

import importlib

_MODULE_OF = {
    "format_cell": "diffslam.reports.layout", "paper_layout": "diffslam.reports.layout",
    "load_curves": "diffslam.reports.load", "load_kitti_poses": "diffslam.reports.load",
    "load_records": "diffslam.results.records", "load_table": "diffslam.results.records",
    "records_path": "diffslam.results.records",
    "LOWER_IS_BETTER": "diffslam.reports.paired", "claim_outcome": "diffslam.reports.paired",
    "paired_differences": "diffslam.reports.paired", "verdict": "diffslam.reports.paired",
}


def __getattr__(name: str) -> object:
    """One of `__all__`, from its module."""
    if name in _MODULE_OF:
        return getattr(importlib.import_module(_MODULE_OF[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["LOWER_IS_BETTER", "claim_outcome", "format_cell", "load_curves", "load_kitti_poses", "load_records",
           "load_table", "paired_differences", "paper_layout", "records_path", "verdict"]
