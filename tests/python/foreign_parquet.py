"""Writes a Parquet file the way other tools do (pyarrow: int64, float32 and
float64 columns, nulls, a nullable boolean `stable`, strings that need CSV
quoting; dictionary pages, Snappy, several data pages per column chunk, so
that a reader skipping to the front rows skips within and across pages)
and the same table as CSV, for tests/parquet_output.rs. The pages are
dictionary-encoded (pyarrow's default), or with LAYOUT `plain-v1` plain
and uncompressed in v1 data pages, or with `plain-v2` plain and Snappy in
v2 data pages: then the columns without nulls (`gain`, `note`) are read in
place and the others decoded.

usage: python3 foreign_parquet.py OUT.parquet OUT.csv [dictionary|plain-v1|plain-v2]
"""
import csv
import math
import random
import sys

import pyarrow as pa
import pyarrow.parquet as pq


def main(parquet_path, csv_path, layout="dictionary"):
    rng = random.Random(20261224)
    n = 20000
    cols = {
        "n": [i % 7 for i in range(n)],
        "w": [float(rng.randint(0, 100)) / 4 for _ in range(n)],
        "stable": [None if i % 97 == 0 else (i % 11 != 0) for i in range(n)],
        "note": [f"run {i % 3}, \"q\"" for i in range(n)],
        "cost": [None if i % 13 == 0 else rng.uniform(0.0, 10.0) for i in range(n)],
        "gain": [rng.uniform(-1.0, 1.0) for _ in range(n)],
    }
    table = pa.table({
        "n": pa.array(cols["n"], type=pa.int64()),
        "w": pa.array(cols["w"], type=pa.float32()),
        "stable": pa.array(cols["stable"], type=pa.bool_()),
        "note": pa.array(cols["note"], type=pa.string()),
        "cost": pa.array(cols["cost"], type=pa.float64()),
        "gain": pa.array(cols["gain"], type=pa.float64()),
    })
    # Row groups of 8192 rows in pages of about 64: the few front rows lie
    # thousands of rows apart, so a reader picking them out skips pages.
    options = {
        "dictionary": {},
        "plain-v1": {"use_dictionary": False, "compression": "none", "data_page_version": "1.0"},
        "plain-v2": {"use_dictionary": False, "compression": "snappy", "data_page_version": "2.0"},
    }[layout]
    pq.write_table(table, parquet_path, row_group_size=8192,
                   data_page_size=256, write_batch_size=64, **options)

    def text(v):
        if v is None:
            return ""
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return "" if math.isnan(v) else repr(v)
        return str(v)

    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(cols))
        for i in range(n):
            w.writerow([text(cols[c][i]) for c in cols])


if __name__ == "__main__":
    main(*sys.argv[1:])
