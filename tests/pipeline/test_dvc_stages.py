"""dvc.yaml's conventions: every module a stage's command runs lies under the stage's deps, no training or
evaluation stage depends on the reports, every curve is a plot, every notebook runs through `diffslam report`,
and stages name exact param keys that exist.

The modules a command runs: the imports its function's body makes and the module-level imports it uses,
then everything those modules import (at any level), with their packages' `__init__`s. Exempt are modules
that hold no computation (`diffslam/__init__.py`, `errors.py`, `atomic.py`, `inputs.py`: the writer's refusal of
an output that is an input) and the params file's reader and schemas that the experiments' catalogue composes
into `Params` (`params_file.py`, `params.py`, the catalogue itself, `experiments/<x>/config.py` and their package
markers, the models' sizes `models/params.py` and its package marker): their values reach a stage only through
params.yaml, whose keys DVC tracks.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
import inspect
import shlex
import textwrap
from pathlib import Path

import pytest
import typer
import yaml

from diffslam.cli import app
from diffslam.experiments.catalogue import Params, load_params

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"
EXEMPT = {"diffslam", "diffslam.errors", "diffslam.atomic", "diffslam.inputs", "diffslam.params_file",
          "diffslam.experiments", "diffslam.experiments.catalogue", "diffslam.params", "diffslam.models",
          "diffslam.models.params"}


def _stages() -> list:
    from dvc.repo import Repo

    with Repo(str(ROOT)) as repo:
        return list(repo.index.stages)


STAGES = _stages()


def _command_function(argv: list[str]):
    """The typer function `diffslam <argv...>` calls (a top-level command or a group's sub-command)."""
    group: typer.Typer = app
    for word in argv:
        for info in group.registered_commands:
            name = info.name or info.callback.__name__.replace("_", "-")
            if name == word:
                return info.callback
        groups = {g.name: g.typer_instance for g in group.registered_groups}
        if word not in groups:
            raise AssertionError(f"`diffslam {' '.join(argv)}`: no command '{word}'")
        group = groups[word]
    raise AssertionError(f"`diffslam {' '.join(argv)}` names a group, not a command")


def _imports(tree: ast.AST, package: str) -> set[str]:
    """Module names imported anywhere in `tree` (both a `from X import y`'s X and X.y, which may be a module)."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            found.add(base)
            found |= {f"{base}.{alias.name}" for alias in node.names}
    return {name for name in found if name.split(".")[0] == "diffslam" and _is_module(name)}


def _is_module(name: str) -> bool:
    """Whether `name` is an importable module (not a function or class imported from one)."""
    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


@functools.cache
def _modules_run_by(function) -> frozenset[str]:
    """The closure of `function`'s entry modules (many stages share a command: computed once each)."""
    return frozenset(_closure(_entry_modules(function)))


def _entry_modules(function) -> set[str]:
    """The modules `function` imports in its body, and the modules of the module-level names it uses."""
    module = inspect.getmodule(function)
    body = ast.parse(textwrap.dedent(inspect.getsource(function)))
    body.body[0].decorator_list = []  # `@app.command` registers the function; the stage does not run it
    used = {node.id for node in ast.walk(body) if isinstance(node, ast.Name)}
    modules = _imports(body, module.__package__)
    for node in ast.parse(inspect.getsource(module)).body:
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("diffslam"):
            for alias in node.names:
                if (alias.asname or alias.name) in used:
                    modules |= {node.module, f"{node.module}.{alias.name}"} & _imports(node, module.__package__)
    return modules


def _closure(modules: set[str]) -> set[str]:
    """`modules`, everything they import (transitively) and every enclosing package."""
    todo, seen = list(modules), set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]
        spec = importlib.util.find_spec(name)
        package = name if spec.submodule_search_locations else name.rpartition(".")[0]
        todo += list(_imports(ast.parse(Path(spec.origin).read_text()), package))
    return seen


def _exempt(name: str) -> bool:
    parts = name.split(".")
    schema = parts[:2] == ["diffslam", "experiments"] and (parts[-1] == "config" or len(parts) == 3)
    return name in EXEMPT or schema


def _covered(path: Path, deps: list[Path]) -> bool:
    return any(path == dep or dep in path.parents for dep in deps)


def _command_words(words: list[str]) -> list[str]:
    """The command words of `diffslam <words>` (up to the first option)."""
    return [w for w in words[:2] if not w.startswith("-")][:2]


def _jobs_lines(words: list[str]) -> list[str]:
    """The quoted command lines of `diffslam jobs [--for NAME=KEY] [--logs DIR] [--params FILE] LINE...`."""
    lines, skip = [], False
    for word in words:
        if skip or word.startswith("-"):
            skip = not skip and word in {"--for", "--logs", "--params"}
            continue
        lines.append(word)
    return lines


def _diffslam_commands(cmd: str) -> list[list[str]]:
    """The `diffslam ...` command words of each `&&` part of a stage command; for `diffslam jobs "..." ...`,
    `jobs` itself and the words of each command it runs."""
    out = []
    for part in cmd.split("&&"):
        words = shlex.split(part)
        if words and words[0] == "diffslam":
            out.append(_command_words(words[1:]))
            if words[1] == "jobs":
                out += [_command_words(shlex.split(line)) for line in _jobs_lines(words[2:])]
    return out


@pytest.mark.parametrize("stage", STAGES, ids=lambda s: s.addressing)
def test_every_module_a_stage_runs_lies_under_its_deps(stage):
    deps = [Path(d.fs_path).resolve() for d in stage.deps]
    commands = _diffslam_commands(stage.cmd)
    assert commands, f"{stage.addressing}: the command does not call diffslam"
    for argv in commands:
        function = _command_function(argv if argv[0] in {"train", "evaluate", "table", "figures"} else argv[:1])
        for name in sorted(_modules_run_by(function)):
            if _exempt(name):
                continue
            origin = Path(importlib.util.find_spec(name).origin).resolve()
            assert _covered(origin, deps), (f"{stage.addressing}: `diffslam {' '.join(argv)}` imports {name} "
                                            f"({origin.relative_to(ROOT)}), which no dep covers")


def _has_key(params: Params, dotted: str) -> bool:
    value = params
    for part in dotted.split("."):
        if not hasattr(value, "model_fields") or part not in type(value).model_fields:
            return False
        value = getattr(value, part)
    return True


@pytest.mark.parametrize("stage", STAGES, ids=lambda s: s.addressing)
def test_stage_params_are_keys_of_params_yaml(stage):
    params = load_params(ROOT / "params.yaml")
    for dep in stage.params:
        for key in dep.params:
            assert _has_key(params, key), f"{stage.addressing}: params key '{key}' is not in params.yaml"


def _top_level_plots() -> dict[str, dict]:
    """dvc.yaml's top-level `plots:` section as {path: properties}."""
    return {k: v for entry in yaml.safe_load((ROOT / "dvc.yaml").read_text())["plots"] for k, v in entry.items()}


def test_every_curve_is_a_plot_and_every_notebook_a_report_stage():
    plots = _top_level_plots()
    curves = {Path(o.def_path) for s in STAGES for o in s.outs if "metrics/curves/" in o.def_path}
    assert curves
    for curve in curves:
        under = [props for path, props in plots.items() if Path(path) in curve.parents]
        assert under, f"{curve}: no top-level plot covers it"
        assert {"loss_model", "loss_slam", "slam"} <= set(under[0]["y"]), f"{curve}: plotted without SLAM columns"
    assert not [o for s in STAGES for o in s.outs if o.plot], "stage-level plots would draw the curves twice"
    trajectories = [Path(o.def_path) for s in STAGES for o in s.outs if s.cmd.startswith("diffslam trajectory-plots")]
    assert trajectories and all(str(t) in plots for t in trajectories)
    assert ".dvc_plots" not in plots and "/dvc_plots/" in (ROOT / ".gitignore").read_text().split()
    reports = {shlex.split(s.cmd)[2] for s in STAGES if s.cmd.startswith("diffslam report ")}
    assert reports == {p.stem for p in (ROOT / "notebooks").glob("*.ipynb")}
    assert not [s.addressing for s in STAGES if "papermill" in s.cmd or "nbconvert" in s.cmd]


def test_declared_metrics_are_the_small_headline_files():
    """`dvc metrics show` and `dvc exp show` print every key of every declared metrics file: only the
    numbers-only headlines are declared, one per table."""
    metrics = {Path(o.def_path) for s in STAGES for o in s.outs if o.metric}
    assert metrics and all(m.parent == Path("metrics/headline") for m in metrics)
    tables = {Path(o.def_path).stem for s in STAGES for o in s.outs if Path(o.def_path).parent == Path("tables")}
    assert {m.stem for m in metrics} <= tables


REPORT_COMMANDS = {"report", "headline", "trajectory-plots"}
"""The commands that only read result files and draw or summarise them: the one kind of stage that may depend on
`src/diffslam/reports`."""


def _is_report_stage(stage) -> bool:
    return all(argv[0] in REPORT_COMMANDS for argv in _diffslam_commands(stage.cmd))


@pytest.mark.parametrize("stage", [s for s in STAGES if not _is_report_stage(s)], ids=lambda s: s.addressing)
def test_no_training_or_evaluation_stage_depends_on_the_reports(stage):
    reports = (SRC / "diffslam" / "reports").resolve()
    deps = {d.def_path: Path(d.fs_path).resolve() for d in stage.deps}
    # a dep under the reports, or one that holds them (src/diffslam)
    under = [name for name, dep in deps.items() if _covered(dep, [reports]) or _covered(reports, [dep])]
    assert not under, f"{stage.addressing}: deps {under} cover src/diffslam/reports"


def _lineage(path: str | Path) -> set[str]:
    """The resolved path and every folder above it."""
    resolved = Path(path).resolve()
    return {str(p) for p in (resolved, *resolved.parents)}


def _stale_after_touching(path: Path) -> set[str]:
    """The stages `dvc status` would list after an edit of `path` alone, from the deps graph: those with a dep
    that covers `path`, then every stage with a dep that covers an output of a listed stage, or lies in one."""
    deps = {s.addressing: {str(Path(d.fs_path).resolve()) for d in s.deps} for s in STAGES}
    dep_lineage = {s.addressing: set().union(*(_lineage(d.fs_path) for d in s.deps)) for s in STAGES}
    outs = {s.addressing: {str(Path(o.fs_path).resolve()) for o in s.outs} for s in STAGES}
    stale = {name for name, paths in deps.items() if paths & _lineage(path)}
    todo = list(stale)
    while todo:
        produced = outs[todo.pop()]
        produced_lineage = set().union(*(_lineage(o) for o in produced))
        for name in deps:
            if name not in stale and (deps[name] & produced_lineage or produced & dep_lineage[name]):
                stale.add(name)
                todo.append(name)
    return stale


def test_a_report_only_edit_leaves_every_model_stage_unchanged():
    """Editing a plot (the README generator, a summary) re-runs report stages only (the equivalent of `dvc status`
    in a clone after touching `reports/plots.py`, computed from dvc.yaml's deps and outs: a clone holds none of
    the pipeline's outputs, so its own `dvc status` lists every stage)."""
    for module in ("plots.py", "readme.py", "summary.py"):
        stale = _stale_after_touching((SRC / "diffslam" / "reports" / module).resolve())
        assert stale, module
        models = sorted(s.addressing for s in STAGES if s.addressing in stale and not _is_report_stage(s))
        assert not models, f"an edit of reports/{module} re-runs {models}"


def test_code_deps_hash_the_sources_not_the_caches_running_them_leaves():
    """A stage's code dep is hashed without the interpreter's bytecode and numba's compiled kernels (both written to
    `__pycache__` beside the modules, numba's even where Python writes no bytecode): otherwise running any command
    changes every code dep's hash, and a fresh clone's `dvc status` lists every stage as changed."""
    from dvc.repo import Repo

    folders = sorted({Path(d.fs_path).resolve() for s in STAGES for d in s.deps
                      if Path(d.fs_path).resolve().is_dir() and _covered(Path(d.fs_path).resolve(), [SRC])})
    assert folders
    with Repo(str(ROOT)) as repo:
        ignored = repo.dvcignore.is_ignored_file
        for folder in folders:
            module = next(folder.glob("*.py"), folder / "module.py")
            cache = folder / "__pycache__"
            assert not ignored(str(module)), f"{module}: ignored by .dvcignore, so its edits re-run nothing"
            for name in (f"{module.stem}.cpython-311.pyc", f"{module.stem}.kernel-10.py311.nbi",
                         f"{module.stem}.kernel-10.py311.1.nbc"):
                assert ignored(str(cache / name)), f"{cache / name}: hashed into the stages' code deps"


def test_the_timing_files_are_written_by_the_training_stages_but_not_hashed_into_the_lock():
    """Each training stage passes `--timings` under metrics/timings/ (the epochs' wall times, out of the curves), and
    no stage declares them: a declared output's md5 goes into dvc.lock, which would change on every run."""
    timed = [s for s in STAGES if "--timings" in s.cmd]
    assert {s.addressing.split("@")[0] for s in timed} == {"train_gndnet", "train_ae", "dslr_pretrain", "train_dslr"}
    for stage in timed:
        words = shlex.split(stage.cmd.replace('"', " "))
        paths = [words[i + 1] for i, w in enumerate(words) if w == "--timings"]
        curves = [words[i + 1] for i, w in enumerate(words) if w == "--curves"]
        assert len(paths) == len(curves), f"{stage.addressing}: a training command without --timings"
        assert all(p.startswith("metrics/timings/") for p in paths), stage.addressing
    declared = [o.def_path for s in STAGES for o in [*s.outs, *s.deps] if "metrics/timings" in o.def_path]
    assert declared == []
