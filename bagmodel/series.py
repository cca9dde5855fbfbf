"""The record row of a biaxial run: one definition of series.csv's columns, with units.

The scene writes one row per record in this order (``yade_scripts/shear.py``); the
analysis and the tests read the same names.  series.csv begins with its header row
(provenance is in summary.json), so ``csv.DictReader`` and
``numpy.genfromtxt(names=True, delimiter=",")`` read it as it is written.

Index: COLUMNS, columns(n_bags), bag_tension_column(k), empty_records(n_bags),
shear_strains(...), check_row(row, n_bags).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Column:
    name: str
    unit: str
    meaning: str


COLUMNS = (
    Column("step", "-", "YADE iteration at the end of the interval"),
    Column("time_s", "s", "simulated time"),
    Column("eps1", "-", "axial strain (h0 − h)/h0, compression positive"),
    Column("eps_v", "-", "volumetric (areal) strain (A0 − w h)/A0, compression positive"),
    Column("sigma1_kPa", "kPa", "axial stress, mean of top and bottom wall over the interval"),
    Column("sigma3_kPa", "kPa", "confining stress, mean of the two side walls"),
    Column("sigma3_left_kPa", "kPa", "left wall stress"),
    Column("sigma3_right_kPa", "kPa", "right wall stress"),
    Column("deviator_kPa", "kPa", "σ1 − σ3"),
    Column("T_mid_N_per_m", "N/m", "mean link tension around the middle bag, interval mean"),
    Column("broken_links", "-", "links broken so far (cumulative)"),
    Column("unbalanced_force", "-", "YADE's unbalanced-force ratio at the end of the interval"),
    Column("inertial_number", "-", "I = ε̇ d50 √(ρ/σ3)"),
    Column("kinetic_energy_J", "J", "kinetic energy of the slice"),
    Column("T_link_max_N_per_m", "N/m", "largest tension of any link at any step of the interval"),
    Column("slack_links", "-", "intact links carrying no tension at the end of the interval"),
)
UNITS = {c.name: c.unit for c in COLUMNS}


def bag_tension_column(k):
    """Name of bag k's mean-tension column (N/m)."""
    return f"T_bag{k}_N_per_m"


def columns(n_bags):
    """Column names of series.csv for a scene with n_bags bags, in file order."""
    return [c.name for c in COLUMNS] + [bag_tension_column(k) for k in range(int(n_bags))]


def empty_records(n_bags):
    """dict column -> [] in file order: the records of a run before its first row."""
    return {name: [] for name in columns(n_bags)}


def shear_strains(width, height, width0, height0):
    """(ε1, ε_v) from the box (m) now and at the start of shear: ε1 = (h0 − h)/h0,
    ε_v = (w0 h0 − w h)/(w0 h0) (compression positive)."""
    area0 = width0 * height0
    return (height0 - height) / height0, (area0 - width * height) / area0


def check_row(row, n_bags):
    """Raise ValueError unless ``row`` (dict) has exactly the columns of a run with n_bags bags."""
    want = columns(n_bags)
    if list(row) != want:
        missing = [c for c in want if c not in row]
        extra = [c for c in row if c not in want]
        raise ValueError(f"record row: columns {list(row)} differ from the schema "
                         f"(missing {missing}, unexpected {extra})")
