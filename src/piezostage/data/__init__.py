"""Measured-data records (t, u, y, r) and their CSV and MAT files; tracking references."""

from ._records import (
    UNITS,
    Record,
    RecordWriter,
    parse_columns,
    read_csv_table,
    read_record,
    write_record,
)
from ._references import REFERENCES, read_reference, thesis_reference

__all__ = ["REFERENCES", "UNITS", "Record", "RecordWriter", "parse_columns", "read_csv_table",
           "read_record", "read_reference", "thesis_reference", "write_record"]
