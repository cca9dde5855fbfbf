"""The record row schema (bagmodel.series): column names, units, strains."""
import pytest

from bagmodel import series


def test_columns_in_file_order_with_bag_columns():
    cols = series.columns(3)
    assert cols[:3] == ["step", "time_s", "eps1"]
    n = len(series.COLUMNS)
    assert cols[n:n + 3] == ["T_bag0_N_per_m", "T_bag1_N_per_m", "T_bag2_N_per_m"]
    # the wrapped soil of each bag, then each of the two interfaces (the output contract's names)
    assert cols[n + 3:n + 7] == ["soil_sxx_bag0_kPa", "soil_syy_bag0_kPa", "soil_sxy_bag0_kPa", "bag_axis_bag0_deg"]
    assert cols[-4:] == ["interface_normal_kN_per_m_1", "interface_shear_kN_per_m_1", "interface_slip_m_1",
                         "interface_normal_fabric_kN_per_m_1"]
    assert len(cols) == len(set(cols)) == n + 3 + 3 * 4 + 2 * 4
    assert series.columns(1) == [c.name for c in series.COLUMNS] + ["T_bag0_N_per_m"] + series.bag_columns(0)
    assert series.columns(0) == [c.name for c in series.COLUMNS]


def test_every_column_has_a_unit_named_in_it():
    suffix = {"kPa": "_kPa", "N/m": "_N_per_m", "kN/m": "_kN_per_m", "m": "_m", "deg": "_deg"}
    for name in series.columns(3)[len(series.COLUMNS):]:
        u = series.unit(name)
        assert u in suffix and (suffix[u] in name), (name, u)


def test_units_are_named_in_the_columns():
    """Every dimensional column carries its unit in its name (docs/design.md, output contract)."""
    suffix = {"kPa": "_kPa", "N/m": "_N_per_m", "s": "_s", "J": "_J"}
    for c in series.COLUMNS:
        if c.unit in suffix:
            assert c.name.endswith(suffix[c.unit]), c.name
        else:
            assert c.unit == "-", c


def test_shear_strains():
    e1, ev = series.shear_strains(0.39, 0.19, 0.4, 0.2)
    assert e1 == pytest.approx(0.05)
    assert ev == pytest.approx(1 - 0.39 * 0.19 / 0.08)


def test_check_row_names_the_difference():
    row = dict.fromkeys(series.columns(1), 0.0)
    series.check_row(row, 1)
    del row["eps1"]
    row["eps_1"] = 0.0
    with pytest.raises(ValueError, match=r"missing \['eps1'\], unexpected \['eps_1'\]"):
        series.check_row(row, 1)


def test_analysis_reads_schema_columns_and_rejects_a_series_without_them(tmp_path):
    """analysis.load names what it reads from series.csv after the schema, and a complete
    case whose series.csv lacks one of them is reported failed, naming the columns."""
    import json

    from analysis.load import ANALYSED_COLUMNS, load_results
    from bagmodel.records import write_csv
    assert set(ANALYSED_COLUMNS) <= set(series.UNITS)
    folder = tmp_path / "d0_s100"
    folder.mkdir()
    cols = {c: [0.0, 0.01, 0.02] for c in series.columns(3) if c != "T_mid_N_per_m"}
    write_csv(str(folder / "series.csv"), cols)
    (folder / "summary.json").write_text(json.dumps(dict(status="complete", strength_kPa=1.0,
                                                         delta_deg=0, sigma3_kPa=100)))
    case = load_results(str(tmp_path), deltas=(0,), sigma3s=(100,)).case(0, 100)
    assert case.status == "failed" and "['T_mid_N_per_m']" in case.message
