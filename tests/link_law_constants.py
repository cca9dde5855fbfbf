"""The paper's bag-link law and bag particle, shared by the YADE link-scene tests.

Values from load_preset("paper") (Table 1 bag-bag k_n, η_n; 0.9 mm bag particles),
with the time step 0.3 × the stable step of one link between two bag particles.
"""
from bagmodel import contacts as ct
from bagmodel.parameters import load_preset

P = load_preset("paper")
T = P.geometry.thickness_m                              # m
K = P.bag.link_kn * T                                   # N/m
ETA = P.bag.link_eta_n * T                              # N s/m
STRENGTH = P.bag.tensile_strength_N_per_m * T           # N
R = P.geometry.bag_particle_diameter_m / 2              # m
RHO = P.contacts.density_kg_per_m3 * P.numerics.bag_density_scale   # kg/m³
MASS = ct.disc_mass(R, RHO, T)                          # kg
DT = 0.3 * ct.stable_dt(K, ETA, MASS / 2)               # s
