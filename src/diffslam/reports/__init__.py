"""Helpers of the report notebooks: read result files, pair slam against baseline, lay out and draw tables.

The notebooks under `notebooks/` import from here and read only metrics and table files written by the
pipeline's stages; see `load`, `paired`, `layout`, `plots`.

The names below are imported from their modules when first used (PEP 562), not with the package, so that a
module such as `render` (`diffslam report`) imports without pandas and scipy.
"""

import importlib

_MODULE_OF = {
    "format_cell": "layout", "paper_layout": "layout",
    "load_curves": "load", "load_kitti_poses": "load", "load_records": "load", "load_table": "load",
    "records_path": "load",
    "LOWER_IS_BETTER": "paired", "claim_outcome": "paired", "paired_differences": "paired", "verdict": "paired",
}


def __getattr__(name: str) -> object:
    """One of `__all__`, from its module."""
    if name in _MODULE_OF:
        return getattr(importlib.import_module(f"diffslam.reports.{_MODULE_OF[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["LOWER_IS_BETTER", "claim_outcome", "format_cell", "load_curves", "load_kitti_poses", "load_records",
           "load_table", "paired_differences", "paper_layout", "records_path", "verdict"]
