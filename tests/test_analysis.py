"""Tests of the analysis package on recorded smoke runs and synthetic results; no YADE.

Fixtures: tests/fixtures/smoke/ (made by tests/fixtures/make_smoke_fixtures.sh).
Synthetic results folders are written into tmp_path with known c, phi and lambda.
"""
import json
import math
import os
import shutil

import numpy as np
import pytest

from analysis import figures, load, report, run, study as study_mod, tension
from bagmodel.records import write_csv, write_json

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SMOKE = os.path.join(HERE, "fixtures", "smoke")
NOTEBOOK = os.path.join(ROOT, "analysis", "notebooks", "soilbag_inclined.ipynb")
CONTRACT_KEYS = ("c_kPa", "c_stderr_kPa", "phi_deg", "lambda", "cT_eq14_kPa", "cT_eq19_kPa")
B, H = 0.4, 0.1


def kp(phi_deg):
    s = math.sin(math.radians(phi_deg))
    return (1 + s) / (1 - s)


# ------------------------------------------------------------- synthetic results

def write_case(root, delta, sigma3, strength_kPa, T_of_eps, bags=3, status="complete",
               eps_max=0.15, n=61, noise=0.0, seed=0, packing_seed=None):
    """One synthetic case folder with series.csv and summary.json (contract columns/keys).

    T_of_eps : function eps1 -> T_mid (N/m); deviator rises linearly to the strength at
    0.6 eps_max and holds it (so its 1 %-window mean, bagmodel/strength.py, peaks at the strength).
    """
    name = f"calib_s{sigma3:g}" if bags == 0 else f"d{delta:g}_s{sigma3:g}"
    if packing_seed is not None:
        name += f"_seed{packing_seed}"
    folder = os.path.join(root, name)
    os.makedirs(folder, exist_ok=True)
    eps = np.linspace(0.0, eps_max, n)
    rng = np.random.default_rng(seed)
    dev = strength_kPa * np.minimum(eps / (0.6 * eps_max), 1.0)   # rises, then holds its strength
    T = np.array([T_of_eps(e) for e in eps]) if bags else np.zeros(n)
    T = T * (1 + noise * rng.standard_normal(n))
    cols = {"step": np.arange(n) * 100, "time_s": eps, "eps1": eps, "eps_v": 0.1 * eps,
            "sigma1_kPa": sigma3 + dev, "sigma3_kPa": np.full(n, float(sigma3)),
            "sigma3_left_kPa": np.full(n, float(sigma3)), "sigma3_right_kPa": np.full(n, float(sigma3)),
            "deviator_kPa": dev, "T_mid_N_per_m": T, "broken_links": np.zeros(n, int),
            "unbalanced_force": np.full(n, 0.01), "inertial_number": np.full(n, 1e-4),
            "kinetic_energy_J": np.full(n, 1e-3)}
    if bags:
        for b in range(3):
            cols[f"T_bag{b}_N_per_m"] = T
    write_csv(os.path.join(folder, "series.csv"), cols)
    summary = {"delta_deg": float(delta), "sigma3_kPa": float(sigma3), "preset": "synthetic",
               "n_bags": bags, "seed": 1, "status": status, "strength_kPa": float(strength_kPa),
               "eps1_at_failure": eps_max, "failure": "peak",
               "T_mid_at_failure_N_per_m": float(T[-1]), "T_bags_at_failure_N_per_m": [float(T[-1])] * 3,
               "sigma1_at_failure_kPa": sigma3 + strength_kPa, "sigma3_at_failure_kPa": float(sigma3),
               "steps": 1000, "dt_s": 1e-6, "wall_s": 10.0, "n_bodies": 100, "inertial_number": 1e-4,
               "sigma3_error_max_pct": 0.5, "broken_links_final": 0, "git_rev": "synthetic",
               "yade_version": "none", "message": "" if status == "complete" else "synthetic blow-up",
               "parameters": {"geometry": {"bag_width_m": B, "bag_height_m": H},
                              "numerics": {"damping_scale": 0.05}}}
    write_json(os.path.join(folder, "summary.json"), summary)
    return folder


PHI_FILL = 30.0
C_BY_DELTA = {0.0: 50.0, 30.0: 20.0, 45.0: 4.0}       # kPa, the cohesions to recover
LAMBDA_TRUE = {30.0: 0.4, 45.0: 0.1}                  # plateau of T(delta)/T(0)


def T0(e):
    return 20000.0 * e                                # N/m, delta = 0


def T_delta(lam):
    """T(delta) = T0 until 2 %, then a linear change to lam*T0 at 4 %, lam*T0 beyond."""
    def f(e):
        w = min(max((e - 0.02) / 0.02, 0.0), 1.0)
        return T0(e) * ((1 - w) + w * lam)
    return f


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    root = str(tmp_path_factory.mktemp("synthetic") / "synthetic")
    for s3 in (100.0, 200.0, 300.0):
        write_case(root, 0, s3, (kp(PHI_FILL) - 1) * s3, None, bags=0)
        for d, c in C_BY_DELTA.items():
            s1 = kp(PHI_FILL) * s3 + 2 * c * math.sqrt(kp(PHI_FILL))
            T = T0 if d == 0 else T_delta(LAMBDA_TRUE[d])
            write_case(root, d, s3, s1 - s3, T)
    return root


# ------------------------------------------------------------- envelopes

def test_fixture_envelopes_finite():
    st = study_mod.analyse(SMOKE)
    for d in (0.0, 45.0):
        env = st.envelopes[d]
        assert env.states.n == 3
        for fit in (env.free, env.fixed):
            assert fit is not None
            assert math.isfinite(fit.c_Pa) and math.isfinite(fit.c_stderr_Pa) and fit.c_stderr_Pa > 0
            assert 0 < fit.phi_deg < 90
        assert math.isfinite(env.free.phi_stderr_deg)


def test_synthetic_envelopes_exact(synthetic):
    st = study_mod.analyse(synthetic, deltas="present")
    assert st.results.deltas == (0.0, 30.0, 45.0)
    assert st.calibration.free.phi_deg == pytest.approx(PHI_FILL, abs=1e-9)
    assert st.calibration.free.c_Pa == pytest.approx(0.0, abs=1e-6)
    assert st.phi_fixed_deg == pytest.approx(PHI_FILL)
    for d, c in C_BY_DELTA.items():
        env = st.envelopes[d]
        assert env.fixed.c_Pa / 1e3 == pytest.approx(c, rel=1e-9)
        assert env.free.c_Pa / 1e3 == pytest.approx(c, rel=1e-6)
        assert env.free.phi_deg == pytest.approx(PHI_FILL, abs=1e-6)
        assert env.fixed.c_stderr_Pa == pytest.approx(0.0, abs=1e-6)


# ------------------------------------------------------------- lambda

def test_plateau_of_known_series():
    e = np.linspace(0.0, 0.15, 301)
    lam = np.where(e < 0.03, 1.0 - (e / 0.03) * 0.5, 0.5)
    p = tension.plateau(e, lam)
    # the plateau starts where lambda enters the +-0.05 band (0.55 at eps1 = 2.7 %), so the
    # few in-band points of the approach bias the mean slightly upwards
    assert p.value == pytest.approx(0.5, abs=2e-3)
    assert p.stabilised
    assert 0.026 <= p.eps_a <= 0.03


def test_plateau_drifting_is_flagged():
    e = np.linspace(0.0, 0.15, 301)
    p = tension.plateau(e, 1.0 - 4 * e)           # never settles
    assert not p.stabilised
    assert p.value == pytest.approx(np.mean((1.0 - 4 * e)[e >= 0.075]), rel=1e-6)


def test_synthetic_lambda_recovered(synthetic):
    st = study_mod.analyse(synthetic, deltas="present")
    for d, lam in LAMBDA_TRUE.items():
        for s3 in (100.0, 200.0, 300.0):
            ls, p = st.lambda_table[(d, s3, None)]     # the fixtures' folders name no seed
            assert p.stabilised
            assert p.value == pytest.approx(lam, abs=2e-3)
            ef = st.results.case(0, s3).get("eps1_at_failure")       # the grid ends there
            assert 0.6 * 0.15 + 0.005 - 0.15 / 60 <= ef <= 0.15        # window on the plateau
            assert ls.eps_start == pytest.approx(0.10 * ef, abs=ef / 300)  # T0 reaches 10 % of max
        summ = st.lambda_summary[d]
        assert summ.mean == pytest.approx(lam, abs=2e-3) and summ.n == 3
    # least squares a over delta > 0: only 30 deg has cos 2delta != 0
    l30, l45 = st.lambda_summary[30.0].mean, st.lambda_summary[45.0].mean
    assert st.cos_fit.a == pytest.approx(l30 / 0.5, rel=1e-9)
    rms = math.sqrt(((l30 - 0.5) ** 2 + (l45 - 0.0) ** 2) / 2)
    assert st.cos_fit.rms_cos2delta == pytest.approx(rms, rel=1e-9)


def test_lambda_starts_after_T0_guard():
    class C:   # minimal stand-in for load.Case
        def __init__(self, T, d):
            e = np.linspace(0, 0.15, 31)
            self.series = {"eps1": e, "T_mid_N_per_m": np.array([T(x) for x in e]),
                           "broken_links": np.zeros(31)}
            self.delta_deg, self.sigma3_kPa = d, 100.0

        def get(self, key, default=math.nan):
            return {"failure": "peak", "eps1_at_failure": 0.15}.get(key, default)

    ls = tension.lambda_series(C(T0, 0), C(T_delta(0.5), 30), start_fraction=0.2)
    assert np.all(np.isnan(ls.lam[ls.eps1 < 0.2 * 0.15 - 1e-12]))
    assert np.isfinite(ls.lam[ls.eps1 >= 0.2 * 0.15 + 1e-12]).all()


# ------------------------------------------------------------- report, contract

@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    """The whole analysis on a copy of the smoke fixtures (figures included)."""
    root = str(tmp_path_factory.mktemp("smoke") / "smoke")
    shutil.copytree(SMOKE, root)
    assert run.main([root]) == 0
    return root


def _strict_json(path):
    def bad(x):
        raise ValueError(f"non-JSON constant {x}")
    with open(path) as fh:
        return json.loads(fh.read(), parse_constant=bad)


def test_report_and_contract_keys(smoke_run):
    out = os.path.join(smoke_run, "analysis")
    text = open(os.path.join(out, "report.md")).read()
    assert "## Envelopes and theory per inclination" in text and "| 45 |" in text
    assert "copied from an identical earlier run" not in text     # no fixture summary names a donor
    data = _strict_json(os.path.join(out, "envelopes.json"))
    assert data["preset"] == "smoke"
    for key in ("0", "45"):
        entry = data["deltas"][key]
        for k in CONTRACT_KEYS + ("T_N_per_m", "T_v_N_per_m"):
            assert k in entry, k
        assert entry["c_kPa"] is not None and entry["cT_eq14_kPa"] is not None
    assert data["deltas"]["0"]["lambda"] == 1.0
    assert data["deltas"]["30"]["c_kPa"] is None          # no d30 fixtures: null, not NaN


def test_report_counts_the_cases_copied_from_another_study(tmp_path):
    root = str(tmp_path / "smoke")
    shutil.copytree(SMOKE, root)
    folder = sorted(d for d in os.listdir(root) if d.startswith("d0_"))[0]
    path = os.path.join(root, folder, "summary.json")
    with open(path) as fh:
        s = json.load(fh)
    s["reused_from"] = "accuracy/ref/" + folder
    with open(path, "w") as fh:
        json.dump(s, fh)
    assert run.main([root, "--no-figures"]) == 0
    text = open(os.path.join(root, "analysis", "report.md")).read()
    n = len([d for d in os.listdir(root) if os.path.isfile(os.path.join(root, d, "summary.json"))])
    assert "- copied from an identical earlier run (same case, parameters and mechanics; `reused_from` in their " \
           f"summary.json; their wall time above was spent there): 1 of the {n} complete cases" in text


def test_synthetic_report_values(synthetic, tmp_path):
    out = str(tmp_path / "an")
    assert run.main([synthetic, "--out", out, "--deltas", "present", "--no-figures"]) == 0
    data = _strict_json(os.path.join(out, "envelopes.json"))
    assert data["calibration"]["phi_deg"] == pytest.approx(PHI_FILL)
    for d, c in C_BY_DELTA.items():
        e = data["deltas"][report.delta_key(d)]
        assert e["c_kPa"] == pytest.approx(c, rel=1e-9)
        assert e["phi_deg"] == pytest.approx(PHI_FILL)
    assert data["deltas"]["30"]["lambda"] == pytest.approx(0.4, abs=2e-3)
    # Eq. (14) with T(30) and Eq. (19) with T_v, phi = calibration phi
    from bagmodel import theory
    # T_v and T(30): means over sigma3 of T at each case's failure strain (T is linear in eps1
    # there, so its 1 % window mean is T at that strain)
    rs = load.load_results(synthetic)
    Tv = np.mean([T0(rs.case(0, s3).get("eps1_at_failure")) for s3 in (100, 200, 300)])
    T30 = np.mean([T_delta(0.4)(rs.case(30, s3).get("eps1_at_failure")) for s3 in (100, 200, 300)])
    assert data["deltas"]["30"]["cT_eq14_kPa"] == pytest.approx(
        theory.apparent_cohesion(30, T30, B, H, PHI_FILL) / 1e3, rel=1e-9)
    assert data["deltas"]["30"]["cT_eq19_kPa"] == pytest.approx(
        theory.apparent_cohesion_inclined(30, Tv, B, H, PHI_FILL) / 1e3, rel=1e-9)
    assert data["not_complete"] == []


def _missing_section(text):
    return text.split("## Missing or failed cases", 1)[1].split("## Figures", 1)[0]


def test_missing_case_is_named(tmp_path):
    root = str(tmp_path / "smoke")
    shutil.copytree(SMOKE, root)
    shutil.rmtree(os.path.join(root, "d45_s200"))
    assert run.main([root, "--no-figures"]) == 0
    section = _missing_section(open(os.path.join(root, "analysis", "report.md")).read())
    assert "`d45_s200` | **missing**" in section
    data = _strict_json(os.path.join(root, "analysis", "envelopes.json"))
    assert data["deltas"]["45"]["n_cases"] == 2
    assert {"case": "d45_s200", "status": "missing"}.items() <= next(
        p for p in data["not_complete"] if p["case"] == "d45_s200").items()


def test_failed_case_is_named(tmp_path):
    root = str(tmp_path / "smoke")
    shutil.copytree(SMOKE, root)
    path = os.path.join(root, "d0_s300", "summary.json")
    s = json.load(open(path))
    s["status"], s["failure"], s["message"] = "blowup", "blowup", "kinetic energy exploded"
    json.dump(s, open(path, "w"))
    open(os.path.join(root, "d0_s300", "run.log"), "w").write("blew up\n")
    assert run.main([root, "--no-figures"]) == 0
    section = _missing_section(open(os.path.join(root, "analysis", "report.md")).read())
    assert "`d0_s300` | **blowup** | kinetic energy exploded" in section
    assert os.path.join(root, "d0_s300", "run.log") in section
    st = study_mod.analyse(root)
    assert st.envelopes[0.0].states.n == 2 and "d0_s300" not in st.envelopes[0.0].states.names


def test_incomplete_case_without_summary(tmp_path):
    root = str(tmp_path / "r")
    os.makedirs(os.path.join(root, "d30_s100"))
    res = load.load_results(root)
    assert res.cases["d30_s100"].status == "incomplete"
    assert all(c.status in ("missing", "incomplete") for c in res.cases.values())
    st = study_mod.study_from_results(res)            # nothing to fit: no crash
    assert st.envelopes[30.0].primary is None


def test_figures_written(smoke_run):
    out = os.path.join(smoke_run, "analysis")
    for name, _ in figures.FIGURES:
        p = os.path.join(out, name)
        assert os.path.exists(p) and os.path.getsize(p) > 10_000, name
    text = open(os.path.join(out, "report.md")).read()
    assert "not drawn" not in text.lower()
    # each figure inline under its own heading, after one sentence naming what to look for
    figs = text.split("## Figures", 1)[1]
    for name, caption in figures.FIGURES:
        block = figs.split(f"### {caption}\n", 1)[1].split("\n### ", 1)[0]
        paper_fig, _ = report.FIGURE_NOTES[name]
        assert block.lstrip().startswith("Look ") and f"({paper_fig}.)" in block, block
        assert f"![{caption}]({name})" in block, block
        assert os.path.exists(os.path.join(out, name))
    assert "[envelopes.json](envelopes.json)" in figs           # the data files stay links


def test_figures_without_any_data(tmp_path):
    res = load.load_results(str(tmp_path))             # empty folder: everything missing
    st = study_mod.study_from_results(res)
    written, errors = figures.write_figures(st, str(tmp_path / "figs"))
    assert errors == {}
    assert len(written) == len(figures.FIGURES) + 1          # and the design chart


def test_run_bad_usage():
    with pytest.raises(SystemExit) as exc:
        run.main(["/nonexistent/results/x"])
    assert exc.value.code == 2


def test_notebook_runs_on_fixtures(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel
    try:
        KernelSpecManager().get_kernel_spec("python3")
    except NoSuchKernel:
        pytest.fail("no 'python3' Jupyter kernel registered (install python3-ipykernel)")
    monkeypatch.setenv("SOILBAG_RESULTS", SMOKE)
    monkeypatch.setenv("SOILBAG_ROOT", ROOT)
    monkeypatch.setenv("SOILBAG_NOTEBOOK_OUT", str(tmp_path))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": os.path.dirname(NOTEBOOK)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 6
    assert os.path.exists(tmp_path / "fig15.png")


def test_paper_envelope_sigma1():
    # σ1f = K_p σ3 + 2 c √K_p, φ = 24°: K_p = 2.3712; at σ3 = 100 kPa, c = 88 kPa -> 508.1 kPa
    kp = (1 + math.sin(math.radians(24))) / (1 - math.sin(math.radians(24)))
    assert report.paper_envelope_sigma1_kPa(100.0, 88.0) == pytest.approx(kp * 100 + 2 * 88 * math.sqrt(kp),
                                                                          rel=1e-12)
    assert report.paper_envelope_sigma1_kPa(100.0, 88.0) == pytest.approx(508.1, abs=0.05)


def test_paper_check_section(synthetic, tmp_path):
    """The paper check gives c_sim / Eq. 14, σ1f against the paper's envelope, and the breakage
    pattern at δ = 0 (the synthetic study's runs all fail at a peak: no bag broke)."""
    out = str(tmp_path / "an")
    assert run.main([synthetic, "--out", out, "--deltas", "present", "--no-figures"]) == 0
    text = open(os.path.join(out, "report.md")).read()
    sec = text.split("## Paper check", 1)[1].split("## Envelopes", 1)[0]
    data = _strict_json(os.path.join(out, "envelopes.json"))
    e0 = data["deltas"]["0"]
    ratio = e0["c_kPa"] / e0["cT_eq14_kPa"]
    assert f"| 0 | {e0['c_kPa']:.1f}" in sec and f"| {ratio:.2f} |" in sec
    assert "bags broke at σ3 = none kPa and held at 100, 200, 300 kPa" in sec
    assert "a different pattern" in sec


# ------------------------------------------------------------- several packings (seeds)

C_SEED_SHIFT = {1: -6.0, 2: 1.0, 3: 5.0}            # kPa added to every c of one packing


@pytest.fixture(scope="module")
def seeded(tmp_path_factory):
    """Three packings of the synthetic study: each seed shifts c by its own amount at every δ
    (the scatter between packings), its fill is the same, its λ differs by ±0.02."""
    root = str(tmp_path_factory.mktemp("seeded") / "synthetic")
    for seed, dc in C_SEED_SHIFT.items():
        for s3 in (100.0, 200.0, 300.0):
            write_case(root, 0, s3, (kp(PHI_FILL) - 1) * s3, None, bags=0, packing_seed=seed)
            for d, c in C_BY_DELTA.items():
                s1 = kp(PHI_FILL) * s3 + 2 * (c + dc) * math.sqrt(kp(PHI_FILL))
                T = T0 if d == 0 else T_delta(LAMBDA_TRUE[d] + 0.01 * (seed - 2))
                write_case(root, d, s3, s1 - s3, T, packing_seed=seed)
    return root


def test_seeded_study_fits_all_seeds_and_gives_intervals_over_packings(seeded):
    """The envelope is fitted to every seed's points; c_ci95_kPa is the t-interval of the
    per-seed c (3 seeds); envelopes.json carries n_seeds, the fit-only error and λ's interval."""
    from scipy import stats
    from analysis import run as run_mod
    assert run_mod.main([seeded, "--deltas", "0,30,45"]) == 0
    data = json.load(open(os.path.join(seeded, "analysis", "envelopes.json")))
    t = stats.t.ppf(0.975, 2)
    shifts = np.array(list(C_SEED_SHIFT.values()))
    for d, c in C_BY_DELTA.items():
        e = data["deltas"][str(int(d))]
        assert e["n_seeds"] == 3 and e["n_cases"] == 9
        assert e["c_kPa"] == pytest.approx(c + shifts.mean(), abs=1e-6)
        assert e["per_seed_c_kPa"] == {str(k): pytest.approx(c + v, abs=1e-6) for k, v in C_SEED_SHIFT.items()}
        h = t * shifts.std(ddof=1) / math.sqrt(3)
        assert e["c_ci95_method"] == "t"
        assert e["c_ci95_kPa"] == pytest.approx([c + shifts.mean() - h, c + shifts.mean() + h], abs=1e-6)
        assert e["c_ci95_bootstrap_kPa"] is not None
        assert math.isfinite(e["c_stderr_kPa"])
        assert isinstance(e["seeds_for_c_ci_pm10pct_of_c0"], int) and e["seeds_for_c_ci_pm10pct_of_c0"] > 3
    for d, lam in LAMBDA_TRUE.items():
        e = data["deltas"][str(int(d))]
        assert e["lambda_n_seeds"] == 3
        lo, hi = e["lambda_ci95"]
        assert lo < lam < hi and hi - lo < 0.2
    cal = data["calibration"]
    assert cal["phi_n_seeds"] == 3 and cal["phi_deg"] == pytest.approx(PHI_FILL, abs=1e-6)
    report = open(os.path.join(seeded, "analysis", "report.md")).read()
    assert "## Uncertainty over packings" in report and "Seeds: 1, 2, 3." in report
    # the intervals say what they leave out, with the dashpot scale the runs used
    assert "cover the scatter between packings only" in report
    assert "The dashpots here are Table 1's × 0.05," in report


def test_older_folders_without_a_seed_are_not_pooled_with_seeded_ones(seeded, tmp_path):
    """A results folder holding seed-named runs and an older single-packing run reads the
    seeded study and lists the older folder as ignored."""
    import shutil
    root = str(tmp_path / "mixed")
    shutil.copytree(seeded, root, ignore=shutil.ignore_patterns("analysis"))
    write_case(root, 0, 100.0, 999.0, T0)                 # d0_s100, no seed, a wrong strength
    write_case(root, 22.5, 150.0, 999.0, T0)              # an older δ and σ3 the study never ran
    rs = load.load_results(root, deltas="present")
    assert rs.seeds == (1, 2, 3) and {"d0_s100", "d22.5_s150"} <= set(rs.ignored)
    assert all(c.seed in (1, 2, 3) for c in rs.bagged(0))
    assert 22.5 not in rs.deltas and 150.0 not in rs.sigma3s   # ignored folders expect nothing


def test_intervals_when_the_calibration_cannot_be_fitted(seeded, tmp_path):
    """Only calib_s100 of each seed: no calibration φ (one σ3).  c is then fitted at the
    paper's 24° and still gets its interval over seeds."""
    import shutil
    root = str(tmp_path / "onecal")
    shutil.copytree(seeded, root, ignore=shutil.ignore_patterns("analysis", "calib_s200_*", "calib_s300_*"))
    st = study_mod.analyse(root, deltas="present")
    assert not math.isfinite(st.phi_calibration_deg) and st.phi_fixed_deg == 24.0
    u = st.uncertainty[0.0]
    assert u["n_seeds"] == 3 and u["c_ci95_kPa"] is not None and u["c_ci95_method"] == "t"


def test_a_delta_short_of_a_seed_pools_the_calibration_of_its_own_seeds(seeded, tmp_path):
    """A study part-way: δ = 30° has seeds 1 and 2 only, and seed 3's fill is stronger (φ = PHI_FILL + 6°).
    The pooled c of δ = 30° is fitted at the φ of seeds 1 and 2 (PHI_FILL), so it is their
    mean c, inside its own interval, and the report's uncertainty table prints that c (not the
    envelope's at the all-seed φ); δ = 0° pools all three calibrations."""
    import shutil
    root = str(tmp_path / "partial")
    shutil.copytree(seeded, root, ignore=shutil.ignore_patterns("analysis", "d30_*_seed3"))
    for s3 in (100.0, 200.0, 300.0):
        shutil.rmtree(os.path.join(root, f"calib_s{s3:g}_seed3"))
        write_case(root, 0, s3, (kp(PHI_FILL + 6.0) - 1) * s3, None, bags=0, packing_seed=3)
    st = study_mod.analyse(root, deltas="present")
    u = st.uncertainty[30.0]
    assert u["n_seeds"] == 2
    mean12 = C_BY_DELTA[30.0] + (C_SEED_SHIFT[1] + C_SEED_SHIFT[2]) / 2
    assert u["c_kPa"] == pytest.approx(mean12, abs=1e-6)
    lo, hi = u["c_ci95_kPa"]
    assert lo <= u["c_kPa"] <= hi
    assert u["phi_deg"] == pytest.approx(PHI_FILL, abs=1e-6)
    assert st.uncertainty[0.0]["phi_deg"] > PHI_FILL + 1.0          # seed 3's φ pooled in
    assert abs(__import__("analysis.envelopes", fromlist=["as_kPa"]).as_kPa(st.envelopes[30.0].primary)["c_kPa"] - mean12) > 1.0   # the all-seed φ's c
    sec = report.uncertainty_section(st)
    row = next(x for x in sec if x.startswith("| 30 | 2 |"))
    assert row.startswith(f"| 30 | 2 | {mean12:.1f} |")
