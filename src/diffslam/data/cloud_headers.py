"""Checks of a `.ply` or `.pcd` file's header against its body, before Open3D reads the points.

Open3D trusts the header: a PLY whose header announces 10 vertices but holds 1 is read as 10 points, 9 of
them uninitialised memory. These checks parse the header (PLY: `element`/`property` lines; PCD: `FIELDS`,
`SIZE`, `COUNT`, `POINTS`, `DATA`), compute the bytes or lines the announced points need and raise a
`DataError` naming the file when the body is shorter, so a truncated or malformed file is never read.
They return the announced number of points, which the reader compares with what Open3D returns.
"""

from __future__ import annotations

from pathlib import Path

from diffslam.errors import DataError

MAX_HEADER_BYTES = 1 << 16
PLY_SIZES = {"char": 1, "int8": 1, "uchar": 1, "uint8": 1, "short": 2, "int16": 2, "ushort": 2, "uint16": 2,
             "int": 4, "int32": 4, "uint": 4, "uint32": 4, "float": 4, "float32": 4, "double": 8, "float64": 8}


def _header(path: Path, magic: bytes, last: bytes) -> tuple[list[str], bytes]:
    """(header lines up to and including the one starting with `last`, body bytes)."""
    data = path.read_bytes()
    if not data.startswith(magic):
        raise DataError(f"{path}: not a {path.suffix} file (does not start with {magic.decode()!r})")
    lines, pos = [], 0
    while pos < min(len(data), MAX_HEADER_BYTES):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        try:
            line = data[pos:end].decode("ascii").strip()
        except UnicodeDecodeError:
            raise DataError(f"{path}: header line {len(lines) + 1} is not ASCII text") from None
        lines.append(line)
        pos = end + 1
        if line.split(" ", 1)[0].encode() == last:
            return lines, data[pos:]
    raise DataError(f"{path}: header has no '{last.decode()}' line within {MAX_HEADER_BYTES} bytes")


def _count(value: str, path: Path, line: int, what: str) -> int:
    try:
        count = int(value)
    except ValueError:
        count = -1
    if count < 0:
        raise DataError(f"{path}: header line {line}: {what} '{value}' is not a count")
    return count


def _check_ascii_rows(path: Path, body: bytes, skip: int, rows: int, tokens: int | None, what: str) -> None:
    """`DataError` unless the body holds, after `skip` data lines, `rows` lines of `tokens` numbers each (any
    count where None): a cut or garbled line would otherwise be read as zeros."""
    lines = [line for line in body.split(b"\n") if line.strip()]
    if len(lines) < skip + rows:
        raise DataError(f"{path}: truncated {path.suffix}: the header announces {rows} {what}, the file has "
                        f"{max(len(lines) - skip, 0)} data lines")
    for index, line in enumerate(lines[skip:skip + rows]):
        words = line.split()
        try:
            [float(w) for w in words]
        except ValueError:
            raise DataError(f"{path}: data line {skip + index + 1}: not numbers") from None
        if tokens is not None and len(words) != tokens:
            raise DataError(f"{path}: data line {skip + index + 1}: {len(words)} numbers, the header announces "
                            f"{tokens}")


def ply_vertex_count(path: Path) -> int:
    """The vertex count of a PLY file whose body holds every vertex it announces; `DataError` otherwise."""
    lines, body = _header(path, b"ply", b"end_header")
    fmt = None
    elements: list[list] = []  # [name, count, record bytes or None where a list property makes it vary]
    for number, line in enumerate(lines[1:-1], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) == 3:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            elements.append([words[1], _count(words[2], path, number, "element count"), 0, set()])
        elif words[0] == "property" and elements and len(words) >= 3:
            element = elements[-1]
            if words[1] == "list":
                element[2] = None
            elif words[1] in PLY_SIZES and len(words) == 3:
                element[2] = None if element[2] is None else element[2] + PLY_SIZES[words[1]]
                element[3].add(words[2])
            else:
                raise DataError(f"{path}: header line {number}: unknown property type in '{line}'")
        else:
            raise DataError(f"{path}: header line {number}: cannot parse '{line}'")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise DataError(f"{path}: PLY header has no valid 'format' line (ascii, binary_little_endian, ...)")
    names = [e[0] for e in elements]
    if "vertex" not in names:
        raise DataError(f"{path}: PLY header declares no 'element vertex'")
    upto = elements[: names.index("vertex") + 1]
    vertex = upto[-1]
    if vertex[1] == 0:
        return 0
    if not {"x", "y", "z"} <= vertex[3]:
        raise DataError(f"{path}: PLY vertices have no x, y, z properties")
    if fmt == "ascii":
        _check_ascii_rows(path, body, sum(e[1] for e in upto[:-1]), vertex[1],
                          None if vertex[2] is None else len(vertex[3]), "vertices")
    elif all(e[2] is not None for e in upto):
        needed = sum(e[1] * e[2] for e in upto)
        if len(body) < needed:
            raise DataError(f"{path}: truncated .ply: the header announces {vertex[1]} vertices ({needed} bytes), "
                            f"the file holds {len(body)} bytes of data")
    return vertex[1]


def pcd_point_count(path: Path) -> int:
    """The point count of a PCD file whose body holds every point it announces; `DataError` otherwise."""
    lines, body = _header(path, b"", b"DATA")
    fields: dict[str, list[str]] = {}
    for line in lines:
        words = line.split()
        if words and not words[0].startswith("#"):
            fields[words[0].upper()] = words[1:]
    names, sizes = fields.get("FIELDS", []), fields.get("SIZE", [])
    counts = fields.get("COUNT", ["1"] * len(names))
    if not {"x", "y", "z"} <= set(names):
        raise DataError(f"{path}: PCD header has no FIELDS x y z")
    if not (len(sizes) == len(counts) == len(names) == len(fields.get("TYPE", []))):
        raise DataError(f"{path}: PCD header's FIELDS, SIZE, TYPE and COUNT differ in length")
    if "POINTS" in fields:
        points = _count((fields["POINTS"] or [""])[0], path, 0, "POINTS")
    else:
        points = _count((fields.get("WIDTH") or [""])[0], path, 0, "WIDTH") * _count(
            (fields.get("HEIGHT") or ["1"])[0], path, 0, "HEIGHT")
    record = sum(_count(s, path, 0, "SIZE") * _count(c, path, 0, "COUNT") for s, c in zip(sizes, counts, strict=True))
    data = (fields["DATA"] or [""])[0]
    if data == "ascii":
        _check_ascii_rows(path, body, 0, points, sum(_count(c, path, 0, "COUNT") for c in counts), "points")
    elif data == "binary":
        if len(body) < points * record:
            raise DataError(f"{path}: truncated .pcd: the header announces {points} points ({points * record} "
                            f"bytes), the file holds {len(body)} bytes of data")
    elif data == "binary_compressed":
        compressed = int.from_bytes(body[:4], "little") if len(body) >= 8 else -1
        raw = int.from_bytes(body[4:8], "little") if len(body) >= 8 else -1
        if compressed < 0 or compressed > len(body) - 8 or raw != points * record:
            raise DataError(f"{path}: truncated or corrupt compressed .pcd (the header announces {points} points)")
    else:
        raise DataError(f"{path}: PCD DATA '{data}' is not ascii, binary or binary_compressed")
    return points
