"""The columns of a run folder's CSVs, read from tools/csv_columns.json (the one definition the
tools and tests/unit/io/test_csv_columns.py share).

    import csv_columns as cc
    cc.name("profiles.csv", "y_over_W")    # "y_over_W", or KeyError if no variant has it
    cc.columns("aggregates.csv")           # the header, in order
    cc.columns("profiles.csv", "slab_one_way")
    cc.series_columns(["particles", "fluid"])  # series.csv of a run with those groups
"""
import json
from pathlib import Path

DEFINITION = Path(__file__).resolve().parent / "csv_columns.json"
_DEF = json.loads(DEFINITION.read_text())


def tables():
    return [k for k in _DEF if not k.startswith("_")]


def variants(table):
    """{variant: [columns]}; a table with one header has the single variant "" ."""
    t = _DEF[table]
    if "columns" in t:
        return {"": list(t["columns"])}
    if "variants" in t:
        return {k: list(v) for k, v in t["variants"].items()}
    return {k: list(v) for k, v in t["groups"].items()}


def columns(table, variant=""):
    if table == "series.csv":
        raise ValueError("series.csv: use series_columns(groups)")
    return variants(table)[variant]


def all_columns(table):
    out = []
    for cols in variants(table).values():
        out += [c for c in cols if c not in out]
    return out


def name(table, column):
    """column, checked against the definition: a tool that looks up a column lbdem does not
    write fails here (at import), not with an empty plot."""
    if column not in all_columns(table):
        raise KeyError(f"{table} has no column {column!r} (tools/csv_columns.json: "
                       f"{', '.join(all_columns(table))})")
    return column


def series_columns(groups):
    """series.csv header of a run whose modules write the given groups ("loop" is implied)."""
    g = _DEF["series.csv"]
    want = set(groups) | {"loop"}
    unknown = want - set(g["groups"])
    if unknown:
        raise KeyError(f"series.csv: no group(s) {sorted(unknown)}")
    return [c for k in g["order"] if k in want for c in g["groups"][k]]
