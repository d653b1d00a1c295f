"""Text tables: comma, semicolon or tab separated, found from the first lines only.

The layout (encoding, delimiter, decimal mark, header line, unit rows under the
header) is sniffed from the first 64 KiB; the whole file is then read by pandas'
C parser in one pass, so a plain CSV stays fast. A small table of plain numbers is
read without pandas (``_plain_text``), into the same columns.
"""

from __future__ import annotations

import codecs
import csv
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import _limits
from .._errors import DataError
from ._missing import is_missing_token
from ._plain_text import plain_columns
from ._size import check_text_size
from ._table import NumericTable, RawTable

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["TextLayout", "read_text_table", "sniff_text"]

SNIFF_BYTES = 65536
SNIFF_LINES = 64
#: Delimiters tried, in order of preference when several fit equally well.
DELIMITERS = ("\t", ";", ",")
_DELIM_NAMES = {"\t": "tab", ";": "semicolon", ",": "comma", " ": "space", "|": "bar"}

_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")
_DATE = re.compile(r"^\d{1,4}[-/.]\d{1,2}[-/.]\d{1,4}")
_CLOCK = re.compile(r"^\d{1,2}:\d{2}")
_COMMA_DECIMAL = re.compile(r"^[+-]?\d+,\d+([eE][+-]?\d+)?$")
_DOT_DECIMAL = re.compile(r"^[+-]?\d*\.\d+([eE][+-]?\d+)?$")


@dataclass(frozen=True)
class TextLayout:
    """How a text table is laid out (all line numbers 0-based)."""

    encoding: str
    delimiter: str
    decimal: str
    header_line: int | None
    data_line: int
    names: tuple[str, ...]
    skipped: tuple[int, ...]
    file_format: str = "csv"


def delimiter_name(d: str | None) -> str:
    if d is None:
        return "none"
    return _DELIM_NAMES.get(d, repr(d))


def _decode_head(head: bytes, name: str, more: bool) -> tuple[str, str]:
    if head.startswith(codecs.BOM_UTF8):
        encodings: tuple[str, ...] = ("utf-8-sig",)
    elif head.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        encodings = ("utf-16",)
    else:
        nul = head.find(b"\x00")
        if nul >= 0:
            raise DataError(f"{name}: is not a text table (binary data at byte {nul})")
        encodings = ("utf-8", "cp1252", "latin-1")
    for enc in encodings:
        try:
            text = codecs.getincrementaldecoder(enc)(errors="strict").decode(head, final=not more)
        except UnicodeDecodeError:
            continue
        break
    else:  # pragma: no cover - latin-1 decodes any bytes
        raise DataError(f"{name}: is not a text table (cannot decode it)")
    control = sum(1 for ch in text if ord(ch) < 32 and ch not in "\t\r\n\f")
    if control > max(2, 0.005 * len(text)):
        first = next(i for i, ch in enumerate(text) if ord(ch) < 32 and ch not in "\t\r\n\f")
        raise DataError(
            f"{name}: is not a text table (binary data, control character at character {first})"
        )
    return text, enc


def _split(line: str, d: str) -> list[str]:
    try:
        return next(csv.reader([line], delimiter=d, quotechar='"'))
    except (csv.Error, StopIteration):
        return line.split(d)


def _token_is_data(tok: str) -> bool:
    t = tok.strip()
    return bool(
        _NUMBER.match(t) or _DATE.match(t) or _CLOCK.match(t) or (t and is_missing_token(t))
    )


def _line_is_data(fields: list[str]) -> bool:
    strong = sum(1 for f in fields if _NUMBER.match(f.strip()) or _DATE.match(f.strip()))
    data = sum(1 for f in fields if _token_is_data(f))
    return strong >= 1 and 2 * data >= len(fields)


@dataclass
class _Fit:
    delimiter: str
    k: int
    score: int
    header: int | None
    first_data: int | None
    fields: dict[int, list[str]]


def _fit(lines: list[str], nonblank: list[int], d: str) -> _Fit:
    fields = {i: _split(lines[i], d) for i in nonblank}
    counts = {i: len(f) for i, f in fields.items()}
    is_data = {i: _line_is_data(f) for i, f in fields.items()}
    tail = nonblank[len(nonblank) // 2 :] or nonblank
    tail_data = [i for i in tail if is_data[i]] or tail
    k = Counter(counts[i] for i in tail_data).most_common(1)[0][0]
    first_data = next((i for i in nonblank if is_data[i] and counts[i] == k), None)
    if first_data is None:
        header = next((i for i in nonblank if counts[i] == k), None)
        start = header if header is not None else nonblank[0]
    else:
        header = None
        i = first_data - 1
        while i >= 0 and lines[i].strip() and counts.get(i) == k and not is_data[i]:
            header = i
            i -= 1
        start = header if header is not None else first_data
    score = sum(1 for i in nonblank if i >= start and counts[i] == k)
    return _Fit(d, k, score if k >= 2 else 0, header, first_data, fields)


def sniff_text(
    head: bytes,
    name: str,
    *,
    more: bool,
    delimiter: str | None = None,
    decimal: str | None = None,
) -> TextLayout:
    """Find the layout of a text table from its first bytes.

    Parameters
    ----------
    head : bytes
        The first bytes of the file (up to 64 KiB).
    name : str
        The file, for messages.
    more : bool
        True if the file continues after ``head`` (its last line may be cut).
    delimiter, decimal : str, optional
        Force the field delimiter or the decimal mark instead of detecting them.
    """
    text, enc = _decode_head(head, name, more)
    lines = re.split(r"\r\n|\n|\r", text)
    if more and len(lines) > 1:
        lines = lines[:-1]
    elif lines and lines[-1] == "":
        lines = lines[:-1]
    lines = lines[:SNIFF_LINES]
    nonblank = [i for i, line in enumerate(lines) if line.strip()]
    if not nonblank:
        raise DataError(f"{name}: the file has no text lines (only blank lines)")
    if lines[0].startswith("PROCESSDATA"):
        return _processdata_layout(lines, name, enc)
    if delimiter is not None:
        fit = _fit(lines, nonblank, delimiter)
    else:
        fits = [_fit(lines, nonblank, d) for d in DELIMITERS]
        best = max(fits, key=lambda f: f.score)  # max keeps the first (preferred) of ties
        fit = best if best.score > 0 else fits[-1]
    if decimal is None:
        decimal = "."
        if fit.delimiter != ",":
            data_lines = [
                fit.fields[i]
                for i in nonblank
                if fit.first_data is not None and i >= fit.first_data
            ]
            toks = [t.strip() for f in data_lines for t in f]
            commas = sum(1 for t in toks if _COMMA_DECIMAL.match(t))
            dots = sum(1 for t in toks if _DOT_DECIMAL.match(t))
            if commas > dots:
                decimal = ","
    if fit.header is not None:
        names = tuple(f.strip() for f in fit.fields[fit.header])
        skipped = tuple(
            i
            for i in range(
                fit.header + 1, fit.first_data if fit.first_data is not None else fit.header + 1
            )
        )
    else:
        names = tuple(str(i) for i in range(fit.k))
        skipped = ()
    if fit.first_data is not None:
        data_line = fit.first_data
    elif fit.header is not None:
        data_line = fit.header + 1
    else:  # pragma: no cover - a fit always has a header or data
        data_line = 0
    return TextLayout(
        encoding=enc,
        delimiter=fit.delimiter,
        decimal=decimal,
        header_line=fit.header,
        data_line=data_line,
        names=names,
        skipped=skipped,
    )


def _processdata_layout(lines: list[str], name: str, enc: str) -> TextLayout:
    """The tab-separated historian export that starts with a ``PROCESSDATA`` line.

    Line 1 names the tag, line 2 gives channels, sample time, start and rows, line 3
    the column tags (the first, ``tagname``, is the time stamp), lines 4-5 descriptions
    and tool parameters; data from line 6.
    """
    if len(lines) < 3:
        raise DataError(
            f"{name}: the PROCESSDATA preamble is cut short (expected the tag names on line 3)"
        )
    names = [f.strip() for f in lines[2].split("\t")]
    if names:
        names[0] = "time"
    return TextLayout(
        encoding=enc,
        delimiter="\t",
        decimal=".",
        header_line=2,
        data_line=5,
        names=tuple(names),
        skipped=(3, 4),
        file_format="processdata",
    )


def _read_head(path: Path, name: str) -> tuple[bytes, bool]:
    """The bytes to sniff (at least the whole first line) and whether the file has more."""
    with open(path, "rb") as fh:
        head = fh.read(SNIFF_BYTES + 1)
        more = len(head) > SNIFF_BYTES
        head = head[:SNIFF_BYTES]
        if more and b"\n" not in head and b"\r" not in head:
            # the first line is longer than the sniffed bytes: find its end, within a limit
            fh.seek(0)
            head = fh.read(_limits.MAX_LINE_BYTES + 1)
            ends = [i for i in (head.find(b"\n"), head.find(b"\r")) if i >= 0]
            if not ends:
                raise DataError(
                    f"{name}: line 1 is longer than {_limits.MAX_LINE_BYTES:,} bytes, the most "
                    "a line of a data file may hold (a table has one line per sample)"
                )
            more = len(head) > min(ends) + 1
    return head, more


def _check_width(lay: TextLayout, name: str) -> None:
    """Refuse a layout with more fields than a data file may have."""
    if len(lay.names) > _limits.MAX_FIELDS:
        line = (lay.header_line if lay.header_line is not None else lay.data_line) + 1
        raise DataError(
            f"{name}: line {line} has {len(lay.names):,} {delimiter_name(lay.delimiter)}-"
            f"separated fields, more than the {_limits.MAX_FIELDS:,} a data file may have "
            "(is the delimiter right? see --delimiter)"
        )


def _parse_frame(path: Path, name: str, lay: TextLayout) -> pd.DataFrame:
    """The file's data rows, parsed as ``lay`` says (no header; blank rows kept)."""
    import pandas as pd

    try:
        frame = pd.read_csv(
            path,
            sep=lay.delimiter,
            decimal=lay.decimal,
            header=None,
            skiprows=lay.data_line,
            skip_blank_lines=False,
            keep_default_na=False,
            na_values=[""],
            encoding=lay.encoding,
            encoding_errors="strict",
            engine="c",
            quotechar='"',
            index_col=False,
            low_memory=False,
            # Only a pathological file reaches this many columns; keep memory bounded.
            dtype=None,
        )
    except pd.errors.EmptyDataError:
        return pd.DataFrame(columns=range(len(lay.names)))
    except UnicodeDecodeError as exc:
        raise DataError(
            f"{name}: is not {lay.encoding} text (undecodable byte at position {exc.start} "
            f"of a chunk)"
        ) from exc
    except pd.errors.ParserError as exc:
        raise DataError(f"{name}: {_parser_message(exc, lay)}") from exc
    except (ValueError, OverflowError, MemoryError, OSError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise DataError(f"{name}: cannot be read as a table ({first[:200]})") from exc
    return frame


def read_text_table(
    path: Path, name: str, *, delimiter: str | None = None, decimal: str | None = None
) -> RawTable:
    """Read a delimited text file into a :class:`RawTable`.

    Raises
    ------
    DataError
        Binary or undecodable content, a row with too many fields, no data rows.
    """
    head, more = _read_head(path, name)
    lay = sniff_text(head, name, more=more, delimiter=delimiter, decimal=decimal)
    _check_width(lay, name)
    check_text_size(path, name, head, lay.data_line)  # before parsing: rows, padded tails
    plain = None
    if lay.file_format == "csv":
        plain = plain_columns(
            path,
            delimiter=lay.delimiter,
            decimal=lay.decimal,
            data_line=lay.data_line,
            n_fields=len(lay.names),
            encoding=lay.encoding,
        )
    if plain is not None:
        fields = _table_fields(lay, name, list(lay.names), 0)
        return NumericTable(None, columns=plain, **fields)  # type: ignore[arg-type]
    import pandas as pd

    frame = _parse_frame(path, name, lay)
    frame.columns = pd.RangeIndex(frame.shape[1])
    names = list(lay.names)
    if len(names) < frame.shape[1]:
        names += [str(i) for i in range(len(names), frame.shape[1])]
    names = [n if n else str(i) for i, n in enumerate(names)]
    blank = 0
    if len(frame) and frame.shape[1]:
        empty = frame.isna().all(axis=1).to_numpy()
        blank = int(empty.sum())
        if blank:
            frame = frame.loc[~empty]
    names = names[: frame.shape[1]] if frame.shape[1] else names
    return RawTable(frame, **_table_fields(lay, name, names, blank))


def _table_fields(lay: TextLayout, name: str, names: list[str], blank: int) -> dict[str, Any]:
    """The :class:`RawTable` fields but the cells."""
    return {
        "names": tuple(n if n else str(i) for i, n in enumerate(names)),
        "source": name,
        "file_format": lay.file_format,
        "first_line": lay.data_line + 1,
        "has_header": lay.header_line is not None,
        "delimiter": lay.delimiter,
        "decimal": lay.decimal,
        "header_line": None if lay.header_line is None else lay.header_line + 1,
        "skipped_lines": tuple(i + 1 for i in lay.skipped),
        "blank_rows": blank,
    }


def _parser_message(exc: Exception, lay: TextLayout) -> str:
    text = (str(exc).strip().splitlines() or ["parse error"])[-1]
    m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", text)
    if m:
        expected, line, saw = (int(g) for g in m.groups())
        return (
            f"line {line} has {saw} fields where the first data line has {expected} "
            f"({delimiter_name(lay.delimiter)}-separated)"
        )
    if "EOF inside string" in text or "EOF" in text:
        return f"the file ends inside a quoted field ({text[:120]})"
    return f"cannot be read as a {delimiter_name(lay.delimiter)}-separated table ({text[:160]})"
