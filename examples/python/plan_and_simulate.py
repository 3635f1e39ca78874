#!/usr/bin/env python3
"""Plan grasps on a numpy cloud and prove the best one in graspsim's zero-g world.

    python3 examples/python/plan_and_simulate.py [SCENE]

SCENE defaults to the pinch scene (a 6 cm box) of the source tree or of an install
(PREFIX/share/graspsim/scenes). Exit 0 when the best grasp held, 3 when not."""
import os
import sys

import numpy as np

import graspsim


def default_scene():
    here = os.path.dirname(os.path.abspath(__file__))
    for root in (os.path.join(here, "..", ".."), os.path.join(sys.prefix, "share", "graspsim")):
        path = os.path.join(root, "scenes", "pinch_test.yaml")
        if os.path.exists(path):
            return os.path.normpath(path)
    sys.exit("plan_and_simulate.py: give a scene file")


def main():
    scene = sys.argv[1] if len(sys.argv) > 1 else default_scene()
    world = graspsim.load_scene(scene)
    # a cloud of the target with outward normals: here sampled from its mesh (frame O, metres);
    # a real program passes its sensor's (N, 3) float32 or float64 points (and normals, if it has them)
    points, normals = world.target_surface(4000, 1)
    assert isinstance(points, np.ndarray) and points.shape[1] == 3
    plan = graspsim.plan(points, normals, world=world, top=1)
    if not plan["grasps"]:
        print("no grasp found:", plan["verdict"])
        return 3
    best = plan["grasps"][0]
    print(f"graspsim {graspsim.__version__}: best pair width {best['width_m']:.4f} m, "
          f"angle {best['angle_rad']:.4f} rad")
    trial = graspsim.simulate(world, plan, top=1)["trials"][0]
    print(f"trial 0: {trial['outcome']}")
    return 0 if trial["outcome"] == "held" else 3


if __name__ == "__main__":
    sys.exit(main())
