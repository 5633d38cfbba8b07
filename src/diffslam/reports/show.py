"""A data frame shown whole and within the page: every row (pandas' display cuts a long frame to its first and
last five rows, "..." between), and within `PAGE_PX`, the width at which the reports are read (the HTML export at
1300 px): a frame wider than that is transposed when it then fits (a few rows of many columns, like the paper
layout of a table), else its columns are split into consecutive parts that each fit, each repeating the index.

A part's width is estimated from its text: each column as wide as its longest cell or header, up to `WRAP`
characters (longer cells wrap: the table's style lets them), at `CHAR_PX` pixels a character plus `PAD_PX` of
padding. The estimate errs wide (the export's 12 px font averages under 7 px a character), so a part that
passes it fits the page.
"""

from __future__ import annotations

import pandas as pd

PAGE_PX = 1300
"""The width the reports are read at."""
CHAR_PX = 7.5
PAD_PX = 16
WRAP = 36
"""Characters after which a cell's text wraps (the table's CSS caps a cell's width accordingly)."""
TRUNCATION_MARKERS = ("<td>...</td>", "<th>...</th>", " rows × ")
"""What pandas writes into the HTML of a frame it cut (the elided cells, the shape line under it)."""
STYLE = (f"<style>.diffslam-table td, .diffslam-table th {{white-space: normal; overflow-wrap: anywhere; "
         f"max-width: {int(WRAP * CHAR_PX)}px}}</style>")


def _text_width(values) -> float:
    longest = max((len(str(v)) for v in values), default=0)
    return min(longest, WRAP) * CHAR_PX + PAD_PX


def column_widths(frame: pd.DataFrame) -> tuple[float, list[float]]:
    """(the index's estimated width in px, each column's), from the longest text of each, headers included."""
    index_levels = [frame.index.get_level_values(i) for i in range(frame.index.nlevels)]
    names = [n for n in frame.index.names if n is not None]
    index = sum(_text_width([*level, *names]) for level in index_levels)
    columns = []
    for position, label in enumerate(frame.columns):
        header = label if isinstance(label, tuple) else (label,)
        columns.append(max(_text_width([*frame.iloc[:, position].tolist(), *header]), PAD_PX))
    return index, columns


def split_columns(frame: pd.DataFrame, page_px: float = PAGE_PX) -> list[pd.DataFrame]:
    """`frame`'s columns in consecutive parts, each (with the index) estimated to fit `page_px`; one column
    wider than the page on its own is a part of its own (its cells wrap)."""
    index, widths = column_widths(frame)
    parts: list[list[int]] = [[]]
    used = index
    for position, width in enumerate(widths):
        if parts[-1] and used + width > page_px:
            parts.append([])
            used = index
        parts[-1].append(position)
        used += width
    return [frame.iloc[:, positions] for positions in parts if positions] or [frame]


def fits(frame: pd.DataFrame, page_px: float = PAGE_PX) -> bool:
    """Whether `frame` is estimated to fit `page_px` whole."""
    index, widths = column_widths(frame)
    return index + sum(widths) <= page_px


def page_parts(frame: pd.DataFrame, page_px: float = PAGE_PX) -> tuple[list[pd.DataFrame], bool]:
    """(the frames to show, whether transposed): `frame` itself when it fits, its transpose when that fits, else
    `split_columns`."""
    if fits(frame, page_px):
        return [frame], False
    flipped = frame.T
    if fits(flipped, page_px):
        return [flipped], True
    return split_columns(frame, page_px), False


def table_html(frame: pd.DataFrame, page_px: float = PAGE_PX) -> str:
    """The HTML of all of `frame`: every row, laid out to fit the page (`page_parts`)."""
    parts, transposed = page_parts(frame, page_px)
    blocks = ["<p style='font-size:12px;color:#555'>transposed to fit the page: one row per column</p>"
              if transposed else ""]
    for i, part in enumerate(parts):
        label = (f"<p style='font-size:12px;color:#555'>columns, part {i + 1} of {len(parts)}</p>"
                 if len(parts) > 1 else "")
        with pd.option_context("display.max_colwidth", None):
            blocks.append(label + part.to_html(max_rows=None, max_cols=None, show_dimensions=False, na_rep=""))
    return f"<div class='diffslam-table'>{STYLE}{''.join(blocks)}</div>"


def show_table(frame: pd.DataFrame, page_px: float = PAGE_PX) -> None:
    """Display `table_html(frame)` in a notebook."""
    from IPython.display import HTML, display

    display(HTML(table_html(frame, page_px)))


def is_truncated(html: str) -> bool:
    """Whether an exported report holds a frame that pandas cut (`TRUNCATION_MARKERS`)."""
    return any(marker in html for marker in TRUNCATION_MARKERS)
