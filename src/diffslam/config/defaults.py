"""`params.yaml` written from the params models: the defaults are written once, in the models' fields.

`render(model)` lays out every section and key of `model` (the whole file's model,
`diffslam.experiments.catalogue.Params`, passed in by the caller so that this core module imports no experiment) in
the models' field order, each at its default, with a one-line comment: a key's is its `Field(description=...)`; a
section's is the description of the field holding it, else the first sentence of its class's docstring. A comment
longer than `MAX_COMMENT` characters is an error, so the file stays one line a key; the measurements behind the
defaults are in docs/parameters.md.

The layout is that of the profiles (`diffslam.profiles`, which rewrite the file in place with the same
round-trip YAML, `round_trip_yaml`, and the same styling, `styled`): sections as block mappings, lists of
scalars inline. The values are the models' JSON dump, so ints stay ints, floats floats and tuples lists: DVC's
params tracking reads the same values as `load_params` does.
"""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo
from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq

from diffslam.config.base import Section

HEADER = """\
Parameters of the whole pipeline, one section per concern (DVC tracks each stage's section).
Written by `diffslam params defaults` from the params models (their defaults; each comment a field's
description): change a default there, then rewrite this file. Profiles (`diffslam profile apply`, README
"Profiles") set keys in place; every key is validated, an unknown key is an error. The measurements behind
the defaults: docs/parameters.md."""
"""The file's opening comment."""
COMMENT_COLUMN = 30
"""Column of the key comments (a longer line puts its comment one space after the value)."""
MAX_COMMENT = 100
"""Longest comment, characters: a description longer than this belongs in docs/parameters.md."""


def round_trip_yaml() -> YAML:
    """ruamel's round-trip YAML in params.yaml's style (width 120, mappings indented 2, `null` written out)."""
    yaml = YAML()
    yaml.preserve_quotes = True
    yaml.width = 120
    yaml.indent(mapping=2, sequence=4, offset=2)
    yaml.representer.add_representer(type(None), lambda rep, _: rep.represent_scalar("tag:yaml.org,2002:null", "null"))
    return yaml


def styled(value: Any) -> Any:
    """Plain values -> ruamel containers in params.yaml's style: lists of scalars inline (`[0, 1, 2]`)."""
    if isinstance(value, dict):
        out = CommentedMap()
        for k, v in value.items():
            out[k] = styled(v)
        return out
    if isinstance(value, list):
        seq = CommentedSeq(styled(v) for v in value)
        if not any(isinstance(v, dict | list) for v in value):
            seq.fa.set_flow_style()
        return seq
    return value


def section_type(field: FieldInfo | None) -> type[Section] | None:
    """The Section type of a field when the field is itself a params section, else None."""
    annotation = getattr(field, "annotation", None)
    return annotation if isinstance(annotation, type) and issubclass(annotation, Section) else None


def _first_sentence(doc: str | None) -> str | None:
    """A docstring's first sentence (its first paragraph up to '. '), without the final period, its first word
    in lower case when it is a plain word (`The` -> `the`; `GndNet`, `DSLR's`, `L_model` kept)."""
    if not doc:
        return None
    paragraph = " ".join(doc.strip().split("\n\n")[0].split())
    sentence = re.split(r"(?<=[^.])\. ", paragraph, maxsplit=1)[0].removesuffix(".")
    word = sentence.split(" ", 1)[0]
    plain = word[1:].isalpha() and word[1:].islower()
    return sentence[0].lower() + sentence[1:] if plain else sentence


def comment_of(field: FieldInfo, key: str) -> str | None:
    """The one-line comment of `key`: its description, for a section else its class's first sentence."""
    section = section_type(field)
    text = field.description or (_first_sentence(section.__doc__) if section is not None else None)
    if text is None:
        return None
    text = " ".join(text.split())
    if len(text) > MAX_COMMENT:
        raise ValueError(f"{key}: its comment has {len(text)} characters, more than {MAX_COMMENT} (move the "
                         f"details to docs/parameters.md): {text!r}")
    return text


def _document(model: type[BaseModel], values: dict, where: str) -> CommentedMap:
    """`values` (a dump of `model`) as a commented map: sections nested, other values `styled`."""
    out = CommentedMap()
    for name, field in model.model_fields.items():
        key = f"{where}{name}"
        section = section_type(field)
        out[name] = _document(section, values[name], f"{key}.") if section is not None else styled(values[name])
        comment = comment_of(field, key)
        if comment is not None:
            out.yaml_add_eol_comment(f"# {comment}", name, column=COMMENT_COLUMN)
    return out


def render(model: type[Section]) -> str:
    """The text of the parameter file of `model` at its defaults, with its comments."""
    document = _document(model, model().model_dump(mode="json"), "")
    document.yaml_set_start_comment(HEADER)
    stream = io.StringIO()
    round_trip_yaml().dump(document, stream)
    return stream.getvalue()


def is_current(model: type[Section], path: str | Path) -> bool:
    """Whether the file at `path` is exactly what `render(model)` writes."""
    path = Path(path)
    return path.is_file() and path.read_text() == render(model)
