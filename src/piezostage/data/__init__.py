"""Measured-data records (t, u, y, r) and their CSV and MAT files."""

from ._records import UNITS, Record, parse_columns, read_record, write_record

__all__ = ["UNITS", "Record", "parse_columns", "read_record", "write_record"]
