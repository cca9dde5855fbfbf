"""The engine list of the YADE link-scene tests: contacts, the Python bag-link engine, Newton.

Import after ``pytest.importorskip("bagmodel.yade_adapter")``: this module imports YADE.
"""
from yade.wrapper import (ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                          Ig2_Sphere_Sphere_ScGeom, Ip2_ViscElMat_ViscElMat_ViscElPhys,
                          Law2_ScGeom_ViscElPhys_Basic, NewtonIntegrator, PyRunner)


def link_engines(label=None):
    """ViscElMat contacts, the registered ``bag_links`` engine run every step from iteration 0,
    and undamped gravity-free Newton integration."""
    runner = PyRunner(command="_soilbag_objects['bag_links'].step()", iterPeriod=1, initRun=True)
    if label:
        runner.label = label
    return [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                        [Law2_ScGeom_ViscElPhys_Basic()]),
        runner,
        NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
    ]
