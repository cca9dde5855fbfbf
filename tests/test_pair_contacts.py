"""Each contact pair's values reach YADE as written, or are refused (bagmodel/contacts.py).

YADE builds a contact from its two materials (bagmodel.contacts.kind_materials) by the
series rule; friction comes from a MatchMaker on material ids, one bag-particle material
per bag, so that every pair of bagmodel.contacts.PAIR_KINDS -- bag particles of one bag
(bag_bag) and of different bags (bag_interface) included -- gets its own μ
(bagmodel.yade_adapter.friction_matchmaker, FrictionSwitch).  What YADE uses per pair is
bagmodel.contacts.pair_table; these tests hold it to:

- Table 1's defaults: the same values as the per-kind mapping before the pair friction
  (particle = 2 x particle-particle, bag = 2 x bag-bag with k_s = η_s = 0, wall = 0, the
  smaller friction angle), in the pair table and in the interactions of a scene;
- an override of μ: on its pair only, and in the scene on the contacts of that pair only
  (the interface's μ and k_s on bag particles of different bags only);
- an override the mapping cannot give: a one-line ParameterError (and exit 2 from
  biaxial.py), not a value recorded and ignored.

The YADE scenes run in the test process (as tests/test_preparation.py): the `tiny`
preset, three bags, growth and a short consolidation (the tests need contacts of every
pair, not an equilibrium).
"""
import json
import math
import os
import shutil
import subprocess

import pytest

from bagmodel import contacts as ct
from bagmodel.case_identity import with_interface_of_older_runs
from bagmodel.parameters import ParameterError, load_preset

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TABLE1 = ("particle_particle", "bag_bag", "particle_bag", "particle_wall", "bag_wall")
KEYS = ("kn", "ks", "eta_n", "eta_s")


def before_pair_friction(contacts, thickness=1.0):
    """The pair table of the code before per-pair friction, typed in again: particle =
    2 x particle-particle, bag = 2 x bag-bag with k_s = η_s = 0, wall = 0; springs and
    dashpots in series (0: the other side's value); μ the smaller of the two kinds'
    (particle pp.mu, bag bb.mu, wall pw.mu)."""
    pp, bb, pw = contacts.particle_particle, contacts.bag_bag, contacts.particle_wall
    kind = {"particle": (2 * pp.kn, 2 * pp.ks, 2 * pp.eta_n, 2 * pp.eta_s, pp.mu),
            "bag": (2 * bb.kn, 0.0, 2 * bb.eta_n, 0.0, bb.mu),
            "wall": (0.0, 0.0, 0.0, 0.0, pw.mu)}

    def ser(a, b):
        return b if a == 0.0 else a if b == 0.0 else a * b / (a + b)
    out = {}
    for pair, (a, b) in ct.TABLE1_PAIR_KINDS.items():
        ka, kb = kind[a], kind[b]
        out[pair] = dict(zip(KEYS, (ser(x, y) * thickness for x, y in zip(ka[:4], kb[:4]))),
                         mu=min(ka[4], kb[4]))
    return out


# ---------------------------------------------------------------- the pair table, no YADE

@pytest.mark.parametrize("name", ["tiny", "smoke", "fast", "paper"])
def test_table1_defaults_give_the_pairs_of_before(name):
    p = load_preset(name)
    now, before = ct.pair_table(p.contacts, 2.0), before_pair_friction(p.contacts, 2.0)
    for pair in TABLE1:
        assert now[pair] == before[pair], pair                 # to the bit
    # the interface: bag-bag's normal spring and dashpot, no shear, no friction
    bi, bb = now["bag_interface"], now["bag_bag"]
    assert (bi["kn"], bi["eta_n"]) == (bb["kn"], bb["eta_n"])
    assert (bi["ks"], bi["eta_s"], bi["mu"]) == (0.0, 0.0, 0.0)
    assert set(now) == set(ct.PAIR_KINDS) == set(TABLE1) | {"bag_interface"}
    # the written interface: Table 1's particle-bag k_s, no η_s, frictionless
    assert p.table1.bag_interface.ks == p.table1.particle_bag.ks == 1.4e7
    assert (p.table1.bag_interface.eta_s, p.table1.bag_interface.mu) == (0.0, 0.0)
    assert p.contacts.bag_interface.ks == pytest.approx(1.4e7 * p.numerics.stiffness_scale, rel=1e-15)


def test_particle_bag_mu_sets_particle_bag_friction_only():
    base = load_preset("smoke")
    p = load_preset("smoke", overrides={"contacts.particle_bag.mu": 0.29})
    a, b = ct.pair_table(base.contacts), ct.pair_table(p.contacts)
    assert b["particle_bag"]["mu"] == 0.29
    for pair in a:
        for key in KEYS + ("mu",):
            if (pair, key) != ("particle_bag", "mu"):
                assert b[pair][key] == a[pair][key], (pair, key)
    # soil on fabric now has friction with a shear spring: the particle material's k_s
    assert b["particle_bag"]["ks"] == 2 * p.contacts.particle_particle.ks > 0


def test_bag_bag_mu_is_refused_not_moved_to_another_pair():
    with pytest.raises(ParameterError) as e:
        load_preset("smoke", overrides={"contacts.bag_bag.mu": 0.29})
    msg = str(e.value)
    assert "contacts.bag_bag.mu=0.29" in msg and "accepted: 0" in msg and "bag_interface.mu" in msg


def test_interface_mu_sets_interface_friction_only():
    base = load_preset("smoke")
    p = load_preset("smoke", overrides={"contacts.bag_interface.mu": 0.5})
    a, b = ct.pair_table(base.contacts), ct.pair_table(p.contacts)
    ks = p.contacts.bag_interface.ks                        # 1.4e7 x stiffness_scale
    assert b["bag_interface"]["mu"] == 0.5
    assert b["bag_interface"]["ks"] == pytest.approx(ks, rel=1e-15)
    assert b["bag_interface"]["eta_s"] == 0.0
    for pair in a:                                          # μ, k_n and η_n of every other pair kept
        assert (b[pair]["kn"], b[pair]["eta_n"]) == (a[pair]["kn"], a[pair]["eta_n"]), pair
        if pair != "bag_interface":
            assert b[pair]["mu"] == a[pair]["mu"], pair
    # the bag material's k_s = 2 x the interface's is the only way to the interface's shear
    # spring; it also reaches the pairs of the bag material, all of them frictionless here:
    # within a bag k_s/2 (μ = 0: the law caps the shear force at 0), particle-bag in series
    # with the particle's, bag-wall the bag's own
    assert b["bag_bag"]["ks"] == pytest.approx(ks, rel=1e-15) and b["bag_bag"]["mu"] == 0.0
    kp = 2 * p.contacts.particle_particle.ks
    assert b["particle_bag"]["ks"] == pytest.approx(kp * 2 * ks / (kp + 2 * ks), rel=1e-15)
    assert b["bag_wall"]["ks"] == pytest.approx(2 * ks, rel=1e-15)
    assert b["particle_bag"]["mu"] == b["bag_wall"]["mu"] == 0.0


@pytest.mark.parametrize("overrides, needle", [
    ({"contacts.particle_bag.kn": 9e8}, "contacts.particle_bag.kn=900000000.0 cannot reach YADE as written"),
    ({"contacts.particle_bag.eta_n": 125.0}, "contacts.particle_bag.eta_n=125.0 cannot reach YADE"),
    ({"contacts.particle_bag.ks": 1.4e6}, "contacts.particle_bag.ks=1400000.0 cannot reach YADE"),
    ({"contacts.particle_wall.kn": 1.7e9}, "contacts.particle_wall.kn=1700000000.0 cannot reach YADE"),
    ({"contacts.bag_wall.eta_s": 21.5}, "contacts.bag_wall.eta_s=21.5 cannot reach YADE"),
    ({"contacts.bag_bag.ks": 1e6}, "contacts.bag_bag.ks=1000000.0 cannot reach YADE"),
    ({"contacts.bag_bag.eta_s": 1.0}, "contacts.bag_bag.eta_s=1.0 cannot reach YADE"),
    ({"contacts.bag_wall.mu": 0.2}, "contacts.bag_wall.mu=0.2 would do nothing"),
    ({"contacts.bag_interface.ks": 2e6}, "contacts.bag_interface.ks=2000000.0 cannot reach YADE"),
    ({"contacts.bag_interface.mu": 0.5, "contacts.bag_interface.ks": 0.0},
     "contacts.bag_interface.mu=0.5 would do nothing"),
    ({"contacts.bag_interface.kn": 1e8}, "expected contacts.<pair>.<kn|ks|eta_n|eta_s|mu>"),
])
def test_an_override_that_cannot_reach_yade_is_refused(overrides, needle):
    with pytest.raises(ParameterError) as e:
        load_preset("smoke", overrides=overrides)
    msg = str(e.value)
    assert needle in msg, msg
    assert "\n" not in msg and "accepted" in msg
    # the prepared-soft preset is held to the same rule
    with pytest.raises(ParameterError):
        load_preset("smoke", overrides={**overrides, "prep_stiffness_scale": 0.01})


def test_the_refusal_says_what_is_accepted():
    with pytest.raises(ParameterError) as e:
        load_preset("paper", overrides={"contacts.particle_bag.kn": 9e8})
    # series(2 x 9e9, 2 x 9e8) = 18/11 x 1e9 N/m/m
    assert "accepted: 1636363636.36" in str(e.value)


@pytest.mark.parametrize("overrides", [
    {"contacts.particle_particle.kn": 5e8, "contacts.particle_particle.mu": 0.4},
    {"contacts.bag_bag.kn": 1e8, "contacts.bag_bag.eta_n": 100.0},
    {"contacts.bag_bag.mu": 0, "contacts.bag_bag.ks": 0, "contacts.particle_wall.mu": 0},
    {"contacts.particle_wall.mu": 0.5},                   # above particle-particle's: now as written
    {"contacts.particle_wall.kn": 1.8e9},                 # what YADE uses anyway (2 x particle-particle)
    {"contacts.bag_interface.mu": 0.5, "contacts.bag_interface.ks": 3e6, "contacts.bag_interface.eta_s": 2.0},
    {"contacts.bag_interface.mu": 0.5, "contacts.bag_wall.mu": 0.1, "contacts.particle_bag.mu": 0.2},
    # friction on the fabric alone: the preparation switches it off and on itself
    {"contacts.particle_bag.mu": 0.3, "contacts.particle_particle.mu": 0.0, "contacts.particle_wall.mu": 0.0},
])
def test_an_override_the_mapping_gives_is_accepted_and_used_as_written(overrides):
    p = load_preset("smoke", overrides=overrides)
    used = ct.pair_table(p.contacts)
    for key, value in overrides.items():
        _, pair, k = key.split(".")
        assert used[pair][k] == pytest.approx(value, rel=1e-12, abs=0.0), key


def test_runs_recorded_before_the_interface_are_the_runs_of_today():
    """A summary written before bag_interface existed has no such key; filled in as a
    frictionless interface (what that code did: the bag material had no k_s) it records
    the preset as written today, for presets prepared with their own contacts or soft."""
    for name, ov in (("smoke", {}), ("fast", {}), ("paper", {}), ("fast", {"prep_stiffness_scale": 0.01})):
        today = json.loads(json.dumps(load_preset(name, overrides=ov).as_dict()))
        old = json.loads(json.dumps(today))
        for section in ("contacts", "table1", "prep_contacts"):
            if old.get(section):
                del old[section]["bag_interface"]
        assert with_interface_of_older_runs(old) == today, (name, ov)
    # a record with the pair is left as it is (an interface with friction stays one)
    rec = json.loads(json.dumps(load_preset("smoke", overrides={"contacts.bag_interface.mu": 0.5}).as_dict()))
    assert with_interface_of_older_runs(json.loads(json.dumps(rec))) == rec


YADE = shutil.which("yade")


@pytest.mark.skipif(YADE is None, reason="yade is not installed")
def test_biaxial_refuses_such_an_override_with_exit_2(tmp_path):
    cmd = [YADE, "-n", "-x", os.path.join(ROOT, "yade_scripts", "biaxial.py"), "--delta", "0", "--sigma3",
           "100", "--preset", "tiny", "--set", "contacts.particle_bag.kn=9e8", "--out", str(tmp_path / "o")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert p.returncode == 2, (p.returncode, p.stderr[-500:])
    errors = [ln for ln in p.stderr.splitlines() if "error" in ln]
    assert len(errors) == 1 and "contacts.particle_bag.kn=900000000.0 cannot reach YADE" in errors[0], p.stderr
    assert "Traceback" not in p.stderr + p.stdout
    assert not (tmp_path / "o" / "summary.json").exists()


# ---------------------------------------------------------------- in YADE scenes

SCENE = {"consolidation_max_steps": 1500, "growth_steps": 900}
PB_MU, BI_MU = 0.31, 0.5


def scene(overrides, delta=0.0):
    """A prepared tiny three-bag scene: (BiaxialTest, preset, frictionless stage).

    The frictionless stage is [(pair, μ)] of every contact at the moment the preparation
    restores friction (PreparePhase.set_friction(True), watched), after the growth and
    the frictionless consolidation.  After the consolidation a few more steps run."""
    ya = pytest.importorskip(
        "bagmodel.yade_adapter",
        reason="YADE cannot be imported (needs the Debian yade package and /usr/bin/python3)")
    from yade_scripts.scene import BiaxialTest
    p = load_preset("tiny", overrides={**SCENE, **overrides})
    t = BiaxialTest(p, delta, 100, n_bags=3, seed=1, log=lambda m: None)
    frictionless = []
    set_friction = t.set_friction

    def watched(on):
        if on and not frictionless:
            frictionless.extend((pair, it.phys.tangensOfFrictionAngle) for pair, it in pairs_of_scene(t))
        set_friction(on)
    t.set_friction = watched
    t.build()
    t.grow()
    t.consolidate()
    t.run(20, "test")
    # switched back on after the frictionless stage: the Ip2 has every pair's μ
    assert [tuple(m) for m in ya.contact_law().frictAngle.matches] == \
        [tuple(m) for m in ya.friction_matchmaker(t.state.mats, p.contacts, on=True).matches]
    return t, p, frictionless


def pairs_of_scene(t):
    """[(pair, interaction)] of every real contact, the pair read from the bodies (walls,
    each bag's bag particles, discs), not from their materials."""
    from yade import O
    walls = set(t.state.walls.values())
    bag_of = {i: k for k, ids in enumerate(t.state.bag_particle_ids) for i in ids}

    def kind(i):
        return "wall" if i in walls else "bag" if i in bag_of else "particle"
    out = []
    for it in O.interactions:
        if not it.isReal:
            continue
        a, b = kind(it.id1), kind(it.id2)
        same = a == b == "bag" and bag_of[it.id1] == bag_of[it.id2]
        out.append((ct.contact_pair(a, b, same_bag=same), it))
    return out


def check_phys(found, table, mu_of):
    """Every contact's phys against the table's pair (k_n, k_s, c_n, c_s: 1e-12) and the
    friction ``mu_of[pair]`` (tan of atan μ for new contacts: 1e-12).  Returns the count
    per pair."""
    count = {}
    for pair, it in found:
        want = table[pair]
        ph = it.phys
        for got, key in ((ph.kn, "kn"), (ph.ks, "ks"), (ph.cn, "eta_n"), (ph.cs, "eta_s")):
            assert got == pytest.approx(want[key], rel=1e-12, abs=0.0), (pair, key, got, want[key])
        assert ph.tangensOfFrictionAngle == pytest.approx(mu_of[pair], rel=1e-12, abs=0.0), pair
        count[pair] = count.get(pair, 0) + 1
    return count


def probes(t):
    """[(pair, interaction)]: one new contact of every pair, made by the scene's own
    interaction loop (utils.createInteraction: its Ig2 with force, then its Ip2, the
    MatchMaker included) between bodies that do not touch: two discs, a disc and a bag
    particle, a disc and a wall, two neighbouring bag particles of one bag, bag particles
    of bags 0 and 1 and of bags 0 and 2, a bag particle and a wall.  A bag_bag and a
    bag_interface contact need not exist in a prepared tiny scene; these do."""
    from yade import O, utils
    st = t.state
    bp = st.bag_particle_ids
    wall = st.walls["left"]
    cand = {"particle_particle": [(a, b) for a in st.fill_ids[:5] for b in st.fill_ids[-5:]],
            "particle_bag": [(a, b) for a in st.fill_ids[:5] for b in bp[1][:20]],
            "particle_wall": [(a, wall) for a in st.disc_ids],
            "bag_bag": [(bp[1][k], bp[1][k + 1]) for k in range(len(bp[1]) - 1)],
            "bag_interface": [(a, b) for a in bp[0][:5] for b in bp[1][:5]] +
                             [(a, b) for a in bp[0][:5] for b in bp[2][:5]],
            "bag_wall": [(a, wall) for a in bp[1]]}
    out = []
    for pair, ab in cand.items():
        for a, b in ab:
            if not O.interactions.has(a, b):
                out.append((pair, utils.createInteraction(a, b)))
                break
        else:
            raise AssertionError(f"no two bodies of {pair} without a contact")
    return out


def erase(found):
    from yade import O
    for _, it in found:
        O.interactions.erase(it.id1, it.id2)


@pytest.fixture(scope="module")
def frictional_scene():
    t, p, frictionless = scene({"contacts.particle_bag.mu": PB_MU, "contacts.bag_interface.mu": BI_MU})
    return t, p, frictionless, pairs_of_scene(t)


def test_scene_has_a_material_per_bag_and_a_friction_angle_per_pair(frictional_scene):
    from yade import O
    from bagmodel import yade_adapter as ya
    t, p, _, _ = frictional_scene
    mats = t.state.mats
    assert sorted(mats) == ["bag0", "bag1", "bag2", "particle", "wall"]
    for k, ids in enumerate(t.state.bag_particle_ids):
        assert {O.bodies[i].material.id for i in ids} == {mats[f"bag{k}"]}
    mm = ya.contact_law().frictAngle
    want = {("particle", "bag1"): PB_MU, ("bag0", "bag1"): BI_MU, ("bag1", "bag2"): BI_MU, ("bag0", "bag2"): BI_MU,
            ("bag1", "bag1"): 0.0, ("particle", "particle"): 0.29, ("particle", "wall"): 0.29, ("bag2", "wall"): 0.0}
    for (a, b), mu in want.items():
        assert mm(mats[a], mats[b]) == math.atan(mu), (a, b)          # YADE takes tan of the angle


def test_scene_preparation_is_frictionless_for_every_pair(frictional_scene):
    _, _, frictionless, _ = frictional_scene
    assert {mu for _, mu in frictionless} == {0.0}
    pairs = {pair for pair, _ in frictionless}
    assert {"particle_particle", "particle_bag", "bag_interface"} <= pairs, pairs      # the frictional pairs


def test_scene_each_pair_has_its_table_values_and_the_interface_only_between_bags(frictional_scene):
    t, p, _, found = frictional_scene
    table = ct.pair_table(p.contacts, p.geometry.thickness_m)
    mu = {pair: v["mu"] for pair, v in table.items()}
    assert mu["particle_bag"] == PB_MU and mu["bag_interface"] == BI_MU
    count = check_phys(found, table, mu)
    for pair in ("particle_particle", "particle_bag", "particle_wall"):
        assert count.get(pair, 0) > 10, (pair, count)
    made = probes(t)
    try:
        assert check_phys(made, table, mu) == dict.fromkeys(ct.PAIR_KINDS, 1)
        # the interface's μ and k_s are on bag particles of different bags, on no other contact
        ks_i = p.contacts.bag_interface.ks
        for pair, it in found + made:
            is_interface = abs(it.phys.tangensOfFrictionAngle - BI_MU) < 1e-9
            assert is_interface == (pair == "bag_interface"), pair
            if pair == "bag_interface":
                assert it.phys.ks == pytest.approx(ks_i, rel=1e-12)
            if pair == "bag_bag":                # one bag: frictionless
                assert it.phys.tangensOfFrictionAngle == 0.0
    finally:
        erase(made)


def test_scene_reload_keeps_the_pair_friction(frictional_scene, tmp_path):
    """A checkpoint (O.save, O.load, the Python engines rebuilt) keeps the MatchMaker and is
    no friction switch: every contact keeps its μ, bit for bit."""
    from yade import O
    from bagmodel import yade_adapter as ya
    t, p, _, _ = frictional_scene
    before = {(it.id1, it.id2): it.phys.tangensOfFrictionAngle for it in O.interactions if it.isReal}
    path = str(tmp_path / "s.yade.gz")
    O.save(path)
    O.load(path)
    t.make_python_engines()
    t.run(5, "test")
    after = {(it.id1, it.id2): it.phys.tangensOfFrictionAngle for it in O.interactions if it.isReal}
    assert all(after[k] == v for k, v in before.items() if k in after)
    mats = t.state.mats
    assert ya.contact_law().frictAngle(mats["bag0"], mats["bag1"]) == math.atan(BI_MU)


def test_scene_soil_on_fabric_friction_with_a_frictionless_fill_reaches_yade():
    """Friction on the bag alone (particle_bag μ > 0, fill and walls frictionless): the
    preparation's frictionless stage is still frictionless, and afterwards only the
    contacts of a disc on a bag particle carry μ (the switch is called by the preparation,
    not inferred from the fill's materials)."""
    t, p, frictionless = scene({"contacts.particle_bag.mu": PB_MU, "contacts.particle_particle.mu": 0.0,
                                "contacts.particle_wall.mu": 0.0})
    assert {mu for _, mu in frictionless} == {0.0}
    found = pairs_of_scene(t)
    table = ct.pair_table(p.contacts, p.geometry.thickness_m)
    mu = {pair: v["mu"] for pair, v in table.items()}
    assert mu["particle_bag"] == PB_MU and mu["particle_particle"] == 0.0 and mu["particle_wall"] == 0.0
    count = check_phys(found, table, mu)
    assert count.get("particle_bag", 0) > 10, count


def test_scene_table1_defaults_give_the_phys_of_before():
    """At Table 1's values every contact of every pair has the k, c and μ that the per-kind
    mapping before the pair friction gave (before_pair_friction; particle-wall μ is the
    smaller of the two kinds', the same here)."""
    t, p, frictionless, = scene({})
    old = before_pair_friction(p.contacts, p.geometry.thickness_m)
    old["bag_interface"] = old["bag_bag"]           # before: one bag material, one pair
    mu = {pair: v["mu"] for pair, v in old.items()}
    count = check_phys(pairs_of_scene(t), old, mu)
    for pair in ("particle_particle", "particle_bag", "particle_wall"):
        assert count.get(pair, 0) > 10, (pair, count)
    assert check_phys(probes(t), old, mu) == dict.fromkeys(ct.PAIR_KINDS, 1)
    assert {mu for _, mu in frictionless} == {0.0}


def test_shear_within_a_bag_is_zero_and_between_bags_is_friction():
    """Two bag particles of one bag and two of different bags, pressed together and slid
    past each other in a scene with make_materials' materials and the pair MatchMaker:
    with the interface's friction on, bag particles of one bag have k_s > 0 (the bag
    material's) and μ = 0, and YADE's law caps their shear force at exactly 0; the
    interface's reaches μ F_n."""
    ya = pytest.importorskip(
        "bagmodel.yade_adapter",
        reason="YADE cannot be imported (needs the Debian yade package and /usr/bin/python3)")
    from yade import O
    from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                              Ig2_Sphere_Sphere_ScGeom, Ip2_ViscElMat_ViscElMat_ViscElPhys,
                              Law2_ScGeom_ViscElPhys_Basic, NewtonIntegrator)
    p = load_preset("tiny", overrides={"contacts.bag_interface.mu": BI_MU})
    O.reset()
    mats = ya.make_materials(p, n_bags=2)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                                 [Ip2_ViscElMat_ViscElMat_ViscElPhys(
                                     frictAngle=ya.friction_matchmaker(mats, p.contacts))],
                                 [Law2_ScGeom_ViscElPhys_Basic()]),
                 NewtonIntegrator(gravity=(0, 0, 0))]
    r, rho, t = 0.01, 27000.0, 1.0
    ids = {}
    for name, other, x0 in (("same", "bag0", 0.0), ("interface", "bag1", 1.0)):
        a = ya.add_disc(x0, 0.0, r, mats["bag0"], rho, t, dynamic=False)
        b = ya.add_disc(x0 + 2 * r - 1e-5, 0.0, r, mats[other], rho, t, dynamic=False)
        O.bodies[b].state.vel = (0.0, 1.0, 0.0)         # kinematic: slides 0.5 mm, still touching
        ids[name] = (a, b)
    O.dt = 1e-6
    for _ in range(500):
        O.step()
    table = ct.pair_table(p.contacts, t)
    same = O.interactions[ids["same"]]
    inter = O.interactions[ids["interface"]]
    assert same.phys.ks == pytest.approx(table["bag_bag"]["ks"], rel=1e-12) and same.phys.ks > 0
    assert same.phys.tangensOfFrictionAngle == 0.0
    assert same.phys.normalForce.norm() > 0 and same.phys.shearForce.norm() == 0.0
    fn, fs = inter.phys.normalForce.norm(), inter.phys.shearForce.norm()
    assert inter.phys.ks == pytest.approx(table["bag_interface"]["ks"], rel=1e-12)
    assert fn > 0 and fs == pytest.approx(BI_MU * fn, rel=1e-9)      # sliding: at the Coulomb cap
