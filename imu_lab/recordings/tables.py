"""Reading delimited text: the CSV and TSV files that phones and loggers write.

Blank cells, bad rows, big files
--------------------------------
Files may be UTF-8 (with or without a byte-order mark), UTF-16 with its mark (a spreadsheet's
"Unicode text") or Latin-1; the separator (tab, semicolon or comma) and a decimal comma are
recognised from the lines. Text where a number should be is refused with its line. A clean
file is read in chunks by numpy's C reader, so memory follows the number of values, not the
size of the text.

An app's export (a zip of CSV files, or the folder it unpacks to) is read by
:func:`export_csvs`: a damaged zip, two files of one name, and a file that would unpack to
more than ``MAX_CSV_BYTES`` (checked from the zip's directory before anything is read) are
refused with a message naming the files.
"""

from __future__ import annotations

import codecs
import csv
import io
import itertools
import math
import os
import re
import struct
import warnings
import zipfile
import zlib
from pathlib import Path
from typing import TextIO

import numpy as np

from ..validate import IMULabError

SEPARATORS = ("\t", ";", ",")
NAME_UNIT = re.compile(r"^(.*?)\s*\(([^()]*)\)\s*$")


def as_path(path, what: str = "the loader") -> Path:
    """``path`` (text or a path-like object) as a Path (``~`` expanded), or a clear error for anything else."""
    if isinstance(path, (str, os.PathLike)) and str(os.fspath(path)).strip():
        return Path(path).expanduser()
    raise IMULabError(f"{what} needs the path of a file (text or a pathlib.Path), e.g. 'data/log.csv'; "
                      f"got {path!r}")


#: The most bytes one CSV file of a phone's export may unpack to: 256 MiB, about 4 million rows of a
#: phone app's 60-byte rows (over 2 hours at 500 Hz, more than a lesson uses). Checked from the zip's
#: directory (or the folder's file sizes) before anything is read, so that a damaged zip or a "zip bomb"
#: (a small zip of a huge file) cannot fill the memory.
MAX_CSV_BYTES = 256 << 20
#: The most bytes all CSV files of one export may unpack to together.
MAX_EXPORT_BYTES = 3 * MAX_CSV_BYTES

#: What a damaged zip raises in zipfile and zlib while its members are read.
ZIP_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, struct.error, OSError, EOFError, RuntimeError,
              NotImplementedError, OverflowError, ValueError, KeyError, IndexError)


def _too_big(source: str, name: str, size: int, total: bool = False) -> IMULabError:
    limit = MAX_EXPORT_BYTES if total else MAX_CSV_BYTES
    what = "its CSV files would unpack to" if total else f"{name} would unpack to"
    return IMULabError(
        f"{source}: {what} {size / 2**20:.0f} MiB, more than the {limit / 2**20:.0f} MiB "
        f"{'an export' if total else 'one file'} may hold here (about {limit / 60e6:.0f} million rows of 60 "
        "bytes, hours of logging at a phone's rates); the file is damaged or not an export of one session. "
        "Record shorter sessions, or export them in parts"
    )


def export_csvs(path: Path, app: str) -> list[tuple[str, bytes]]:
    """The CSV files of an app's export, a zip or the folder it unpacks to, as (name inside it, bytes).

    Skips macOS's ``._`` and ``__MACOSX/`` copies. Refuses, naming the files: a damaged zip, a
    file that would unpack to more than ``MAX_CSV_BYTES`` (``MAX_EXPORT_BYTES`` for all of them),
    and two CSV files with one name (a zip with a repeated member, or one file name in two
    folders: two exports in one zip), since which one is meant cannot be told.
    """
    def wanted(name: str) -> bool:
        parts = Path(name).parts
        return (bool(parts) and parts[-1].lower().endswith(".csv") and not parts[-1].startswith("._")
                and "__MACOSX" not in parts)

    again = f"export it again from {app}"
    if path.is_dir():
        found = [(f, str(f.relative_to(path)), f.stat().st_size) for f in sorted(path.rglob("*.csv"))
                 if f.is_file() and wanted(str(f.relative_to(path)))]
        _same_names(path, [(n, s) for _, n, s in found], app)
        return [(name, f.read_bytes()) for f, name, _ in found]
    if not zipfile.is_zipfile(path):
        raise IMULabError(f"{path} is neither a folder nor a zip file; give the zip {app} exported "
                          "(or the folder it unpacks to)")
    try:
        with zipfile.ZipFile(path) as z:
            infos = [i for i in z.infolist() if not i.is_dir() and wanted(i.filename)]
            _same_names(path, [(i.filename, i.file_size) for i in infos], app)
            out = []
            for info in infos:
                with z.open(info) as f:
                    raw = f.read(MAX_CSV_BYTES + 1)  # never more than the limit, whatever the directory says
                if len(raw) > MAX_CSV_BYTES:
                    raise _too_big(path.name, info.filename, len(raw))
                out.append((info.filename, raw))
            return out
    except IMULabError:
        raise
    except ZIP_ERRORS as e:
        raise IMULabError(f"{path.name} is a damaged zip file ({type(e).__name__}: {e}); {again}") from e


def _same_names(path: Path, files: list[tuple[str, int]], app: str) -> None:
    """Refuse a repeated CSV file name and sizes above the limits (``files``: (name inside, bytes))."""
    by_name: dict[str, list[str]] = {}
    for name, _ in files:
        by_name.setdefault(Path(name).name.lower(), []).append(name)
    for names in by_name.values():
        if len(names) > 1:
            where = ("one name twice in the zip's directory" if len(set(names)) == 1
                     else "in different folders: two exports put together?")
            raise IMULabError(
                f"{path.name} holds {len(names)} files named {Path(names[0]).name} ({', '.join(names)}; {where}); "
                f"which one is meant cannot be told. Give one export of {app}: unpack it and load the folder of "
                "the one you mean, or zip that folder alone"
            )
    for name, size in files:
        if size > MAX_CSV_BYTES:
            raise _too_big(path.name, name, size)
    total = sum(size for _, size in files)
    if total > MAX_EXPORT_BYTES:
        raise _too_big(path.name, "", total, total=True)


def decode(raw: bytes) -> str:
    """Bytes as text: UTF-16 when it starts with its byte-order mark, else UTF-8 (a BOM is skipped), else Latin-1."""
    if raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        return raw.decode("utf-16", errors="replace")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.removeprefix(codecs.BOM_UTF8).decode("latin-1")


def text_stream(raw: bytes) -> TextIO:
    """Bytes as a text stream (encoding judged from the first 64 KiB as in :func:`decode`), without a copy of
    the text: :func:`read_table` reads it a line at a time, so a large file costs its bytes, not 5 times them."""
    start = raw[: 1 << 16]
    if start.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        encoding = "utf-16"
    else:
        try:
            codecs.getincrementaldecoder("utf-8")().decode(start, final=len(raw) <= len(start))
            encoding = "utf-8-sig"
        except UnicodeDecodeError:
            encoding = "latin-1"
    return io.TextIOWrapper(io.BytesIO(raw), encoding=encoding, errors="replace", newline=None)


def _encoding(path: Path) -> str:
    """The encoding of a file, judged from its first 64 KiB as in :func:`decode`."""
    with path.open("rb") as f:
        start = f.read(1 << 16)
    if start.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        return "utf-16"
    try:
        codecs.getincrementaldecoder("utf-8")().decode(start, final=False)
    except UnicodeDecodeError:
        return "latin-1"
    return "utf-8-sig"


def split_fields(line: str, sep: str) -> list[str]:
    try:
        row = next(csv.reader([line], delimiter=sep, quotechar='"'), [])
    except csv.Error as e:
        raise IMULabError(f"cannot split the line {line[:60]!r}: {e}") from e
    return [f.strip() for f in row]


def _guess_separator(lines: list[str], source: str) -> str:
    sample = lines[:20]
    for sep in SEPARATORS:
        counts = [len(split_fields(ln, sep)) for ln in sample]
        if counts[0] >= 2 and counts.count(counts[0]) >= 0.8 * len(counts):
            return sep
    raise IMULabError(
        f"{source}: cannot tell the column separator: the first lines do not split into the same number "
        "(2 or more) of columns on a tab, a semicolon or a comma. Numbers with a decimal comma need a tab or a "
        "semicolon between the columns: save the file again that way (in a spreadsheet: CSV with ';')"
    )


def _is_number(field: str) -> bool:
    try:
        float(field.replace(",", "."))
    except ValueError:
        return False
    return True


def _is_data(line: str) -> bool:
    """A line holds data unless it is blank or a ``#`` comment."""
    return bool(line.strip()) and not line.lstrip().startswith("#")


def read_table(text: str | TextIO | Path, source: str = "the file") -> tuple[list[str] | None, np.ndarray]:
    """Split delimited text into a header (or None) and a float array (rows, columns).

    The separator (tab, semicolon or comma) is found from the first lines; with a tab or
    semicolon, decimal commas are read too. Blank lines and lines starting with ``#`` are
    skipped; empty fields and ``NaN`` are NaN. The header is the first line if it is not
    all numbers. ``text`` is the text, an open text stream, or the path of a file. A
    clean file is read by numpy's C reader (``numpy.loadtxt``) a chunk at a time, so a
    large file costs about the memory of its numbers (8 bytes each), not of its text;
    anything else (empty fields, decimal commas, a line that is not numbers) is read line
    by line, which names the first bad line.
    """
    if isinstance(text, Path):
        encoding = _encoding(text)
        with text.open(encoding=encoding, errors="replace", newline=None) as stream:
            return _read_table(stream, source, text, encoding)
    return _read_table(io.StringIO(text, newline=None) if isinstance(text, str) else text, source)


def _read_table(stream: TextIO, source: str, path: Path | None = None, encoding: str | None = None):
    """:func:`read_table` on a stream (of the file at ``path``, in ``encoding``, if given)."""
    seekable = stream.seekable()
    # The first lines are read with readline(), so that the stream can still tell() where the body starts.
    head, lineno, starts = [], 0, []
    while len(head) < 51:
        pos = stream.tell() if seekable else None
        line = stream.readline()
        if not line:
            break
        lineno += 1
        line = line.rstrip("\r\n")
        if _is_data(line):
            head.append((lineno, line))
            starts.append(pos)
    if not head:
        raise IMULabError(f"{source} is empty (no lines of data)")
    sep = _guess_separator([ln for _, ln in head[:20]], source)
    first = split_fields(head[0][1], sep)
    header = None if all(_is_number(f) for f in first) else first
    k0 = 1 if header is not None else 0
    if len(head) == k0:
        raise IMULabError(f"{source} has a header but no rows of data")
    width = len(first)
    decimal_comma = sep != "," and any("," in ln for _, ln in head[k0:])
    if seekable and not decimal_comma:
        # numpy's C reader: fast, and it accepts no field that float() refuses. Given a file name it
        # reads the file a chunk at a time (given a stream, a line at a time).
        stream.seek(starts[k0])
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out = np.loadtxt(stream if path is None else str(path), delimiter=sep, quotechar='"',
                                 comments=None, ndmin=2, dtype=float,
                                 skiprows=0 if path is None else head[k0][0] - 1, encoding=encoding)
            first_row = [float(f) for f in split_fields(head[k0][1], sep)]  # a check that the body starts there
            if out.shape[0] and out.shape[1] == width and np.array_equal(out[0], first_row, equal_nan=True):
                return header, out
        except (ValueError, TypeError):
            pass
    if seekable:
        stream.seek(starts[k0])
        lines = ((i, ln.rstrip("\r\n")) for i, ln in enumerate(stream, start=head[k0][0]))
    else:
        lines = itertools.chain(head[k0:], ((i, ln.rstrip("\r\n")) for i, ln in enumerate(stream, start=lineno + 1)))
    body = ((i, ln) for i, ln in lines if _is_data(ln))
    blocks = []
    while block := list(itertools.islice(body, _BLOCK_LINES)):
        blocks.append(_parse_block(block, sep, width, decimal_comma, source))
    return header, blocks[0] if len(blocks) == 1 else np.concatenate(blocks)


#: Lines parsed at a time on the line-by-line path: memory holds one block of text, never a whole file.
_BLOCK_LINES = 1 << 16


def _blank_field(sep: str) -> re.Pattern:
    """An empty field (spaces allowed) between separators ``sep``."""
    spaces = "[ ]*" if sep == "\t" else "[ \t]*"
    return re.compile(f"(?:^|(?<={re.escape(sep)})){spaces}(?={re.escape(sep)}|$)")


_BLANK_FIELD = {sep: _blank_field(sep) for sep in SEPARATORS}


def _parse_block(block: list[tuple[int, str]], sep: str, width: int, decimal_comma: bool, source: str) -> np.ndarray:
    """The numbers of a block of lines, (lines, width); empty fields are NaN."""
    blank = _BLANK_FIELD[sep]
    text = [blank.sub("nan", ln.replace(",", ".") if decimal_comma else ln) for _, ln in block]
    try:  # numpy's C reader on the block
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = np.loadtxt(text, delimiter=sep, quotechar='"', comments=None, ndmin=2, dtype=float)
        if out.shape == (len(block), width):
            return out
    except (ValueError, TypeError):
        pass
    # field by field, to name the first field that is not a number
    out = np.empty((len(block), width))
    for k, (lineno, line) in enumerate(block):
        fields = split_fields(line, sep)
        if len(fields) != width:
            raise IMULabError(
                f"{source}, line {lineno}: {len(fields)} fields where the first line has {width}; "
                "is the file cut off or edited?"
            )
        for j, f in enumerate(fields):
            if f == "":
                out[k, j] = math.nan
                continue
            try:
                out[k, j] = float(f.replace(",", ".") if decimal_comma else f)
            except ValueError:
                raise IMULabError(f"{source}, line {lineno}, column {j + 1}: {f[:40]!r} is not a number") from None
    return out


def write_export(path: Path, files: dict[str, str]) -> Path:
    """Write an export's text files ``{name: text}`` as a zip (``path`` ending in .zip) or into the folder ``path``."""
    if path.suffix.lower() == ".zip":
        path.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
            for fname, text in files.items():
                z.writestr(fname, text.encode("utf-8"))
    else:
        for fname, text in files.items():
            (path / fname).parent.mkdir(parents=True, exist_ok=True)
            (path / fname).write_bytes(text.encode("utf-8"))
    return path
