"""analysis.stability_table: the last outcome per case, in the study's order, between the markers."""
import json

import pytest

from analysis import stability_table as T


def test_the_table_takes_the_last_line_of_each_case_in_the_studys_order(tmp_path):
    f = tmp_path / "outcomes.jsonl"
    rows = [dict(case="dt_1.0", args=[0, 100, 3, ["dt_safety=1.0"]], exit=0, status="complete", failure="peak",
                 strength_kPa=140.0, T_mid_at_failure_N_per_m=186.0, broken_links_final=189,
                 sigma3_error_p95_pct=29.2, any_nan=False, git_rev="a" * 40),
            dict(case="delta0", args=[0, 100, 3, []], exit=0, status="complete", failure="peak", strength_kPa=332.87,
                 T_mid_at_failure_N_per_m=5223.1, broken_links_final=9, sigma3_error_p95_pct=3.7, any_nan=False),
            dict(case="dt_1.0", args=[0, 100, 3, ["dt_safety=1.0"]], exit=3, status="blowup", failure="blowup",
                 strength_kPa=90.19, T_mid_at_failure_N_per_m=93.0, broken_links_final=360, any_nan=False)]
    f.write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    last = T.last_outcomes(f)
    assert last["dt_1.0"]["exit"] == 3                       # the later line wins
    L = T.table_lines(last, ["delta0", "weak_bag", "dt_1.0"])
    assert L[0] == T.HEADER and len(L) == 4                  # header, rule, two cases (weak_bag not run)
    assert L[2] == "| delta0 | 0 | 100 | 3 | – | 0 | complete | peak | 332.9 | 5223 | 9 | 3.7 | no |"
    assert L[3] == "| dt_1.0 | 0 | 100 | 3 | dt_safety=1.0 | 3 | blowup | blowup | 90.2 | 93 | 360 | – | no |"


def test_the_page_is_rewritten_only_between_its_markers_and_refused_without_them():
    page = f"before\n{T.START}\nold\n{T.END}\nafter\n"
    assert T.replace_between_markers(page, ["new"]) == f"before\n{T.START}\nnew\n{T.END}\nafter\n"
    with pytest.raises(ValueError, match="markers"):
        T.replace_between_markers("no table here", ["new"])
