"""Executing a report notebook: papermill runs `notebooks/<name>.ipynb` with the given parameters into
`<out_dir>/<name>.ipynb`, and nbconvert exports it to `<out_dir>/<name>.html` (the pipeline's report stages).
The HTML shows only the cells' outputs, to read like a results section; the code stays in the executed notebook.
Both are written deterministically (`diffslam.reports.deterministic`): the same inputs give the same bytes.

The notebooks read only files the pipeline wrote (tables, records, curves, trajectories, figure samples);
every path they read reaches them as a papermill parameter, so that dvc.yaml names each one once.
"""

from __future__ import annotations

import ast
import difflib
import importlib
import json
import re
import sys
from pathlib import Path

from diffslam.atomic import atomic_path
from diffslam.errors import DataError, ParamsError
from diffslam.reports.deterministic import normalise

NOTEBOOKS = Path("notebooks")
REPORTS = Path("reports")
REPORT_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
"""A report's name: a plain file name of the notebooks folder (no folder, no `..`), also its outputs' names."""


def parameter_value(text: str) -> object:
    """A command-line value as papermill's own `-p` reads it: int, float, True/False, None, else the string."""
    special = {"True": True, "False": False, "None": None}
    if text in special:
        return special[text]
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_parameters(pairs: list[str]) -> dict[str, object]:
    """`["name=value", ...]` -> {name: value} (values typed by `parameter_value`); a `ParamsError` naming
    the bad pair otherwise."""
    values = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.isidentifier():
            raise ParamsError(f"-p {pair!r}: expected NAME=VALUE with NAME a Python identifier")
        values[name] = parameter_value(value)
    return values


def _import_jsonschema() -> None:
    """Import jsonschema (nbformat's notebook validator) without `rfc3987_syntax`, its optional checker of the
    'iri' string format, which compiles some 35 Earley grammars at import: 1.3 s of each report stage's
    start (python-jsonschema/jsonschema#1428). The notebook schema checks no 'iri' string, and jsonschema
    skips that checker when the module is missing; the block is lifted afterwards."""
    if "jsonschema" in sys.modules or "rfc3987_syntax" in sys.modules:
        return
    sys.modules["rfc3987_syntax"] = None
    try:
        importlib.import_module("jsonschema")
    finally:
        del sys.modules["rfc3987_syntax"]


def notebook_parameters(source: Path) -> list[str]:
    """The names that the notebook's `parameters` cell assigns at its top level (papermill's own inspection
    trips over some comments, e.g. one holding `("" = ...)`); `ParamsError` when it is not a notebook."""
    try:
        cells = json.loads(source.read_text(encoding="utf-8"))["cells"]
        code = next(("".join(c["source"]) if isinstance(c["source"], list) else c["source"] for c in cells
                     if "parameters" in c.get("metadata", {}).get("tags", [])), "")
        tree = ast.parse(code)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, SyntaxError) as err:
        raise ParamsError(f"{source}: not a readable report notebook ({type(err).__name__}: {err})") from None
    names: dict[str, None] = {}
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(
            node, ast.AnnAssign) else []
        names.update((t.id, None) for t in targets if isinstance(t, ast.Name))
    return list(names)


def check_parameters(source: Path, parameters: dict[str, object]) -> None:
    """`ParamsError` naming each parameter that the notebook's `parameters` cell does not define (papermill would
    only warn and run the notebook on its default paths), with the closest known name."""
    known = notebook_parameters(source)
    unknown = [name for name in parameters if name not in known]
    if unknown:
        hints = {n: difflib.get_close_matches(n, known, n=1) for n in unknown}
        names = ", ".join(f"'{n}'" + (f" (did you mean '{hints[n][0]}'?)" if hints[n] else "") for n in unknown)
        raise ParamsError(f"{source}: no parameter {names} in its parameters cell (known: {', '.join(known)})")


def _failure(source: Path, err: Exception) -> DataError:
    """A one-line `DataError` for a notebook that raised: the cell's exception, not papermill's traceback."""
    ename, evalue = getattr(err, "ename", type(err).__name__), getattr(err, "evalue", str(err))
    cell = getattr(err, "exec_count", None)
    first = (str(evalue).strip().splitlines() or [""])[0]
    return DataError(f"{source}: the report failed in cell {cell}: {ename}: {first} (the previous report is kept)")


def render_report(name: str, parameters: dict[str, object], notebooks: Path = NOTEBOOKS,
                  out_dir: Path = REPORTS) -> tuple[Path, Path]:
    """Execute the notebook `name` with `parameters` and export it; returns the (notebook, HTML) paths.

    Both are written to temporary files beside their targets and renamed into place only once both are complete,
    so a failed, killed or full-disk run leaves the previous notebook and HTML as they were."""
    _import_jsonschema()
    import nbformat
    import papermill
    from nbconvert import HTMLExporter

    if not REPORT_NAME.fullmatch(name) or ".." in name:
        raise ParamsError(f"report name {name!r}: not a plain name of a notebook in {notebooks}/ (letters, digits, "
                          f"'_', '-', '.'; no folder): it names the notebook and the outputs under {out_dir}/")
    source = Path(notebooks) / f"{name}.ipynb"
    if not source.is_file():
        known = sorted(p.stem for p in Path(notebooks).glob("*.ipynb"))
        raise ParamsError(f"{source}: no such report notebook (known: {', '.join(known) or 'none'})")
    check_parameters(source, parameters)
    out_dir = Path(out_dir)
    executed, html = out_dir / f"{name}.ipynb", out_dir / f"{name}.html"
    if executed.resolve() == source.resolve():
        raise ParamsError(f"--out-dir {out_dir}: the executed notebook {executed} would overwrite its source "
                          f"{source}")
    with atomic_path(executed) as tmp_nb, atomic_path(html) as tmp_html:
        try:
            papermill.execute_notebook(str(source), str(tmp_nb), parameters=parameters, kernel_name="python3",
                                       log_output=True, progress_bar=False)
        except papermill.PapermillExecutionError as err:
            raise _failure(source, err) from None
        source_ids = {cell.get("id") for cell in nbformat.read(source, as_version=4).cells}
        notebook = normalise(nbformat.read(tmp_nb, as_version=4), source_ids, executed)
        nbformat.write(notebook, tmp_nb)
        exporter = HTMLExporter(exclude_input=True, exclude_input_prompt=True, exclude_output_prompt=True)
        body, _ = exporter.from_notebook_node(notebook)
        tmp_html.write_text(body, encoding="utf-8")
    return executed, html
