"""The record row of a biaxial run: one definition of series.csv's columns, with units.

The scene writes one row per record in this order (``yade_scripts/shear.py``); the
analysis and the tests read the same names.  series.csv begins with its header row
(provenance is in summary.json), so ``csv.DictReader`` and
``numpy.genfromtxt(names=True, delimiter=",")`` read it as it is written.

Index: COLUMNS, BAG_COLUMNS, INTERFACE_COLUMNS, columns(n_bags), bag_tension_column(k),
bag_columns(k), interface_columns(j), unit(name), empty_records(n_bags, n_interfaces),
interface_count(records), shear_strains(...), check_row(row, n_bags, n_interfaces).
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


# per bag k (0 at the bottom): the wrapped soil's Love–Weber stress at the end of the
# interval (bagmodel/bag_stress.py) over its bag-particle polygon, and the bag's long axis
BAG_COLUMNS = (
    Column("soil_sxx_bag{k}_kPa", "kPa", "σ_xx of the soil inside bag k (compression positive)"),
    Column("soil_syy_bag{k}_kPa", "kPa", "σ_yy of the soil inside bag k"),
    Column("soil_sxy_bag{k}_kPa", "kPa", "σ_xy of the soil inside bag k"),
    Column("bag_axis_bag{k}_deg", "deg", "bag k's current long axis from x, counter-clockwise (its δ)"),
)
# per interface j between bags j and j+1 (bagmodel/interfaces.py), at the end of the interval
INTERFACE_COLUMNS = (
    Column("interface_normal_kN_per_m_{j}", "kN/m", "normal force across interface j, compression positive"),
    Column("interface_shear_kN_per_m_{j}", "kN/m", "shear force along interface j (on its second bag, along +t)"),
    Column("interface_slip_m_{j}", "m", "slip of interface j's second bag relative to its first along the interface since the start of shear"),
    Column("interface_normal_fabric_kN_per_m_{j}", "kN/m",
           "the part of the normal force carried by bag particle on bag particle (the rest: discs on the other bag's particles)"),
)


def bag_columns(k):
    """The wrapped-soil column names of bag k, in file order."""
    return [c.name.format(k=k) for c in BAG_COLUMNS]


def interface_columns(j):
    """The column names of interface j (between bags j and j+1), in file order."""
    return [c.name.format(j=j) for c in INTERFACE_COLUMNS]


def unit(name):
    """The unit of a series.csv column (per-bag and per-interface columns included)."""
    if name in UNITS:
        return UNITS[name]
    for c in BAG_COLUMNS + INTERFACE_COLUMNS:
        head, tail = c.name.split("{")[0], c.name.split("}")[1]
        if name.startswith(head) and name.endswith(tail):
            return c.unit
    return "N/m" if name.startswith("T_bag") else None


def columns(n_bags, n_interfaces=None):
    """Column names of series.csv for a scene with n_bags bags and n_interfaces bag-to-bag
    interfaces (default n_bags − 1, a column's; running bond has more:
    bagmodel.geometry.interface_pairs), in file order."""
    n = int(n_bags)
    m = max(n - 1, 0) if n_interfaces is None else int(n_interfaces)
    return ([c.name for c in COLUMNS] + [bag_tension_column(k) for k in range(n)]
            + [name for k in range(n) for name in bag_columns(k)]
            + [name for j in range(m) for name in interface_columns(j)])


def empty_records(n_bags, n_interfaces=None):
    """dict column -> [] in file order: the records of a run before its first row."""
    return {name: [] for name in columns(n_bags, n_interfaces)}


def interface_count(records):
    """How many interfaces a run's records (dict of columns) hold: interface 0, 1, ... while
    its columns are there (0 for a run recorded before them)."""
    j = 0
    while interface_columns(j)[0] in records:
        j += 1
    return j


def shear_strains(width, height, width0, height0):
    """(ε1, ε_v) from the box (m) now and at the start of shear: ε1 = (h0 − h)/h0,
    ε_v = (w0 h0 − w h)/(w0 h0) (compression positive)."""
    area0 = width0 * height0
    return (height0 - height) / height0, (area0 - width * height) / area0


def check_row(row, n_bags, n_interfaces=None):
    """Raise ValueError unless ``row`` (dict) has exactly the columns of a run with n_bags bags
    (and n_interfaces interfaces, default n_bags − 1)."""
    want = columns(n_bags, n_interfaces)
    if list(row) != want:
        missing = [c for c in want if c not in row]
        extra = [c for c in row if c not in want]
        raise ValueError(f"record row: columns {list(row)} differ from the schema "
                         f"(missing {missing}, unexpected {extra})")
