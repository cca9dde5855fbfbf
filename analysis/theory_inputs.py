"""The theory's inputs as the runs measured them: the wrapped soil, Eq. (9), Eq. (14), slip.

The closed form rests on the wrapped soil's friction angle φ_s, on the bag tension T, on
Eq. (9) (the wrapped soil's stress is the applied stress plus the bag's) and on assumption
(ii) (no slip between bags).  Each run records the first three in every record
(``soil_s??_bag<k>_kPa``, ``bag_axis_bag<k>_deg``, ``T_bag<k>_N_per_m``) and its
interfaces (``interface_*``; docs/design.md, "series.csv").  This module reads them:

* per case, at its failure record (bagmodel.strength): each bag's mobilised φ, the middle
  bag's Eq. (9) residual and principal-direction angle at its current axis and tension
  (bagmodel.bag_stress.wrapped_soil_at), and its governing mechanism
  (bagmodel.interfaces.governing_mechanism);
* per case, at every record: the middle bag's Eq. (9) residual (for the figure);
* per δ: φ_w, the middle bag's mobilised φ at failure, mean over the δ's cases; Eq. (14)
  at the runs' own T and φ_w (``cT_eq14_measured_phi_kPa``) beside c_sim fitted with φ
  fixed at the same φ_w; the same per seed; Eq. (14) at each calibration φ.

Runs recorded before these columns existed give None, and the report says so.
"""
from __future__ import annotations

import math

import numpy as np

from bagmodel import theory
from bagmodel.bag_stress import eq9_comparison, on_bag_axes, wrapped_soil_at
from bagmodel.interfaces import (FAILURE_PATHS, failure_path, governing_mechanism, centroid_offsets, joint_offsets,
                                 recorded_slip_beyond_box, slip_rate)
from bagmodel.series import bag_columns, bag_tension_column, interface_columns, interface_count
from bagmodel.strength import failure_summary

from . import envelopes as _env
from .compare import bag_geometry
from .uncertainty import seed_t_ci

MECHANISMS = ("wrapped_soil", "interface_slip", "bag_break")


def _failure_index(case):
    return failure_summary(case.series)["failure_index"]


def case_slips(case, R, n_joints):
    """(slips, beyond): per interface, its slip beyond the box's homogeneous deformation (m per
    record, bagmodel.interfaces.slip_beyond_box, with the bags' centre offsets at the start of
    shear where the summary records them (``bag_centroids_at_shear_m``), else as laid, and the
    joint's axis from the two bags' recorded axes) and beyond=True; or the recorded slips and
    False where the run lacks what that needs (ε_v, the bags' axes, its geometry)."""
    raw = [np.asarray(R[interface_columns(j)[2]], float) for j in range(n_joints)]
    g = ((case.summary or {}).get("parameters") or {}).get("geometry") or {}
    n_bags = int(case.get("n_bags", 3))
    try:
        offsets = joint_offsets(float(case.delta_deg), n_bags, int(g.get("stack_columns", 1) or 1),
                                float(g["bag_width_m"]), float(g["bag_height_m"]), float(g["bag_particle_diameter_m"]))
    except (KeyError, TypeError, ValueError):
        return raw, False
    offsets = centroid_offsets((case.summary or {}).get("bag_centroids_at_shear_m"), offsets)
    if "eps_v" not in R or len(offsets) < n_joints or any(bag_columns(k)[3] not in R for k in range(n_bags)):
        return raw, False
    return [recorded_slip_beyond_box(R, j, d0, a, b, joint) for j, (d0, (a, b, joint)) in
            enumerate(offsets[:n_joints])], True


def case_inputs(case, B, H):
    """The theory's inputs of one complete bagged case at its failure record, or None when
    its series has no wrapped-soil columns: dict(phi_bags_deg, phi_wrapped_deg (middle bag),
    T_N_per_m (middle bag), eq9_residual, eq9_angle_deg, mechanism, interfaces)."""
    R = case.series
    n_bags = int(case.get("n_bags", 3))
    if R is None or n_bags < 1 or bag_columns(0)[0] not in R:
        return None
    i = _failure_index(case)
    ws = wrapped_soil_at(R, i, n_bags, B, H)
    mid = n_bags // 2
    n_joints = interface_count(R)
    raw = [R[interface_columns(j)[2]] for j in range(n_joints)]
    slips, beyond = case_slips(case, R, n_joints)
    h0 = case.get("specimen_height_at_shear_m", case.get("specimen_height_m", math.nan))
    failure = case.get("failure")
    joints = [x.get("joint", "bed") for x in case.get("interfaces_at_failure", [])][:n_joints]
    joints += ["bed"] * (n_joints - len(joints))          # a column's, as runs before running bond
    if beyond or case.get("governing_mechanism") is None:
        # judged on the slip beyond the box's own deformation (bagmodel.interfaces.box_slip),
        # whatever the run's summary judged on its raw slip
        mech = governing_mechanism(failure, R["eps1"], slips, i, float(h0)) if slips and math.isfinite(h0) \
            else ("bag_break" if failure == "bag_break" else "wrapped_soil")
        path = failure_path(joints, [slip_rate(R["eps1"], sl, i, float(h0)) for sl in slips]) \
            if slips and math.isfinite(h0) else "through_bags"
    else:
        mech, path = case.get("governing_mechanism"), case.get("failure_path", "through_bags")
    inter = []
    for j in range(n_joints):
        cols = interface_columns(j)
        if cols[0] in R:
            n, s, sl, fab = (float(R[c][i]) for c in cols)
            ok = math.isfinite(h0)
            inter.append(dict(joint=joints[j], normal_kN_per_m=n, shear_kN_per_m=s, slip_m=sl,
                              tau_over_sigma_n=s / n if n > 0 else math.nan,
                              fabric_share=fab / n if n > 0 else math.nan,
                              slip_rate=slip_rate(R["eps1"], raw[j], i, float(h0)) if ok else math.nan,
                              slip_rate_beyond_box=(slip_rate(R["eps1"], slips[j], i, float(h0))
                                                    if ok and beyond else math.nan)))
    t_max = float(R["T_link_max_N_per_m"][i]) if "T_link_max_N_per_m" in R else math.nan
    # the middle bag's wrapped soil against Eq. (9) on the bag's own axes (ξ long, η short):
    # measured / predicted per component (NaN where Eq. (9)'s component is under 5 % of its
    # largest: σ_ξη of a bag at δ = 0°)
    axis = ws["bags"][mid]["axis_deg"]
    pred = on_bag_axes(*ws["eq9"]["predicted_Pa"], axis)
    meas = on_bag_axes(*(p + r for p, r in zip(ws["eq9"]["predicted_Pa"], ws["eq9"]["residual_Pa"])), axis)
    big = max(abs(q) for q in pred)
    on_axes = [m / q if abs(q) >= 0.05 * big else math.nan for m, q in zip(meas, pred)]
    return dict(eq9_on_bag_axes=on_axes, phi_bags_deg=[b["phi_mobilised_deg"] for b in ws["bags"]], T_link_max_N_per_m=t_max,
                phi_wrapped_deg=ws["bags"][mid]["phi_mobilised_deg"], T_N_per_m=ws["bags"][mid]["T_N_per_m"],
                axis_deg=ws["bags"][mid]["axis_deg"], eq9_residual=ws["eq9"]["relative_residual"],
                eq9_angle_deg=ws["eq9"]["principal_angle_deg"],
                eq9_residual_kPa=[x / 1e3 for x in ws["eq9"]["residual_Pa"]], mechanism=mech,
                failure_path=path, interfaces=inter)


def case_persistence(case):
    """The persistence k of the weakest plane through the stack's bed joints in one case's box
    (bagmodel.interfaces.bed_joint_persistence: a joint's flat length over the length of the
    plane through it between the walls; the largest k, the most interface and least fill), for
    a column or a running-bond wall, or None for a stack of fewer than two whole courses or a
    summary without its box.  The box is the summary's width and height at the start of shear, and
    the joints lie between the courses' centroids there (the width and the joints as laid for
    a run recorded before ``specimen_width_at_shear_m`` and ``bag_centroids_at_shear_m``).  A
    joint's flat length is where its two courses' flat sides overlap as laid
    (bagmodel.interfaces.course_flat_overlap: B − 2r in a column; a running-bond course's
    head joints interrupt it)."""
    from types import SimpleNamespace
    from bagmodel.geometry import placed_centres, rotation, stack_centres, stack_pitch, stack_pitch_x
    from bagmodel.interfaces import bed_joint_persistence, course_flat_overlap, course_joint_points
    s = case.summary or {}
    g = (s.get("parameters") or {}).get("geometry") or {}
    n = int(case.get("n_bags", 3))
    try:
        W = float(s.get("specimen_width_at_shear_m", s["specimen_width_m"]))
        Hs = float(s.get("specimen_height_at_shear_m", s["specimen_height_m"]))
        B, H, r, d = (float(g[k]) for k in ("bag_width_m", "bag_height_m", "corner_radius_m", "bag_particle_diameter_m"))
        cols = int(g.get("stack_columns", 1) or 1)
        geom = SimpleNamespace(bag_width=B, bag_height=H, corner_radius=r, bag_particle_diameter=d,
                               stack_columns=cols, bag_particles=int(g.get("bag_particles", 0) or 0))
    except (KeyError, TypeError, ValueError):
        return None
    cols = max(cols, 1)
    if n // cols < 2 or n % cols or (cols > 1 and geom.bag_particles < 4):
        return None
    delta = float(case.delta_deg)
    laid = stack_centres(n, stack_pitch(geom), cols, stack_pitch_x(geom))
    placed = placed_centres(geom, n, delta) if cols > 1 else laid @ rotation(delta).T
    flats = [course_flat_overlap(laid[k * cols:(k + 1) * cols, 0], laid[(k + 1) * cols:(k + 2) * cols, 0], B, r)
             for k in range(n // cols - 1)]
    c0 = s.get("bag_centroids_at_shear_m")
    if c0 and len(c0) == n:          # the joints where the shear starts, else as laid
        c0 = np.asarray(c0, float)
        c0 = c0 - c0.mean(axis=0) + placed.mean(axis=0)     # on the box's centre as laid
    else:
        c0 = placed
    ks = bed_joint_persistence(delta, W, Hs, flats, course_joint_points(c0, cols))
    return float(max(ks))


def closed_form_mechanism(case, inputs, B, H, phi_i_deg, phi_fill_deg=None):
    """What the closed form says of one case at its own measured inputs: dict(predicted
    ("wrapped_soil" or "interface_slip", bagmodel.theory.governing_mechanism_closed_form at the
    case's σ3, δ, the middle bag's T and wrapped-soil φ at failure, and the interfaces' φ_i),
    sigma1_eq11_kPa, sigma1_slip_kPa (inf where slip cannot happen), sigma1_sim_kPa,
    agrees).  A run that failed by a bag break agrees with "wrapped_soil": Eq. (11) is the
    wrapped soil's failure at the bag's tension, and a break is that tension's limit.

    With the fill's ``phi_fill_deg``, the same for the plane that is interface over the
    joints' persistence k (:func:`case_persistence`) and fill beyond their ends
    (bagmodel.theory.nonpersistent_plane): persistence, phi_nonpersistent_deg,
    sigma1_slip_nonpersistent_kPa, predicted_nonpersistent, agrees_nonpersistent (None
    without k).  None without the inputs."""
    phi, T = inputs["phi_wrapped_deg"], inputs["T_N_per_m"]
    if not all(x is not None and math.isfinite(x) for x in (phi, T, phi_i_deg)) or phi <= 0:
        return None
    f = failure_summary(case.series)
    s3 = float(f["sigma3_at_failure_kPa"]) * 1e3
    d = float(case.delta_deg)
    pred = theory.governing_mechanism_closed_form(s3, d, T, B, H, phi, phi_i_deg)
    try:
        s1_soil = float(theory.failure_sigma1(s3, d, T, B, H, phi)) / 1e3
    except ValueError:
        s1_soil = math.nan
    s1_slip = (s3 + float(theory.slip_deviator(s3, d, phi_i_deg))) / 1e3
    measured = inputs["mechanism"]
    as_closed = "wrapped_soil" if measured in ("wrapped_soil", "bag_break") else measured
    out = dict(predicted=pred, sigma1_eq11_kPa=s1_soil, sigma1_slip_kPa=s1_slip,
               sigma1_sim_kPa=float(f["sigma1_at_failure_kPa"]), agrees=bool(pred == as_closed),
               persistence=None, phi_nonpersistent_deg=None, sigma1_slip_nonpersistent_kPa=None,
               predicted_nonpersistent=None, agrees_nonpersistent=None)
    k = case_persistence(case) if phi_fill_deg is not None and math.isfinite(phi_fill_deg) else None
    if k is not None:
        _, phi_np = theory.nonpersistent_plane(phi_i_deg, phi_fill_deg, k)
        pred_np = theory.governing_mechanism_closed_form(s3, d, T, B, H, phi, phi_np)
        out.update(persistence=k, phi_nonpersistent_deg=phi_np,
                   sigma1_slip_nonpersistent_kPa=(s3 + float(theory.slip_deviator(s3, d, phi_np))) / 1e3,
                   predicted_nonpersistent=pred_np, agrees_nonpersistent=bool(pred_np == as_closed))
    return out


def eq9_series(case, B, H, eps1_min=0.005):
    """(ε1, relative residual, principal angle in deg) of the middle bag against Eq. (9) at
    every record from ``eps1_min`` on (before it the bag tension is too small for a relative
    measure to mean much), or None without wrapped-soil columns."""
    R = case.series
    n_bags = int(case.get("n_bags", 3))
    if R is None or n_bags < 1 or bag_columns(0)[0] not in R:
        return None
    mid = n_bags // 2
    cols = bag_columns(mid)
    e, res, ang = [], [], []
    for i in range(len(R["eps1"])):
        if R["eps1"][i] < eps1_min:
            continue
        c = eq9_comparison(tuple(float(R[k][i]) * 1e3 for k in cols[:3]), float(R["sigma1_kPa"][i]) * 1e3,
                           float(R["sigma3_kPa"][i]) * 1e3, float(R[cols[3]][i]),
                           float(R[bag_tension_column(mid)][i]), B, H)
        e.append(float(R["eps1"][i]))
        res.append(c["relative_residual"])
        ang.append(c["principal_angle_deg"])
    return np.array(e), np.array(res), np.array(ang)


def _fit_c_kPa(cases, phi_deg, delta):
    if not math.isfinite(phi_deg) or not cases:
        return math.nan
    env = _env.fit_states(_env.failure_states(cases), phi_deg, delta)
    fit = env.fixed
    return fit.c_Pa / 1e3 if fit is not None else math.nan


def _eq14_kPa(delta, T, B, H, phi):
    try:
        if not all(math.isfinite(x) for x in (T, B, H, phi)) or phi <= 0:
            return math.nan
        return float(theory.apparent_cohesion(delta, T, B, H, phi)) / 1e3
    except ValueError:
        return math.nan


def by_delta(results, calibration_phis=None, phi_i_deg=None):
    """dict δ -> the measured theory inputs of its complete cases (see the module docstring):
    n_cases, phi_wrapped_deg (mean) and per-bag means, T_N_per_m (mean of the middle bag at
    failure), cT_eq14_measured_phi_kPa, c_sim_at_phi_wrapped_kPa, their ratio, per seed the
    same with a t-interval of the ratio, eq9 residual and angle at failure (median, max),
    the mechanisms counted, and Eq. (14) and c_sim at each φ of ``calibration_phis``
    ({label: φ}): the ratio c_sim / Eq. (14) at each φ decomposes the shortfall by φ source.
    With the interfaces' ``phi_i_deg`` (analysis.interface_phi): per case the closed form's
    mechanism (:func:`closed_form_mechanism`), the share of cases it names right, and where it
    predicts slip, the measured σ1f over the slip closed form's; with the frictional box's φ
    among ``calibration_phis`` (the fill's φ in the specimen's own box), the same for the
    non-persistent plane (interface over the joints' persistence k, fill beyond:
    ``*_nonpersistent``), and σ1f over its slip strength for every case where it can slip."""
    B, H = bag_geometry(results)
    phi_fill = (calibration_phis or {}).get("frictional_box")
    out = {}
    for d in results.deltas:
        cases = results.bagged(d)
        rows = [(c, case_inputs(c, B, H)) for c in cases]
        rows = [(c, r) for c, r in rows if r is not None]
        if not rows:
            continue
        phis = np.array([r["phi_wrapped_deg"] for _, r in rows], float)
        Ts = np.array([r["T_N_per_m"] for _, r in rows], float)
        phi_w, T = float(np.nanmean(phis)), float(np.nanmean(Ts))
        c_eq14 = _eq14_kPa(d, T, B, H, phi_w)
        c_sim = _fit_c_kPa([c for c, _ in rows], phi_w, d)
        seeds = {}
        for c, r in rows:
            seeds.setdefault(c.seed, []).append((c, r))
        per_seed = {}
        for seed, sr in seeds.items():
            ph = float(np.nanmean([r["phi_wrapped_deg"] for _, r in sr]))
            t = float(np.nanmean([r["T_N_per_m"] for _, r in sr]))
            ce, cs = _eq14_kPa(d, t, B, H, ph), _fit_c_kPa([c for c, _ in sr], ph, d)
            per_seed[str(seed)] = dict(phi_wrapped_deg=ph, T_N_per_m=t, cT_eq14_measured_phi_kPa=ce,
                                       c_sim_at_phi_wrapped_kPa=cs, n_cases=len(sr),
                                       ratio=cs / ce if ce and math.isfinite(ce) and math.isfinite(cs) else math.nan)
        ratios = [v["ratio"] for v in per_seed.values() if math.isfinite(v["ratio"])]
        res = np.array([r["eq9_residual"] for _, r in rows], float)
        ang = np.array([r["eq9_angle_deg"] for _, r in rows], float)
        mech = {m: sum(r["mechanism"] == m for _, r in rows) for m in MECHANISMS}
        inter = [x for _, r in rows for x in r["interfaces"]]
        closed = [closed_form_mechanism(c, r, B, H, phi_i_deg, phi_fill) for c, r in rows] \
            if phi_i_deg is not None else []
        closed = [x for x in closed if x is not None]
        slip_ratio = [x["sigma1_sim_kPa"] / x["sigma1_slip_kPa"] for x in closed
                      if x["predicted"] == "interface_slip" and math.isfinite(x["sigma1_slip_kPa"])]
        closed_np = [x for x in closed if x["predicted_nonpersistent"] is not None]
        np_ratio = [x["sigma1_sim_kPa"] / x["sigma1_slip_nonpersistent_kPa"] for x in closed_np
                    if math.isfinite(x["sigma1_slip_nonpersistent_kPa"])]
        t_max = float(np.nanmean([r["T_link_max_N_per_m"] for _, r in rows]))
        out[d] = dict(
            n_cases=len(rows), phi_wrapped_deg=phi_w, T_link_max_N_per_m=t_max,
            tension_uniformity=T / t_max if t_max > 0 else math.nan,
            phi_wrapped_bags_deg=[float(np.nanmean([r["phi_bags_deg"][k] for _, r in rows]))
                                  for k in range(len(rows[0][1]["phi_bags_deg"]))],
            T_N_per_m=T, cT_eq14_measured_phi_kPa=c_eq14, c_sim_at_phi_wrapped_kPa=c_sim,
            ratio_sim_to_eq14=c_sim / c_eq14 if c_eq14 and math.isfinite(c_eq14) else math.nan,
            ratio_ci95=(seed_t_ci(ratios)["ci95"] if len(ratios) >= 2 else None), per_seed=per_seed,
            eq9_residual_median=float(np.nanmedian(res)), eq9_residual_max=float(np.nanmax(res)),
            eq9_angle_median_deg=float(np.nanmedian(ang)), eq9_angle_max_deg=float(np.nanmax(ang)),
            eq9_on_bag_axes_median=[float(np.nanmedian([r["eq9_on_bag_axes"][k] for _, r in rows]))
                                    if any(math.isfinite(r["eq9_on_bag_axes"][k]) for _, r in rows) else math.nan
                                    for k in range(3)],
            eq9_residual_kPa_mean=[float(np.nanmean([r["eq9_residual_kPa"][k] for _, r in rows])) for k in range(3)],
            mechanisms=mech,
            failure_paths={fp: sum(r["failure_path"] == fp for _, r in rows) for fp in FAILURE_PATHS},
            phi_i_deg=phi_i_deg,
            mechanisms_predicted=({m: sum(x["predicted"] == m for x in closed) for m in MECHANISMS[:2]}
                                  if closed else None),
            mechanism_agreement=(sum(x["agrees"] for x in closed) / len(closed)) if closed else None,
            sigma1_sim_over_slip_closed_form=[float(v) for v in slip_ratio] if closed else None,
            phi_fill_deg=phi_fill if closed_np else None,
            persistence=float(np.mean([x["persistence"] for x in closed_np])) if closed_np else None,
            phi_nonpersistent_deg_mean=(float(np.mean([x["phi_nonpersistent_deg"] for x in closed_np]))
                                        if closed_np else None),
            mechanisms_predicted_nonpersistent=({m: sum(x["predicted_nonpersistent"] == m for x in closed_np)
                                                 for m in MECHANISMS[:2]} if closed_np else None),
            mechanism_agreement_nonpersistent=(sum(x["agrees_nonpersistent"] for x in closed_np) / len(closed_np)
                                               if closed_np else None),
            sigma1_sim_over_nonpersistent_slip=[float(v) for v in np_ratio] if closed_np else None,
            interface_tau_over_sigma_n_mean=float(np.nanmean([x["tau_over_sigma_n"] for x in inter])) if inter else None,
            interface_fabric_share_mean=float(np.nanmean([x["fabric_share"] for x in inter])) if inter else None,
            cT_eq14_at_calibration_phi_kPa={k: _eq14_kPa(d, T, B, H, v) for k, v in (calibration_phis or {}).items()
                                            if v is not None and math.isfinite(v)},
            c_sim_at_calibration_phi_kPa={k: _fit_c_kPa([c for c, _ in rows], v, d)
                                          for k, v in (calibration_phis or {}).items()
                                          if v is not None and math.isfinite(v)},
        )
    for x in out.values():
        x["decomposition"] = decomposition(x)
    return out


def decomposition(x):
    """The shortfall of c_sim against Eq. (14) at the paper's φ, in measured factors (one δ's
    :func:`by_delta` entry): ratio(φ) = c_sim / Eq. (14), both at φ and the runs' own T.

        ratio(φ_frictional) = walls × wrapped_layer × ratio(φ_w),
        walls = ratio(φ_frictional) / ratio(φ_periodic),  wrapped_layer = ratio(φ_periodic) / ratio(φ_w),

    so "walls" is what the calibration box's walls take (against the wall-free fill), the
    "wrapped layer" what the soil inside a bag gives up against the free fill, and ratio(φ_w)
    what is left at the wrapped soil's own φ.  ``tension_uniformity`` = mean / largest link
    tension at failure (Eq. 14 is linear in T: the factor Eq. 14 would lose, read at the
    largest link's tension instead of the mean).  None where a φ is missing."""
    cs, ce = x.get("c_sim_at_calibration_phi_kPa") or {}, x.get("cT_eq14_at_calibration_phi_kPa") or {}

    def ratio(k):
        return cs[k] / ce[k] if k in cs and k in ce and ce[k] and math.isfinite(cs[k]) else None
    rf, rp, rw = ratio("frictional_box"), ratio("periodic"), x.get("ratio_sim_to_eq14")
    ok = all(v is not None and math.isfinite(v) and v != 0 for v in (rf, rp, rw))
    return dict(ratio_frictional=rf, ratio_periodic=rp, ratio_wrapped=rw,
                walls=rf / rp if ok else None, wrapped_layer=rp / rw if ok else None,
                tension_uniformity=x.get("tension_uniformity"))
