"""Screenshots of the HTML reports in headless Chromium, to look at them as a reader opens them.

For each `<reports>/*.html`: `<out>/<name>.png`, the first screen (1280 x 900: the summary should fit in it),
and `<out>/<name>_page.png`, a tall view (1280 x `--tall` px) of the page below it. Before the screenshots, each
page is checked for what must not show: a code cell's input area (the code stays in the executed notebook),
an error output; a page that opens with a summary table is reported as such. Exits 1 when a page fails a
check or Chromium writes no screenshot.

Chromium: the Debian package (`apt-get install chromium`); the binary is looked up as `chromium`, then
`chromium-browser`, `google-chrome`.

Usage: .venv/bin/python benchmarks/screenshot_reports.py [--reports reports] [--out build/screenshots]
       [--tall 3000]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
CODE_MARKERS = ("highlight hl-ipython3",)  # the class of a highlighted code cell input
ERROR_MARKERS = ("Traceback (most recent call last)",)


def page_problems(html: str) -> list[str]:
    """What a report page shows that it must not: code input areas, tracebacks."""
    problems = [f"shows code ({m})" for m in CODE_MARKERS if m in html]
    return problems + [f"shows an error ({m})" for m in ERROR_MARKERS if m in html]


def screenshot(browser: str, page: Path, png: Path, width: int, height: int) -> bool:
    """One headless screenshot of `page` at width x height; whether Chromium wrote it."""
    png.unlink(missing_ok=True)
    subprocess.run([browser, "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    f"--window-size={width},{height}", f"--screenshot={png}", page.resolve().as_uri()],
                   capture_output=True, timeout=120, check=False)
    return png.is_file() and png.stat().st_size > 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reports", type=Path, default=Path("reports"))
    parser.add_argument("--out", type=Path, default=Path("build/screenshots"))
    parser.add_argument("--tall", type=int, default=3000)
    args = parser.parse_args(argv)
    browser = next((b for b in BROWSERS if shutil.which(b)), None)
    if browser is None:
        print("no Chromium found (apt-get install chromium)", file=sys.stderr)
        return 1
    pages = sorted(args.reports.glob("*.html"))
    if not pages:
        print(f"{args.reports}: no HTML reports", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    failed = False
    for page in pages:
        html = page.read_text(encoding="utf-8")
        problems = page_problems(html)
        summary = "<h3>Summary</h3>" in html
        shots = [screenshot(browser, page, args.out / f"{page.stem}.png", 1280, 900),
                 screenshot(browser, page, args.out / f"{page.stem}_page.png", 1280, args.tall)]
        if not all(shots):
            problems.append("Chromium wrote no screenshot")
        failed |= bool(problems)
        print(f"{page.name}: {'summary table first' if summary else 'no summary table'}; "
              f"{'; '.join(problems) or 'no code, no errors'} -> {args.out / page.stem}.png")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
