"""How a bag-to-bag joint carries its shear, contact by contact, from a run's final contacts.

    /usr/bin/python3 -m analysis.joint_contacts <case folder> [<case folder> ...]

The series record each interface's resultant N and S on the joint's mean axis
(bagmodel.interfaces); this reads ``contacts_final.npz`` (the contacts at the run's end) and
splits them.  For the contacts between a body of bag a and a body of bag b, with n_c the unit
vector from the centre on bag a's side to the centre on bag b's side and f_n the normal force
(compression positive, N), on the joint's axis t and normal n:

    N = Σ f_n (n_c · n),   S_n = Σ f_n (n_c · t),

the part of the shear that the contact normals' tilt carries; with Σ f_t = 0 (no tangential
force: μ = 0 and k_s = 0 on every pair with a bag particle, Table 1) it is all of it, and
S_n/N = the recorded τ/σn.  Also: the force-weighted mean and spread of the normals' angle
from the joint normal, atan2(n_c · t, n_c · n) (degrees), the joint's own line (the
principal axis of the contact points, each the midpoint of its two centres, weighted by f_n)
and S/N resolved on it, and on each half of that line (below and above the force-weighted
centre, along t): a joint that is bent shows no shear on its own line, and a joint locked at
one end shows it on one half.

Plain numpy.  Index: joint_contacts, main.
"""
from __future__ import annotations

import math
import os
import sys

import numpy as np

from bagmodel.interfaces import joint_axis_deg


def joint_contacts(contacts, a, b, axis_deg):
    """The contacts between bags ``a`` and ``b`` of ``contacts`` (the arrays of a run's
    ``contacts_final.npz``: body_id, bag, kind, x_m, y_m, pairs, fn_N, fs_N) on a joint whose
    axis is ``axis_deg`` (degrees from x; normal pointing from bag a to bag b): dict(n_contacts,
    fabric_share (the part of Σ f_n between two bag particles), S_over_N_normals (S_n/N, module
    docstring), tangential_over_normal (Σ f_t / Σ f_n), tilt_mean_deg, tilt_sd_deg, own_axis_deg,
    S_over_N_own_line, S_over_N_lower_half, S_over_N_upper_half, length_m (of the contacts along
    the own line)), or None without a contact between them."""
    ids = np.asarray(contacts["body_id"])
    where = {int(x): i for i, x in enumerate(ids)}
    bag, kind = np.asarray(contacts["bag"]), np.asarray(contacts["kind"])
    xy = np.column_stack([np.asarray(contacts["x_m"], float), np.asarray(contacts["y_m"], float)])
    fn_all, fs_all = np.asarray(contacts["fn_N"], float), np.asarray(contacts["fs_N"], float)
    rows = []
    for (p, q), fn, fs in zip(np.asarray(contacts["pairs"]), fn_all, fs_all):
        i, k = where.get(int(p)), where.get(int(q))
        if i is None or k is None or {int(bag[i]), int(bag[k])} != {a, b}:
            continue
        lo, hi = (i, k) if int(bag[i]) == a else (k, i)
        d = xy[hi] - xy[lo]
        rows.append((fn, fs, d / math.hypot(*d), 0.5 * (xy[lo] + xy[hi]),
                     kind[lo] == "bag_particle" and kind[hi] == "bag_particle"))
    if not rows:
        return None
    fn = np.array([r[0] for r in rows])
    fs = np.array([r[1] for r in rows])
    nc = np.array([r[2] for r in rows])
    P = np.array([r[3] for r in rows])
    ang = math.radians(axis_deg)
    t = np.array([math.cos(ang), math.sin(ang)])
    n = np.array([-t[1], t[0]])
    w = fn / fn.sum()
    tilt = np.degrees(np.arctan2(nc @ t, nc @ n))
    mean = float((w * tilt).sum())
    # the contacts' own line
    c = (w[:, None] * P).sum(axis=0)
    D = P - c
    _ev, V = np.linalg.eigh((w[:, None, None] * np.einsum("ij,ik->ijk", D, D)).sum(axis=0))
    tj = V[:, 1] if V[:, 1] @ t >= 0 else -V[:, 1]
    nj = np.array([-tj[1], tj[0]])
    s = D @ tj

    def ratio(m):
        den = float((fn[m] * (nc[m] @ nj)).sum())
        return float((fn[m] * (nc[m] @ tj)).sum()) / den if den else math.nan
    return dict(n_contacts=len(rows), fabric_share=float(fn[[r[4] for r in rows]].sum() / fn.sum()),
                S_over_N_normals=float((fn * (nc @ t)).sum() / (fn * (nc @ n)).sum()),
                tangential_over_normal=float(np.abs(fs).sum() / fn.sum()),
                tilt_mean_deg=mean, tilt_sd_deg=float(np.sqrt((w * (tilt - mean) ** 2).sum())),
                own_axis_deg=math.degrees(math.atan2(tj[1], tj[0])),
                S_over_N_own_line=ratio(np.ones(len(fn), bool)),
                S_over_N_lower_half=ratio(s < 0), S_over_N_upper_half=ratio(s >= 0),
                length_m=float(s.max() - s.min()))


def case_joints(folder):
    """:func:`joint_contacts` of every bed joint of a column's case folder, on the joint's
    axis at the last record (the mean of its two bags' recorded axes), beside the recorded
    τ/σn there: list of dicts (joint, bags, axis_deg, recorded_tau_over_sigma_n, ...).
    ValueError (one line) for a running-bond stack, whose interfaces are not bag j on bag
    j + 1 (bagmodel.geometry.interface_pairs), and for a run recorded without interfaces."""
    import json
    from bagmodel.records import read_csv
    from bagmodel.series import bag_columns, interface_columns, interface_count
    try:
        with open(os.path.join(folder, "summary.json")) as fh:
            cols = int(((json.load(fh).get("parameters") or {}).get("geometry") or {}).get("stack_columns", 1) or 1)
    except (OSError, ValueError):
        cols = 1
    if cols > 1:
        raise ValueError("a running-bond stack: only a column's bed joints are read (bag j on bag j + 1)")
    z = np.load(os.path.join(folder, "contacts_final.npz"))
    R = read_csv(os.path.join(folder, "series.csv"))
    if not interface_count(R):
        raise ValueError("series.csv has no interface columns (a run recorded before them, or one bag)")
    out = []
    for j in range(interface_count(R)):
        a, b = j, j + 1
        ax = joint_axis_deg(R[bag_columns(a)[3]][-1], R[bag_columns(b)[3]][-1], "bed")
        N, S = (R[c][-1] for c in interface_columns(j)[:2])
        x = joint_contacts(z, a, b, ax)
        if x is not None:
            out.append(dict(joint=j, bags=(a, b), axis_deg=ax, eps1=float(R["eps1"][-1]),
                            recorded_tau_over_sigma_n=float(S / N) if N else math.nan, **x))
    return out


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print("joint_contacts.py: error: give one or more case folders (each with contacts_final.npz "
              "and series.csv)", file=sys.stderr)
        return 2
    print("| case | joint | ε1 | contacts | fabric share | S/N, normals alone | recorded τ/σn | Σ f_t / Σ f_n "
          "| tilt mean, sd (°) | own line: axis − mean axis (°), S/N all, lower half, upper half |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for folder in argv:
        try:
            rows = case_joints(folder)
        except (OSError, KeyError, ValueError) as exc:
            print(f"joint_contacts.py: error: {folder}: {exc}", file=sys.stderr)
            return 1
        for r in rows:
            print(f"| {os.path.basename(os.path.normpath(folder))} | {r['joint']} | {r['eps1']:.3f} | "
                  f"{r['n_contacts']} | {r['fabric_share']:.2f} | {r['S_over_N_normals']:.3f} | "
                  f"{r['recorded_tau_over_sigma_n']:.3f} | {r['tangential_over_normal']:.4f} | "
                  f"{r['tilt_mean_deg']:.1f}, {r['tilt_sd_deg']:.1f} | {r['own_axis_deg'] - r['axis_deg']:+.1f}, "
                  f"{r['S_over_N_own_line']:.3f}, {r['S_over_N_lower_half']:.3f}, {r['S_over_N_upper_half']:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
