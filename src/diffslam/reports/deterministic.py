"""An executed report notebook made a function of its inputs: the same notebook, parameters and result files give
the same bytes, in the notebook and in its HTML.

Executing a notebook records when it ran: papermill writes each cell's and the run's start, end and duration
(and the temporary file it wrote to as `output_path`), the kernel writes each cell's message timestamps
(`metadata.execution`), and papermill gives the cell it injects (the parameters) a random id, which nbconvert's
HTML carries as the cell's element id. None of it is a result; `normalise` removes the times, names the final
file, and gives every cell that the source notebook does not name an id from its position.
"""

from __future__ import annotations

from pathlib import Path

RUN_TIMES = ("start_time", "end_time", "duration")
"""papermill's timing keys, in the notebook's and in each cell's `metadata.papermill`."""
INJECTED = "injected-parameters"
"""papermill's tag of the cell it adds with the parameters; also the id that cell gets."""


def normalise(notebook, source_ids: set[str], output_path: str | Path):
    """`notebook` (an nbformat node, changed in place and returned) without execution times, its papermill
    `output_path` the final `output_path`, and a fixed id on each cell whose id is not in `source_ids` (the ids
    of the notebook it was executed from): the injected parameters cell's is `injected-parameters`, another's
    `generated-<position>`."""
    run = notebook.metadata.get("papermill", {})
    for key in RUN_TIMES:
        run.pop(key, None)
    if "output_path" in run:
        run["output_path"] = str(output_path)
    for position, cell in enumerate(notebook.cells):
        cell.metadata.pop("execution", None)
        for key in RUN_TIMES:
            cell.metadata.get("papermill", {}).pop(key, None)
        if cell.get("id") not in source_ids:
            cell["id"] = INJECTED if INJECTED in cell.metadata.get("tags", []) else f"generated-{position:02d}"
    return notebook
