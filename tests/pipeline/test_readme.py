"""The README's code blocks run as written.

Every ```bash and ```python block of README.md runs, in order, in the session's smoke clone
(`conftest.smoke_repo`), committed first (so that `dvc exp show` has a baseline to compare with), except
the blocks preceded by `<!-- not run by tests/pipeline/test_readme.py: REASON -->` (whole default-scale
pipelines, GPUs, clusters, network installs, fragments). The other fences (yaml, file trees) show file
contents, not commands. The ablation workflow's `dvc exp show --only-changed` must fit in 160 columns.
"""

import re
import sys
from pathlib import Path

import pytest
from helpers.commands import run as _run

ROOT = Path(__file__).resolve().parents[2]
MARK = "<!-- not run by tests/pipeline/test_readme.py:"
BLOCK = re.compile(r"^(?P<mark><!--[^\n]*-->\n)?```(?P<lang>bash|python)\n(?P<code>.*?)^```", re.M | re.S)


def readme_blocks(text: str) -> list[tuple[str, str, str | None]]:
    """(language, code, reason it is not run or None) for every bash and python block, in order."""
    out = []
    for m in BLOCK.finditer(text):
        mark = m.group("mark")
        reason = mark[len(MARK):-4].strip() if mark and mark.startswith(MARK) else None
        out.append((m.group("lang"), m.group("code"), reason))
    return out


def test_every_block_runs_or_says_why_not():
    blocks = readme_blocks((ROOT / "README.md").read_text())
    assert len(blocks) >= 9  # the README's blocks were found (installing without the lock: docs/install.md)
    assert all(reason != "" for _, _, reason in blocks), "a not-run mark without its reason"
    runnable = [code for _, code, reason in blocks if reason is None]
    assert any("dvc exp show --only-changed" in code for code in runnable)
    assert any("dvc plots diff" in code for code in runnable)


def test_the_readme_is_a_guide_of_bounded_size():
    """A user's guide, not a lab notebook: measurements and design history live in docs/, linked from it."""
    text = (ROOT / "README.md").read_text()
    lines = text.splitlines()
    assert len(lines) <= 300 and max(len(line) for line in lines) <= 200
    block = text.split("<!-- results:start -->")[1].split("<!-- results:end -->")[0].strip("\n").splitlines()
    assert len(block) <= 30
    links = re.findall(r"\]\((docs/[^)#]+)", text)
    assert "docs/results.md" in links and "docs/design.md" in links
    assert [link for link in links if not (ROOT / link).is_file()] == []


@pytest.mark.slow
def test_readme_blocks_run_in_a_smoke_clone(smoke_repo):
    repo, env = smoke_repo.path, smoke_repo.env
    _run(["git", "add", "-A"], repo, env, 60)
    _run(["git", "commit", "-qm", "smoke results"], repo, env, 60)
    for lang, code, reason in readme_blocks((repo / "README.md").read_text()):
        if reason is not None:
            continue
        args = ["bash", "-euo", "pipefail", "-c", code] if lang == "bash" else [sys.executable, "-c", code]
        result = _run(args, repo, env, 1800)
        print(f"$ {code}\n{result.stdout}{result.stderr}")
        if "dvc exp show --only-changed" in code:
            # at the smoke scale the headline numbers may not move; the width must hold either way
            command = re.search(r"^dvc exp show --only-changed[^#\n]*", code, re.M).group(0)
            shown = _run(["bash", "-c", command], repo, env, 120).stdout
            assert max(len(line) for line in shown.splitlines()) <= 160 and "…" not in shown, shown
            assert "gndnet.training.gamma" in shown and ".dir" not in shown, shown
    assert (repo / "dvc_plots" / "index.html").is_file()
    assert "dvc_plots" not in _run(["git", "status", "--porcelain"], repo, env, 60).stdout
