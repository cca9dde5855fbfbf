"""The accuracy map: one knob at a time around a reference setting.

This module computes the map: it loads the settings' folders, measures each setting,
pairs its differences from the reference over the seeds and chooses ``fast``.  Writing
it out (the tables, the frontier plot, the JSON and the command line
``/usr/bin/python3 -m analysis.accuracy_report``) is analysis/accuracy_report.py.

Layout (``make accuracy``): one folder per setting, ``results/accuracy/<setting>/``,
holding the cases that setting needs at one confining stress σ3 (normally 100 kPa):

* ``calib_s<σ3>``  the fill alone (no bags), which gives the fill's friction angle;
* ``d<δ>_s<σ3>``   three bags inclined at δ.

The settings are the ``accuracy`` study of ``bagmodel/studies.toml``, which declares for
each its knob and seed, the reference (``ref``), and which settings borrow a calibration.
Settings of the reference's knob at other seeds (``seed_N``) give the statistical spread;
every other setting moves one knob, and a knob at seed N (``<knob>_seed_N``) is paired
with the reference at seed N.  A setting declared with ``borrow_calibration`` (a knob
that does not touch the fill: bag particles, bag density) borrows the calibration of the
reference setting with the same seed.  A folder the study does not declare is still
read, as a knob of its own at seed 1 that borrows nothing.

Quantities per setting (SI inside, kPa and N/m in the outputs):

* strength and T of the middle bag at failure, δ = 0;
* c(δ) at one σ3 from the bagged and the fill strengths (:func:`single_stress_cohesion`);
* λ(30°), the stabilised T(30°)/T(0°) of ``analysis/tension.py`` (paper Eq. 15), and
  λ_f, the same ratio at failure;
* cost: body-steps of the δ = 0 case over the reference's (wall time on this shared
  machine swings with the load), and its wall time.

The choice of ``fast`` (:func:`choose`): the cheapest setting cheaper than the reference whose
paired differences from it are resolved inside their tolerances (95 % interval of the mean
over seeds wholly within): c(0°) and c(45°) within ``TOL_C_FRACTION`` × c_ref(0°), λ(30°)
within ``TOL_LAMBDA``, and whose inertial number at failure stays within ``INERTIAL_MAX``
(quasi-static).  Rate convergence
(:func:`rate_convergence`): halving the loading rate at the reference changes the
strength by less than ``TOL_RATE_STRENGTH_PCT``.
"""
from __future__ import annotations

import json
import math
import os

from bagmodel.cases import seed_sort_key
import numpy as np

from analysis.load import load_results
from analysis.tension import lambda_table
from bagmodel import studies

TOL_C_FRACTION = 0.10          # |Δc| ≤ 10 % of the reference c(0°)
TOL_LAMBDA = 0.05              # |Δλ(30°)| ≤ 0.05
TOL_RATE_STRENGTH_PCT = 5.0    # halving the rate moves strength < 5 % (our statement)
INERTIAL_MAX = 1e-3            # quasi-static: I at failure ≤ 1e-3 (the bound fast's rate was set by)
DELTAS_C = (0.0, 30.0, 45.0)


def fill_passive_coefficient(sigma1_fill, sigma3_fill):
    """K_p of the fill from one unbagged test, K_p = σ1f/σ3f (the strength expression under
    Eq. 2 with c = 0: the discs are cohesionless).  Stresses in Pa; returns (K_p, φ in degrees)."""
    s1, s3 = float(sigma1_fill), float(sigma3_fill)
    if not (s3 > 0 and s1 > s3):
        raise ValueError(f"fill strength sigma1={s1!r} Pa, sigma3={s3!r} Pa: need sigma1 > sigma3 > 0")
    kp = s1 / s3
    phi = math.degrees(math.asin((kp - 1.0) / (kp + 1.0)))
    return kp, phi


def single_stress_cohesion(sigma1_bag, sigma3_bag, kp):
    """Apparent cohesion of the bagged specimen at one σ3, from σ1f = σ3f K_p + 2c √K_p
    (paper, under Eq. 2): c = (σ1f − K_p σ3f)/(2 √K_p), with K_p of the fill at the same σ3
    (:func:`fill_passive_coefficient`), so c = (σ1f,bagged − σ1f,fill)/(2 √K_p) when the two σ3
    agree.  Stresses in Pa; returns c in Pa."""
    if not kp > 1.0:
        raise ValueError(f"K_p={kp!r} must be > 1")
    return (float(sigma1_bag) - kp * float(sigma3_bag)) / (2.0 * math.sqrt(kp))


def flat_parameters(summary):
    """The run's settings as one flat dict: ``numerics.*``, ``bag.*``, ``geometry.*`` and ``seed``
    (a preset's free-text description is left out: it is not a setting)."""
    out = {}
    p = (summary or {}).get("parameters") or {}
    for part in ("numerics", "bag", "geometry"):
        for k, v in (p.get(part) or {}).items():
            if not isinstance(v, (dict, list)) and k != "description":
                out[f"{part}.{k}"] = v
    if summary and "seed" in summary:
        out["seed"] = summary["seed"]
    return out


def differences(params, ref_params):
    """Settings whose value differs from the reference's: dict key -> value."""
    return {k: v for k, v in sorted(params.items()) if k in ref_params and ref_params[k] != v}


def _num(x):
    """x as a float, or None when it is missing or not finite (a NaN is never a measurement)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def accuracy_study(study=None):
    """The accuracy study (bagmodel.studies.Study): ``study`` itself, or the file's ``accuracy``."""
    return study if study is not None else studies.get("accuracy")


def role(name, study=None):
    """(knob, seed) of a setting as the study declares it; a setting the study does not
    declare is a knob of its own at seed 1."""
    r = accuracy_study(study).role(name)
    return r if r is not None else (name, 1)


def lender(name, study=None):
    """The setting whose calibration ``name`` borrows (declared in the study), or None."""
    return accuracy_study(study).lender(name)


def reference_name(ref=None, study=None):
    """The reference setting's name: ``ref`` when given, else the one the study declares."""
    return ref if ref is not None else accuracy_study(study).reference


def reference_repeats(metrics, ref, study=None):
    """The reference's own seed repeats present in ``metrics`` (its knob, another seed), sorted."""
    return sorted(k for k in metrics if k != ref and role(k, study)[0] == ref)


def _case_summary(rs, delta, sigma3):
    c = rs.case(delta, sigma3) if delta is not None else rs.case(0, sigma3, bags=0)
    return c if (c is not None and c.ok) else None


def load_settings(root):
    """dict setting name -> ResultSet of its folder (only folders holding at least one case)."""
    out = {}
    for name in sorted(os.listdir(root)):
        folder = os.path.join(root, name)
        if not os.path.isdir(folder):
            continue
        rs = load_results(folder, deltas="present", sigma3s=(), include_present=True)
        if rs.cases:
            out[name] = rs
    return out


def setting_metrics(rs, ref_rs=None):
    """Measured quantities of one setting (module docstring); None where a case is missing
    or a value is not a finite number.

    ref_rs: the reference's ResultSet, whose calibration is borrowed when ``rs`` has none
    (pass it only for a setting the study declares with borrow_calibration)."""
    sig = sorted(rs.sigma3s)
    s3 = sig[0] if sig else math.nan
    d0 = _case_summary(rs, 0.0, s3)
    calib = _case_summary(rs, None, s3)
    calib_from = "own"
    if calib is None and ref_rs is not None:
        calib, calib_from = _case_summary(ref_rs, None, s3), os.path.basename(os.path.normpath(ref_rs.root))
    if calib is None:
        calib_from = None
    m = dict(sigma3_kPa=s3, calib_from=calib_from, phi_fill_deg=None,
             strength_kPa=None, strength_peak_raw_kPa=None, T_N_per_m=None, failure=None, wall_s=None, steps=None, n_bodies=None,
             dt_s=None, inertial_number=None, sigma3_error_max_pct=None,
             overrides=next((c.summary.get("overrides") for c in rs.complete()), None),
             seed=next((c.summary.get("seed") for c in rs.complete()), None),
             c_kPa={}, lambda30=None, lambda30_stabilised=None, lambda30_f=None,
             cases=sorted(c.name for c in rs.complete()),
             params=flat_parameters(next((c.summary for c in rs.complete()), None)))
    if d0 is not None:
        s = d0.summary
        m.update(strength_kPa=_num(s.get("strength_kPa")), T_N_per_m=_num(s.get("T_mid_at_failure_N_per_m")),
                 strength_peak_raw_kPa=_num(s.get("strength_peak_raw_kPa")),
                 failure=s.get("failure"), wall_s=s.get("wall_s"), steps=s.get("steps"),
                 n_bodies=s.get("n_bodies"), dt_s=s.get("dt_s"), inertial_number=s.get("inertial_number"),
                 sigma3_error_max_pct=s.get("sigma3_error_max_pct"), overrides=s.get("overrides"),
                 seed=s.get("seed"))
    s1f, s3f = (_num(calib.get("sigma1_at_failure_kPa")), _num(calib.get("sigma3_at_failure_kPa"))) \
        if calib is not None else (None, None)
    if s1f is not None and s3f is not None:
        try:
            kp, phi = fill_passive_coefficient(1e3 * s1f, 1e3 * s3f)
        except ValueError as exc:
            raise ValueError(f"{calib.folder}: {exc}") from None
        m["phi_fill_deg"] = phi
        for d in DELTAS_C:
            c = _case_summary(rs, d, s3)
            s1, s3b = (_num(c.get("sigma1_at_failure_kPa")), _num(c.get("sigma3_at_failure_kPa"))) \
                if c is not None else (None, None)
            if s1 is not None and s3b is not None:
                m["c_kPa"][d] = 1e-3 * single_stress_cohesion(1e3 * s1, 1e3 * s3b, kp)
    c30 = _case_summary(rs, 30.0, s3)
    if d0 is not None and c30 is not None:
        table, _ = lambda_table(rs)
        key = next((k for k in sorted(table, key=lambda k: seed_sort_key(k[2]))
                    if k[:2] == (30.0, s3)), None)
        if key is not None:
            _, pl = table[key]
            m["lambda30"] = _num(pl.value)
            m["lambda30_stabilised"] = pl.stabilised if m["lambda30"] is not None else None
        T0, T30 = _num(d0.get("T_mid_at_failure_N_per_m")), _num(c30.get("T_mid_at_failure_N_per_m"))
        if T0 and T30 is not None:
            m["lambda30_f"] = T30 / T0
    return m


def _pct(a, b):
    return None if a is None or b is None or not b else 100.0 * (a - b) / b


def compare(metrics, ref=None, study=None):
    """Add differences from the reference and the cost ratio to every setting's metrics (in place)."""
    r = metrics[reference_name(ref, study)]
    c_ref0 = r["c_kPa"].get(0.0)
    for m in metrics.values():
        m["d_strength_pct"] = _pct(m["strength_kPa"], r["strength_kPa"])
        m["d_strength_raw_pct"] = _pct(m["strength_peak_raw_kPa"], r["strength_peak_raw_kPa"])
        m["d_T_pct"] = _pct(m["T_N_per_m"], r["T_N_per_m"])
        m["d_c_kPa"] = {d: m["c_kPa"][d] - r["c_kPa"][d] for d in m["c_kPa"] if d in r["c_kPa"]}
        m["d_c0_pct"] = _pct(m["c_kPa"].get(0.0), c_ref0)
        m["d_lambda30"] = (m["lambda30"] - r["lambda30"]
                           if m["lambda30"] is not None and r["lambda30"] is not None else None)
        ok = m["steps"] and m["n_bodies"] and r["steps"] and r["n_bodies"]
        m["cost_ratio"] = (m["steps"] * m["n_bodies"]) / (r["steps"] * r["n_bodies"]) if ok else None
    return metrics


def seed_spread(metrics, ref=None, study=None):
    """Sample mean and std over the reference and its seed_* repeats of strength, T at failure,
    c(0°), c(45°) and λ(30°), each where at least two repeats have it; None if none has."""
    ref = reference_name(ref, study)
    keys = [ref] + reference_repeats(metrics, ref, study)
    out = {}
    for q, get in (("strength_kPa", lambda m: m["strength_kPa"]), ("T_N_per_m", lambda m: m["T_N_per_m"]),
                   ("c0_kPa", lambda m: m["c_kPa"].get(0.0)), ("c45_kPa", lambda m: m["c_kPa"].get(45.0)),
                   ("lambda30", lambda m: m["lambda30"])):
        v = np.array([get(metrics[k]) for k in keys if k in metrics and get(metrics[k]) is not None], float)
        if v.size >= 2:
            out[q] = dict(n=int(v.size), mean=float(v.mean()), std=float(v.std(ddof=1)),
                          cv_pct=float(100 * v.std(ddof=1) / abs(v.mean())) if v.mean() else None)
    return out or None


def rate_convergence(metrics, tol_pct=TOL_RATE_STRENGTH_PCT, ref=None, half=None, study=None):
    """Halving the loading rate at the reference: Δ strength (%) at δ = 0 against tol_pct, and
    Δc(δ) (kPa) where both have it.  With seed repeats (rate_half_seed_N) the differences are the
    paired means over the seeds (:func:`paired`), with their sample std.  None when either run
    is missing.  ``half``: default the study's ``rate_half`` setting."""
    ref = reference_name(ref, study)
    half = half if half is not None else accuracy_study(study).rate_half
    if half not in metrics or metrics[half]["strength_kPa"] is None or metrics[ref]["strength_kPa"] is None:
        return None
    h = metrics[half]
    p = paired(metrics, ref, study).get(half)
    d = p["d_strength_pct"] if p and p["d_strength_pct"] is not None else h["d_strength_pct"]
    return dict(d_strength_pct=d, d_strength_sd_pct=p["d_strength_sd_pct"] if p else None,
                n_seeds=p["n"] if p else 1, tol_pct=tol_pct, converged=bool(abs(d) < tol_pct),
                d_strength_raw_pct=h["d_strength_raw_pct"],
                d_c_kPa=p["d_c_kPa"] if p else h["d_c_kPa"], d_c_sd_kPa=p["d_c_sd_kPa"] if p else {},
                inertial_number_ref=metrics[ref]["inertial_number"],
                inertial_number_half=h["inertial_number"])


def passes(m, c_ref0, tol_c=TOL_C_FRACTION, tol_lambda=TOL_LAMBDA, inertial_max=INERTIAL_MAX, resolved=True):
    """(passes, reasons): does a setting keep c(0°), c(45°) within tol_c·c_ref(0°) and λ(30°)
    within tol_lambda of the reference, and its shear quasi-static (inertial number at
    failure ``inertial_number`` ≤ inertial_max, where it is known)?

    With ``resolved`` (the rule that chooses ``fast``) each difference must be resolved
    inside its tolerance: the 95 % interval of its paired mean (``d_c_ci95_kPa``,
    ``d_lambda30_ci95``, :func:`paired_interval`) lies wholly within it (:func:`resolution`);
    a mean within the tolerance whose interval straddles a bound, or one seed without an
    interval, is unresolved and does not pass.  Without it the means alone are judged.
    A quantity not measured fails with its reason."""
    why = []
    inertial = _num(m.get("inertial_number"))
    if inertial is not None and inertial_max is not None and inertial > inertial_max:
        why.append(f"I at failure = {inertial:.2g}, beyond the quasi-static {inertial_max:g}")
    lim = tol_c * abs(c_ref0)
    checks = [(f"c({d:g}°)", f"Δc({d:g}°)", _num(m["d_c_kPa"].get(d)), (m.get("d_c_ci95_kPa") or {}).get(d),
               lim, "+.1f", " kPa") for d in (0.0, 45.0)]
    checks.append(("λ(30°)", "Δλ(30°)", _num(m["d_lambda30"]), m.get("d_lambda30_ci95"), tol_lambda, "+.2f", ""))
    for name, dname, mean, ci, tol, fmt, unit in checks:
        if mean is None:
            why.append(f"{name} not measured")
        elif abs(mean) > tol:
            why.append(f"{dname} = {mean:{fmt}}{unit}, beyond ±{tol:{fmt.lstrip('+')}}")
        elif resolved:
            r = resolution(ci, tol)
            if r is None:
                why.append(f"{dname} = {mean:{fmt}}{unit} from one seed: unresolved")
            elif r != "inside":
                why.append(f"{dname} = {mean:{fmt}}{unit}, 95 % interval [{ci[0]:{fmt}}, {ci[1]:{fmt}}] "
                           f"crosses ±{tol:{fmt.lstrip('+')}}: unresolved")
    return (not why), why


def paired(metrics, ref=None, study=None):
    """Paired differences knob − reference over the seeds both have, by the (knob, seed) the study
    declares: a knob's setting at seed N is paired with the reference's at seed N (same packing and
    consolidated state), e.g. rate_x2_seed_2 with seed_2 and rate_x2 with ref.  dict knob -> dict(n, seeds,
    d_c_kPa {δ: mean}, d_c_sd_kPa {δ: sd}, d_c_n {δ: seeds averaged}, d_c_ci95_kPa {δ: [low, high]
    or None}, d_lambda30, d_lambda30_sd, d_lambda30_n, d_lambda30_ci95, d_strength_pct,
    d_strength_sd_pct, cost_ratio, inertial_number (the largest over the seeds)); the intervals
    are :func:`paired_interval`; each mean is over the seeds
    that measured that quantity; sd is the sample std of the paired differences (None with one)."""
    ref = reference_name(ref, study)
    refs = {}
    groups = {}
    for k in metrics:
        base, seed = role(k, study)
        (refs if base == ref else groups.setdefault(base, {}))[seed] = k
    out = {}
    for base, by_seed in groups.items():
        seeds = sorted(sd for sd in by_seed if sd in refs)
        if not seeds:
            continue

        def diffs(get):
            v = [get(metrics[by_seed[sd]]) - get(metrics[refs[sd]]) for sd in seeds
                 if get(metrics[by_seed[sd]]) is not None and get(metrics[refs[sd]]) is not None]
            return v

        def stats(v):
            if not v:
                return None, None
            return float(np.mean(v)), (float(np.std(v, ddof=1)) if len(v) > 1 else None)
        dc, dcs, nc, dci = {}, {}, {}, {}
        for d in DELTAS_C:
            v = diffs(lambda m, d=d: m["c_kPa"].get(d))
            mu, sd = stats(v)
            if mu is not None:
                dc[d], dcs[d], nc[d], dci[d] = mu, sd, len(v), paired_interval(v)
        vl = diffs(lambda m: m["lambda30"])
        lam, lam_sd = stats(vl)
        st = [100 * (metrics[by_seed[sd]]["strength_kPa"] - metrics[refs[sd]]["strength_kPa"])
              / metrics[refs[sd]]["strength_kPa"] for sd in seeds
              if metrics[by_seed[sd]]["strength_kPa"] is not None and metrics[refs[sd]]["strength_kPa"]]
        stm, sts = stats(st)
        costs = [metrics[by_seed[sd]]["cost_ratio"] for sd in seeds if metrics[by_seed[sd]]["cost_ratio"]]
        inertial = [_num(metrics[by_seed[sd]].get("inertial_number")) for sd in seeds]
        inertial = [x for x in inertial if x is not None]
        out[base] = dict(n=len(seeds), seeds=seeds, d_c_kPa=dc, d_c_sd_kPa=dcs, d_c_n=nc, d_c_ci95_kPa=dci,
                         d_lambda30=lam, d_lambda30_sd=lam_sd, d_lambda30_n=len(vl),
                         d_lambda30_ci95=paired_interval(vl), d_strength_pct=stm, d_strength_sd_pct=sts,
                         cost_ratio=float(np.mean(costs)) if costs else None,
                         inertial_number=max(inertial) if inertial else None)
    return out


def paired_interval(diffs, level=0.95):
    """Student-t interval of the mean of paired differences d_i (knob − reference at seed i):
    mean ± t_{(1+level)/2, n−1} · sd / √n, [low, high]; None with fewer than two seeds.
    (Below 30 seeds the t-interval keeps its coverage and the bootstrap does not:
    analysis/coverage.py.)"""
    from scipy import stats as st
    v = np.asarray([x for x in diffs if x is not None and math.isfinite(x)], float)
    if v.size < 2:
        return None
    half = float(st.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))
    return [float(v.mean()) - half, float(v.mean()) + half]


def resolution(interval, tol):
    """Is a paired difference resolved against the tolerance ±tol?  "inside" when its whole
    95 % interval lies within ±tol, "outside" when it lies wholly beyond, "unresolved" when it
    straddles a bound, None without an interval."""
    if interval is None:
        return None
    lo, hi = interval
    if -tol <= lo and hi <= tol:
        return "inside"
    if hi < -tol or lo > tol:
        return "outside"
    return "unresolved"


def reference_c0(metrics, ref=None, study=None):
    """c(0°) of the reference: the mean over ref and its seed repeats where they have it, kPa."""
    ref = reference_name(ref, study)
    v = [m["c_kPa"][0.0] for k, m in metrics.items() if role(k, study)[0] == ref and 0.0 in m["c_kPa"]]
    return float(np.mean(v)) if v else None


def choose(metrics, ref=None, tol_c=TOL_C_FRACTION, tol_lambda=TOL_LAMBDA, study=None, resolved=True):
    """The cheapest setting cheaper than the reference (cost ratio < 1) that passes (:func:`passes`);
    the reference itself when none does.  A knob is judged on its paired differences over
    the seeds (:func:`paired`); with ``resolved`` (the default, the rule) each must be
    resolved inside its tolerance, so a knob run at one seed never passes; without it, on the
    means (one seed: its single difference).  The c tolerance is tol_c × the reference's c(0°) averaged over its
    seeds.  Returns (name, verdicts) where verdicts maps every candidate knob with a cost to
    (passes, reasons, cost_ratio, n_seeds), n_seeds being the fewest seeds behind any judged
    quantity.  λ(30°) enters whether or not its plateau was flagged stabilised (the table
    marks a drifting one with *)."""
    ref = reference_name(ref, study)
    c_ref0 = reference_c0(metrics, ref, study)
    if c_ref0 is None:
        raise ValueError("the reference has no c(0°): it needs calib and d0 cases")
    pairs = paired(metrics, ref, study)
    verdicts = {}
    for k, p in pairs.items():
        if p["cost_ratio"] is None:
            continue
        ok, why = passes(p, c_ref0, tol_c, tol_lambda, resolved=resolved)
        n_judged = min([p["d_c_n"].get(0.0, 0), p["d_c_n"].get(45.0, 0), p["d_lambda30_n"]])
        verdicts[k] = (ok, why, p["cost_ratio"], n_judged)
    cheaper = sorted((v[2], k) for k, v in verdicts.items() if v[0] and v[2] < 1.0)
    return (cheaper[0][1] if cheaper else ref), verdicts


LINK_VARIANTS = (("python", "Python engine (the law)"),
                 ("python_perturbed", "Python engine, one disc moved 1e-9 m (chaotic spread)"),
                 ("python_eta0", "Python engine without dashpot"),
                 ("native", "native WirePM links"))


def link_backend(root):
    """The paired link-backend comparison (yade_scripts/native_compare.py) in <root>/link_backend/,
    or None: list of rows (variant, label, strength_kPa, d_strength_pct, T_N_per_m, d_T_pct,
    d_mean_deviator_pct, d_mean_T_pct, shear_wall_ratio) with differences from the Python engine."""
    folder = os.path.join(root, "link_backend")
    if not os.path.isdir(folder):
        return None
    files = sorted(f for f in os.listdir(folder) if f.startswith("native_vs_python_") and f.endswith(".json"))
    if not files:
        return None
    with open(os.path.join(folder, files[0])) as fh:
        res = json.load(fh)
    p = res["python"]
    rows = []
    for v, label in LINK_VARIANTS:
        if v not in res:
            continue
        r, d = res[v], res.get("difference_vs_python", {}).get(v, {})
        rows.append(dict(variant=v, label=label, strength_kPa=r["strength_kPa"], failure=r.get("failure"),
                         d_strength_pct=d.get("strength_pct", 0.0), T_N_per_m=r["T_mid_at_failure_N_per_m"],
                         d_T_pct=d.get("T_mid_at_failure_pct", 0.0),
                         d_mean_deviator_pct=d.get("mean_deviator_window_pct", 0.0),
                         d_mean_T_pct=d.get("mean_T_mid_window_pct", 0.0),
                         shear_wall_ratio=r["shear_wall_s"] / p["shear_wall_s"] if p.get("shear_wall_s") else None))
    return dict(file=os.path.join(folder, files[0]), window_eps1=res.get("window_eps1"),
                overrides=res.get("overrides", {}), rows=rows)


if __name__ == "__main__":      # the command line moved with the writing of the map
    import sys
    print("error: the accuracy map's command line is "
          "`python3 -m analysis.accuracy_report <folder> [--doc FILE]`", file=sys.stderr)
    sys.exit(2)
