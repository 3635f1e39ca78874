"""graspsim: plan thumb-against-fingers grasps on point clouds and prove them in a zero-gravity
Bullet world (docs/api.md, "Python").

    import numpy as np, graspsim
    world = graspsim.load_scene("scenes/pinch_test.yaml")
    points, normals = world.target_surface(4000)          # (N, 3) float64, frame O, metres
    plan = graspsim.plan(points, normals, world=world, top=3)
    trials = graspsim.simulate(world, plan, top=1)
    print(trials["trials"][0]["outcome"])                  # "held"

plan() returns grasps.json and simulate() trials.json as dicts (docs/outputs.md, docs/physics.md).
Bad input raises graspsim.InputError (a ValueError) with the file or argument in the message;
wrong array shapes raise ValueError, wrong dtypes TypeError. The long stages release the GIL.
"""
from ._graspsim import InputError, World, __version__, load_scene, plan, scan, simulate

__all__ = ["InputError", "World", "__version__", "load_scene", "plan", "scan", "simulate"]
