"""analysis.joint_contacts: a joint's shear from its contacts, against hand-built contact sets."""
import math

import numpy as np
import pytest

from analysis.joint_contacts import joint_contacts, main


def contact_set(tilt_deg, line_deg=0.0, n=10, d=0.002, kinds=None, fs=None, flip=None):
    """Bag 0's beads along a line at ``line_deg`` through the origin, bag 1's each d away at
    ``tilt_deg`` from that line's normal; one fill disc and one wall-like body that touch
    nothing of the joint; pairs listed bag 1 first where ``flip``."""
    t = np.array([math.cos(math.radians(line_deg)), math.sin(math.radians(line_deg))])
    nn = np.array([-t[1], t[0]])
    a = math.radians(tilt_deg)
    lo = [(i - (n - 1) / 2) * 0.01 * t for i in range(n)]
    hi = [p + d * (math.cos(a) * nn + math.sin(a) * t) for p in lo]
    xy = np.array(lo + hi + [np.array([1.0, 1.0])])
    ids = np.arange(len(xy)) + 6
    bag = np.array([0] * n + [1] * n + [-1])
    kind = np.array(["bag_particle"] * (2 * n) + ["fill"]) if kinds is None else np.array(list(kinds) + ["fill"])
    pairs = [((ids[n + i], ids[i]) if flip is not None and flip[i] else (ids[i], ids[n + i])) for i in range(n)]
    pairs += [(ids[0], ids[-1]), (ids[1], 3)]            # a fill disc, and a body not in the list (a wall)
    fn = np.ones(len(pairs))
    return dict(body_id=ids, bag=bag, kind=kind, x_m=xy[:, 0], y_m=xy[:, 1], pairs=np.array(pairs),
                fn_N=fn, fs_N=np.zeros(len(pairs)) if fs is None else np.asarray(fs, float))


def test_a_uniformly_tilted_joint_carries_tan_of_its_tilt():
    """Every contact normal 12° from the joint's normal, unit forces: S/N = tan 12° on the given
    axis and on the contacts' own line, on both halves; mean tilt 12°, spread 0; no tangential
    force; all fabric on fabric.  The order in which a pair names its bodies does not matter."""
    for flip in (None, [i % 2 == 0 for i in range(10)]):
        x = joint_contacts(contact_set(12.0, flip=flip), 0, 1, 0.0)
        assert x["n_contacts"] == 10 and x["fabric_share"] == 1.0 and x["tangential_over_normal"] == 0.0
        for k in ("S_over_N_normals", "S_over_N_own_line", "S_over_N_lower_half", "S_over_N_upper_half"):
            assert x[k] == pytest.approx(math.tan(math.radians(12.0)), rel=1e-9), k
        assert x["tilt_mean_deg"] == pytest.approx(12.0, rel=1e-9) and x["tilt_sd_deg"] == pytest.approx(0.0, abs=1e-9)
        assert x["own_axis_deg"] == pytest.approx(0.0, abs=1e-9)
        assert x["length_m"] == pytest.approx(0.09, rel=1e-9)


def test_a_joint_rotated_from_the_axis_shows_shear_only_on_the_axis():
    """Contacts square to a joint that runs 5° from the axis it is resolved on: S/N = −tan 5° on
    that axis, and 0 on the contacts' own line, which is found at 5°."""
    x = joint_contacts(contact_set(0.0, line_deg=5.0), 0, 1, 0.0)
    assert x["S_over_N_normals"] == pytest.approx(-math.tan(math.radians(5.0)), rel=1e-9)
    assert x["own_axis_deg"] == pytest.approx(5.0, abs=1e-9)
    assert x["S_over_N_own_line"] == pytest.approx(0.0, abs=1e-12)


def test_fabric_share_and_tangential_forces_are_counted_by_force():
    kinds = ["bag_particle"] * 10 + ["bag_disc"] * 5 + ["bag_particle"] * 5
    fs = [0.0] * 10 + [0.0, 0.0]
    fs[3] = 0.5
    x = joint_contacts(contact_set(0.0, kinds=kinds, fs=fs), 0, 1, 0.0)
    assert x["fabric_share"] == pytest.approx(0.5) and x["tangential_over_normal"] == pytest.approx(0.05)
    assert joint_contacts(contact_set(0.0), 0, 2, 0.0) is None           # no contact between those bags


def test_the_command_needs_a_folder(capsys):
    assert main([]) == 2
    assert "give one or more case folders" in capsys.readouterr().err


def test_a_joint_loaded_on_one_half_shows_its_shear_there():
    """Contacts of the lower half (along the axis) tilted 15°, of the upper half square: the
    lower half carries tan 15°, the upper none; swapped halves would swap them."""
    c = contact_set(0.0)
    lo, hi = c["x_m"][:10].copy(), c["x_m"][10:20].copy()
    a = math.radians(15.0)
    for i in range(5):                                  # the five left-most pairs lean by 15°
        c["x_m"][10 + i] = lo[i] + 0.002 * math.sin(a)
        c["y_m"][10 + i] = 0.002 * math.cos(a)
    x = joint_contacts(c, 0, 1, 0.0)
    assert x["S_over_N_lower_half"] > 0.2 and x["S_over_N_upper_half"] == pytest.approx(0.0, abs=0.02)


def test_a_case_folder_is_read_on_its_bags_recorded_axes(tmp_path):
    """case_joints reads the last record's axes and τ/σn: a joint of bags 0 and 1 tilted 10° on a
    bag axis of 20°, recorded τ/σn = tan 10°; a running-bond case and a series without
    interfaces are refused in one line, and the command exits 1 with it."""
    import json
    from analysis.joint_contacts import case_joints
    from bagmodel.series import bag_columns, interface_columns
    c = contact_set(10.0, line_deg=20.0)
    np.savez(tmp_path / "contacts_final.npz", **c)
    cols = {"eps1": [0.1, 0.15]}
    for k in (0, 1):
        cols[bag_columns(k)[3]] = [20.0, 20.0]
    N, S = interface_columns(0)[:2]
    cols[N], cols[S] = [1.0, 2.0], [0.1, 2.0 * math.tan(math.radians(10.0))]
    with open(tmp_path / "series.csv", "w") as fh:
        fh.write(",".join(cols) + "\n")
        for i in range(2):
            fh.write(",".join(str(v[i]) for v in cols.values()) + "\n")
    (tmp_path / "summary.json").write_text(json.dumps({"parameters": {"geometry": {"stack_columns": 1}}}))
    (r,) = case_joints(str(tmp_path))
    assert r["axis_deg"] == pytest.approx(20.0) and r["eps1"] == pytest.approx(0.15)
    assert r["S_over_N_normals"] == pytest.approx(math.tan(math.radians(10.0)), rel=1e-9)
    assert r["recorded_tau_over_sigma_n"] == pytest.approx(r["S_over_N_normals"], rel=1e-9)
    (tmp_path / "summary.json").write_text(json.dumps({"parameters": {"geometry": {"stack_columns": 2}}}))
    with pytest.raises(ValueError, match="running-bond"):
        case_joints(str(tmp_path))
    assert main([str(tmp_path)]) == 1
