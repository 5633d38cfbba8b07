"""Checks of a `.ply` or `.pcd` file's header against its body, before Open3D reads the points.

Open3D trusts the header: a PLY whose header announces 10 vertices but holds 1 is read as 10 points, 9 of
them uninitialised memory (with a `list` property too: Open3D logs "Read PLY failed" and returns garbage).
These checks parse the header (PLY: `element`/`property` lines; PCD: `FIELDS`, `SIZE`, `COUNT`, `POINTS`,
`WIDTH`, `HEIGHT`, `DATA`) from at most its first `MAX_HEADER_BYTES`, refuse more points than the caller's
maximum, compute the bytes or lines the announced points need (walking the records where a list property
makes their size vary) and raise a `DataError` naming the file when the body is shorter, so a truncated,
malformed or oversized file is never read whole. They return the announced number of points, which the
reader compares with what Open3D returns.
"""

from __future__ import annotations

from pathlib import Path

from diffslam.errors import DataError

MAX_HEADER_BYTES = 1 << 16
MAX_LINE_BYTES = 1 << 16
"""Longest header or ASCII data line read: a longer one is refused rather than read whole into memory."""
MAX_POINTS_ENV = "DIFFSLAM_MAX_SCAN_POINTS"
"""Environment variable that overrides the largest scan read (`diffslam.data.scan_io.max_points`)."""
SIGNED = {"char", "int8", "short", "int16", "int", "int32"}
PLY_SIZES = {"char": 1, "int8": 1, "uchar": 1, "uint8": 1, "short": 2, "int16": 2, "ushort": 2, "uint16": 2,
             "int": 4, "int32": 4, "uint": 4, "uint32": 4, "float": 4, "float32": 4, "double": 8, "float64": 8}


def _header(path: Path, magic: bytes, last: bytes) -> tuple[list[str], int]:
    """(header lines up to and including the one starting with `last`, the body's byte offset). Only the first
    `MAX_HEADER_BYTES` are read: a header line that runs past them (a 2 GB file without a newline) is refused
    unread."""
    with open(path, "rb") as fh:
        data = fh.read(MAX_HEADER_BYTES)
    if not data.startswith(magic):
        raise DataError(f"{path}: not a {path.suffix} file (does not start with {magic.decode()!r})")
    lines, pos = [], 0
    while pos < len(data):
        end = data.find(b"\n", pos)
        if end < 0:
            break
        try:
            line = data[pos:end].decode("ascii").strip()
        except UnicodeDecodeError:
            raise DataError(f"{path}: header line {len(lines) + 1} is not ASCII text") from None
        lines.append(line)
        pos = end + 1
        if line.split(" ", 1)[0].encode() == last:
            return lines, pos
    raise DataError(f"{path}: header has no '{last.decode()}' line within {MAX_HEADER_BYTES} bytes")


def _check_count(path: Path, count: int, what: str, max_points: int) -> None:
    if count > max_points:
        raise DataError(f"{path}: the header announces {count} {what}, more than the maximum of {max_points} "
                        f"(raise it with {MAX_POINTS_ENV} if the scan is genuine)")


def _count(value: str, path: Path, line: int, what: str) -> int:
    try:
        count = int(value)
    except ValueError:
        count = -1
    if count < 0:
        raise DataError(f"{path}: header line {line}: {what} '{value}' is not a count")
    return count


def _check_ascii_rows(path: Path, offset: int, skip: int, rows: int, tokens: int | None, what: str) -> None:
    """`DataError` unless the body at `offset` holds, after `skip` data lines, `rows` lines of `tokens` numbers each
    (any count where None): a cut or garbled line would otherwise be read as zeros. Reads line by line, each at
    most `MAX_LINE_BYTES`, and stops at the last line needed."""
    found = 0
    with open(path, "rb") as fh:
        fh.seek(offset)
        while found < skip + rows:
            line = fh.readline(MAX_LINE_BYTES + 1)
            if not line:
                raise DataError(f"{path}: truncated {path.suffix}: the header announces {rows} {what}, the file has "
                                f"{max(found - skip, 0)} data lines")
            if len(line) > MAX_LINE_BYTES:
                raise DataError(f"{path}: data line {found + 1} is longer than {MAX_LINE_BYTES} bytes")
            if not line.strip():
                continue
            found += 1
            if found <= skip:
                continue
            words = line.split()
            try:
                [float(w) for w in words]
            except ValueError:
                raise DataError(f"{path}: data line {found}: not numbers") from None
            if tokens is not None and len(words) != tokens:
                raise DataError(f"{path}: data line {found}: {len(words)} numbers, the header announces {tokens}")


def _binary_extent(path: Path, offset: int, elements: list[list], little: bool) -> int:
    """Bytes of the binary PLY body that `elements` (in file order) occupy, walked record by record where a list
    property makes the record size vary; `DataError` when the file ends inside them."""
    size = path.stat().st_size - offset
    total = 0
    with open(path, "rb") as fh:
        for name, count, record, _, props in elements:
            if record is not None:
                total += count * record
                continue
            for index in range(count):
                for prop in props:
                    if prop[0] == "list":
                        fh.seek(offset + total)
                        raw = fh.read(PLY_SIZES[prop[1]])
                        if len(raw) < PLY_SIZES[prop[1]]:
                            raise DataError(f"{path}: truncated .ply: the file ends in {name} {index} of {count}")
                        items = int.from_bytes(raw, "little" if little else "big", signed=prop[1] in SIGNED)
                        if items < 0:
                            raise DataError(f"{path}: {name} {index}: negative list length {items}")
                        total += PLY_SIZES[prop[1]] + items * PLY_SIZES[prop[2]]
                    else:
                        total += PLY_SIZES[prop[1]]
                if total > size:
                    raise DataError(f"{path}: truncated .ply: the file ends in {name} {index} of {count}")
    if total > size:
        raise DataError(f"{path}: truncated .ply: the header announces {total} bytes of data, the file holds {size}")
    return total


def ply_vertex_count(path: Path, max_points: int) -> int:
    """The vertex count of a PLY file whose body holds every vertex it announces (at most `max_points`);
    `DataError` otherwise."""
    lines, offset = _header(path, b"ply", b"end_header")
    fmt = None
    elements: list[list] = []  # [name, count, record bytes or None where a list property makes it vary, names,
    # properties as (type,) or ("list", count type, item type)]
    for number, line in enumerate(lines[1:-1], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) == 3:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            elements.append([words[1], _count(words[2], path, number, "element count"), 0, set(), []])
        elif words[0] == "property" and elements and len(words) >= 3:
            element = elements[-1]
            if words[1] == "list" and len(words) == 5 and words[2] in PLY_SIZES and words[3] in PLY_SIZES:
                element[2] = None
                element[4].append(("list", words[2], words[3]))
            elif words[1] in PLY_SIZES and len(words) == 3:
                element[2] = None if element[2] is None else element[2] + PLY_SIZES[words[1]]
                element[3].add(words[2])
                element[4].append(("scalar", words[1]))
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
    _check_count(path, vertex[1], "vertices", max_points)
    if vertex[1] == 0:
        return 0
    if not {"x", "y", "z"} <= vertex[3]:
        raise DataError(f"{path}: PLY vertices have no x, y, z properties")
    if fmt == "ascii":
        _check_ascii_rows(path, offset, sum(e[1] for e in upto[:-1]), vertex[1],
                          None if vertex[2] is None else len(vertex[3]), "vertices")
    elif all(e[2] is not None for e in upto):
        needed, size = sum(e[1] * e[2] for e in upto), path.stat().st_size - offset
        if size < needed:
            raise DataError(f"{path}: truncated .ply: the header announces {vertex[1]} vertices ({needed} bytes), "
                            f"the file holds {size} bytes of data")
    else:
        _binary_extent(path, offset, upto, fmt == "binary_little_endian")
    return vertex[1]


def pcd_point_count(path: Path, max_points: int) -> int:
    """The point count of a PCD file whose body holds every point it announces (at most `max_points`, POINTS
    equal to WIDTH x HEIGHT); `DataError` otherwise."""
    lines, offset = _header(path, b"", b"DATA")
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
    organised = None
    if "WIDTH" in fields:
        organised = _count((fields["WIDTH"] or [""])[0], path, 0, "WIDTH") * _count(
            (fields.get("HEIGHT") or ["1"])[0], path, 0, "HEIGHT")
    points = _count((fields["POINTS"] or [""])[0], path, 0, "POINTS") if "POINTS" in fields else organised
    if points is None:
        raise DataError(f"{path}: PCD header has neither POINTS nor WIDTH")
    if organised is not None and points != organised:
        raise DataError(f"{path}: PCD header's POINTS {points} is not WIDTH x HEIGHT = {organised}")
    _check_count(path, points, "points", max_points)
    record = sum(_count(s, path, 0, "SIZE") * _count(c, path, 0, "COUNT") for s, c in zip(sizes, counts, strict=True))
    data = (fields["DATA"] or [""])[0]
    size = path.stat().st_size - offset
    if data == "ascii":
        _check_ascii_rows(path, offset, 0, points, sum(_count(c, path, 0, "COUNT") for c in counts), "points")
    elif data == "binary":
        if size < points * record:
            raise DataError(f"{path}: truncated .pcd: the header announces {points} points ({points * record} "
                            f"bytes), the file holds {size} bytes of data")
    elif data == "binary_compressed":
        with open(path, "rb") as fh:
            fh.seek(offset)
            sizes_raw = fh.read(8)
        compressed = int.from_bytes(sizes_raw[:4], "little") if len(sizes_raw) == 8 else -1
        raw = int.from_bytes(sizes_raw[4:8], "little") if len(sizes_raw) == 8 else -1
        if compressed < 0 or compressed > size - 8 or raw != points * record:
            raise DataError(f"{path}: truncated or corrupt compressed .pcd (the header announces {points} points)")
    else:
        raise DataError(f"{path}: PCD DATA '{data}' is not ascii, binary or binary_compressed")
    return points
