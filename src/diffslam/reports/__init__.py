"""Helpers of the report notebooks: read result files, pair slam against baseline, lay out and draw tables.

The notebooks under `notebooks/` import from here and read only metrics and table files written by the
pipeline's stages; see `load`, `paired`, `layout`, `plots`.
"""

from diffslam.reports.layout import format_cell, paper_layout
from diffslam.reports.load import load_curves, load_kitti_poses, load_records, load_table, records_path
from diffslam.reports.paired import LOWER_IS_BETTER, claim_outcome, paired_differences, verdict

__all__ = ["LOWER_IS_BETTER", "claim_outcome", "format_cell", "load_curves", "load_kitti_poses", "load_records",
           "load_table", "paired_differences", "paper_layout", "records_path", "verdict"]
