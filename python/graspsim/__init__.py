"""graspsim: plan thumb-against-fingers grasps on point clouds and prove them in a zero-gravity
Bullet world (docs/api.md, "Python").

    import numpy as np, graspsim
    world = graspsim.load_scene("scenes/pinch_test.yaml")
    points, normals = world.target_surface(4000)          # (N, 3) float32, frame O, metres
    plan = graspsim.plan(points, normals, world=world, top=3)
    trials = graspsim.simulate(world, plan, top=1)
    print(trials["trials"][0]["outcome"])                  # "held"

The stages of the command line: scan, view, extract, align, plan, simulate. plan() returns
grasps.json, simulate() trials.json, align() alignment.json as dicts (poses as 4x4 numpy arrays);
clouds go in as (N, 3) float32 or float64 C-contiguous arrays and come out as float32 arrays.
Bad input raises graspsim.InputError (a ValueError) naming the file or argument; wrong array
shapes and layouts raise ValueError, wrong dtypes TypeError. The stages release the GIL.
"""
from ._graspsim import (InputError, World, __version__, align, extract, load_scene, plan, scan, simulate,
                        view)

__all__ = ["InputError", "World", "__version__", "align", "extract", "load_scene", "plan", "scan", "simulate", "view"]
