"""Reads a points.parquet with pyarrow (an independent Parquet reader) and
checks it against the points.csv of the same study: the same columns in the
same order, the same number of rows, and every cell equal — numbers to the
bit (the CSV's shortest round-trip text parsed back), an empty CSV cell a
null, `stable` a boolean, `status` a string.

usage: python3 parquet_equals_csv.py POINTS.parquet POINTS.csv
Prints "rows N columns M row_groups G" and exits 0 when equal.
"""
import csv
import math
import struct
import sys

import pyarrow.parquet as pq


def bits(x):
    return struct.unpack("<q", struct.pack("<d", x))[0]


def main(parquet_path, csv_path):
    table = pq.read_table(parquet_path)
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    names = table.column_names
    assert names == header, f"columns differ: {names} vs {header}"
    assert table.num_rows == len(rows), f"{table.num_rows} rows vs {len(rows)}"
    for k, name in enumerate(names):
        column = table.column(k).to_pylist()
        kind = str(table.schema.field(k).type)
        for i, (value, cell) in enumerate(zip(column, (r[k] for r in rows))):
            where = f"row {i} column {name}: parquet {value!r}, csv {cell!r}"
            if kind == "bool":
                assert cell == ("true" if value else "false"), where
            elif kind == "string":
                assert value == cell, where
            elif kind == "double":
                if cell == "":
                    assert value is None, where
                else:
                    assert value is not None and math.isfinite(value), where
                    assert bits(value) == bits(float(cell)), where
            else:
                raise AssertionError(f"column {name} has type {kind}")
    groups = pq.ParquetFile(parquet_path).metadata.num_row_groups
    print(f"rows {table.num_rows} columns {len(names)} row_groups {groups}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
