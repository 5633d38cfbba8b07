"""Reading a parameter file's YAML: the one reader of `params.yaml` and the profiles, for every command.

Besides PyYAML's safe loader, it refuses what would make a careless or hostile file hang a command or crash it
with a traceback, before anything is built from it:
- a key given twice in one mapping (plain PyYAML keeps the last silently);
- a key that is a list or a mapping (`? [cpu_isa]`: Python cannot hash it);
- aliases that expand to more than `MAX_NODES` nodes (a "billion laughs": a few lines whose aliases of aliases
  expand to 10^9 items) or that refer to themselves. The expanded size is counted on the composed node graph,
  each node once, so the count itself takes time linear in the file.

It imports only the standard library and PyYAML: the CPU pin (`diffslam.cpu_pin`) reads the file with it before
numpy or torch load.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from diffslam.errors import ParamsError
from diffslam.inputs import mark_input

MAX_NODES = 100_000
"""Most YAML nodes a parameter file may expand to, aliases expanded; params.yaml expands to some 900."""


def _expanded_size(root: yaml.Node, name: str) -> int:
    """The number of nodes `root` stands for with every alias expanded (a shared node counted at each use)."""
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        key = id(node)
        if key in sizes:
            continue
        children = ([n for pair in node.value for n in pair] if isinstance(node, yaml.MappingNode)
                    else node.value if isinstance(node, yaml.SequenceNode) else [])
        if children_done:
            open_nodes.discard(key)
            sizes[key] = min(1 + sum(sizes[id(child)] for child in children), MAX_NODES + 1)
            continue
        if key in open_nodes:
            raise ParamsError(f"{name}: line {node.start_mark.line + 1}: an alias refers to the node that holds it "
                              "(a recursive structure)")
        open_nodes.add(key)
        stack.append((node, True))
        stack.extend((child, False) for child in children if id(child) not in sizes)
    return sizes[id(root)]


class _ParamsLoader(yaml.SafeLoader):
    """PyYAML's safe loader refusing a key given twice in one mapping and a key that is not a scalar."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[object, int] = {}
        for key_node, _ in node.value:
            line = key_node.start_mark.line + 1
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *defaults`: PyYAML merges it below
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
                raise ParamsError(f"{key_node.start_mark.name}: line {line}: a key must be a plain name, not a {kind}")
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise ParamsError(f"{key_node.start_mark.name}: line {line}: duplicate key '{key}' (first given on "
                                  f"line {seen[key]})")
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping; a `ParamsError` naming the file when it is missing, not UTF-8 text, not valid YAML,
    holds a key twice in one mapping or a key that is a list or mapping, expands past `MAX_NODES` nodes, or is
    not a mapping."""
    path = Path(path)
    if not path.is_file():
        raise ParamsError(f"{path}: no such parameter file")
    mark_input(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ParamsError(f"{path}: not UTF-8 text (byte {err.start}: {err.reason})") from None
    try:
        loader = _ParamsLoader(text)
        loader.name = str(path)
        try:
            node = loader.get_single_node()
            if node is not None and _expanded_size(node, str(path)) > MAX_NODES:
                raise ParamsError(f"{path}: its aliases expand to more than {MAX_NODES} values (the project's "
                                  "params.yaml: some 900)")
            values = (loader.construct_document(node) if node is not None else None) or {}
        finally:
            loader.dispose()
    except yaml.YAMLError as err:
        raise ParamsError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(values, dict):
        raise ParamsError(f"{path}: expected a mapping of sections at the top level")
    return values
