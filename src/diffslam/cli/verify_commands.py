"""`diffslam verify`: which committed results a run reproduced bit for bit (`diffslam.results.verify`)."""

from pathlib import Path
from typing import Annotated

import typer

from diffslam.cli.application import app


@app.command("verify")
def verify(
    root: Annotated[Path, typer.Option(help="The checkout to check (a git working tree).")] = Path("."),
    rev: Annotated[str, typer.Option(help="The commit whose results are the reference.")] = "HEAD",
    list_reproduced: Annotated[bool, typer.Option("--list", help="Also name every file that reproduced.")] = False,
) -> None:
    """After `dvc repro`: compare every results file (dvc.lock, tables/, metrics/, reports/; the timing files
    under metrics/timings/ aside) with the commit's; names each file that differs and its first differing line.
    Exit status 0 when all reproduced, 1 when not."""
    from diffslam.results.verify import report_lines
    from diffslam.results.verify import verify as run_verify

    result = run_verify(root, rev)
    for line in report_lines(result, rev, list_reproduced):
        typer.echo(line)
    raise typer.Exit(0 if result.ok else 1)
