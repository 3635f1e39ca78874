"""The Python module graspsim (python/; docs/api.md, "Python"). Run by CTest (label python) with
PYTHONPATH set to the build tree's python/ folder and GRASPSIM_SOURCE_DIR to the source tree."""
import math
import os

import numpy as np
import pytest

import graspsim

SOURCE = os.environ.get("GRASPSIM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
PINCH_SCENE = os.path.join(SOURCE, "scenes", "pinch_test.yaml")


def box_cloud(size=(0.06, 0.04, 0.02), per_face=24):
    """Points and outward normals on the six faces of a box centred at the origin (frame O, m)."""
    half = np.asarray(size) / 2
    points, normals = [], []
    u = (np.arange(per_face) + 0.5) / per_face * 2 - 1  # (-1, 1), not reaching the edges
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        for sign in (-1.0, 1.0):
            for s in u:
                for t in u:
                    p = np.zeros(3)
                    p[axis] = sign * half[axis]
                    p[a] = s * half[a]
                    p[b] = t * half[b]
                    n = np.zeros(3)
                    n[axis] = sign
                    points.append(p)
                    normals.append(n)
    return np.array(points), np.array(normals)


@pytest.fixture(scope="module")
def world():
    return graspsim.load_scene(PINCH_SCENE)


def firm_pinch(half_width=0.03):
    """Thumb and fingers on the faces x = -+3 cm of the 6 cm box, palm coming down along -z (frame O)."""
    return {
        "p": [-half_width, 0.0, 0.0],
        "t": [half_width, 0.0, 0.0],
        "normal_p": [-1.0, 0.0, 0.0],
        "normal_t": [1.0, 0.0, 0.0],
        "angle_rad": math.pi,
        "width_m": 2 * half_width,
        "approach": [0.0, 0.0, 1.0],
        "X_CG": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
    }


def test_version():
    assert graspsim.__version__.count(".") == 2


def test_plan_on_a_box_gives_its_antipodal_pair():
    points, normals = box_cloud()
    plan = graspsim.plan(points, normals, top=3, max_width_m=0.1)
    assert plan["graspable"] is True
    assert plan["frame"] == "O"
    best = plan["grasps"][0]
    assert best["angle_rad"] > math.pi - 0.01  # the normals exactly opposite
    assert np.dot(best["normal_p"], best["normal_t"]) < -0.999
    # across a pair of opposite faces, along the box's axis there
    p, t = np.array(best["p"]), np.array(best["t"])
    direction = (t - p) / np.linalg.norm(t - p)
    axis = int(np.argmax(np.abs(direction)))
    assert abs(direction[axis]) > 0.99
    half = np.array([0.03, 0.02, 0.01])[axis]
    assert abs(abs(p[axis]) - half) < 1e-6 and abs(abs(t[axis]) - half) < 1e-6 and p[axis] * t[axis] < 0
    assert abs(best["width_m"] - 2 * half) < 0.002


def test_plan_without_normals_estimates_them():
    points, _ = box_cloud(per_face=30)
    plan = graspsim.plan(points, top=1)
    assert plan["grasps"]
    assert plan["grasps"][0]["angle_rad"] > 3.0


def test_a_simulated_firm_pinch_is_held(world):
    trials = graspsim.simulate(world, [firm_pinch()])
    assert len(trials["trials"]) == 1
    trial = trials["trials"][0]
    assert trial["outcome"] == "held", trial
    assert trials["graspsim_version"] == graspsim.__version__


def test_plan_then_simulate_the_best(world):
    points, normals = world.target_surface(4000, 1)
    assert points.shape == (4000, 3) and points.dtype == np.float64
    plan = graspsim.plan(points, normals, world=world, top=1)
    trials = graspsim.simulate(world, plan, top=1)
    assert trials["trials"][0]["outcome"] in ("held", "slipped", "lost", "no_contact", "collision",
                                               "unreachable", "unstable")


def test_bad_mesh_path_raises_with_the_path():
    bad = "/nonexistent/folder/part.stl"
    with pytest.raises(graspsim.InputError) as e:
        graspsim.scan(bad)
    assert bad in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_scene_path_raises_with_the_path(tmp_path):
    scene = tmp_path / "scene.yaml"
    hand = os.path.abspath(os.path.join(SOURCE, "urdf", "nuaa_hand.urdf"))
    scene.write_text(f"hand:\n  urdf: {hand}\nobjects:\n  - name: x\n    mesh: missing.stl\n    mass: 1\n")
    with pytest.raises(ValueError) as e:
        graspsim.load_scene(str(scene))
    assert "missing.stl" in str(e.value)


def test_thread_count_does_not_change_results(world):
    points, normals = world.target_surface(3000, 2)
    one = graspsim.plan(points, normals, world=world, top=2, threads=1)
    two = graspsim.plan(points, normals, world=world, top=2, threads=2)
    assert one["grasps"] == two["grasps"]
    a = graspsim.simulate(world, [firm_pinch(), firm_pinch(0.0301)], threads=1)
    b = graspsim.simulate(world, [firm_pinch(), firm_pinch(0.0301)], threads=2)
    assert a["trials"] == b["trials"]


def test_nan_is_rejected_as_the_cli_rejects_it():
    points, normals = box_cloud()
    points[5, 1] = np.nan
    with pytest.raises(ValueError, match="points"):
        graspsim.plan(points, normals)
    points, normals = box_cloud()
    normals[7, 0] = np.inf
    with pytest.raises(ValueError, match="normals"):
        graspsim.plan(points, normals)


def test_bad_shapes_dtypes_and_layouts_are_refused():
    points, normals = box_cloud()
    with pytest.raises(ValueError, match="points"):
        graspsim.plan(points[:, :2].copy())
    with pytest.raises(ValueError, match="points"):
        graspsim.plan(points.reshape(-1))
    with pytest.raises(TypeError, match="points"):
        graspsim.plan(points.astype(np.float32))
    with pytest.raises(TypeError, match="points"):
        graspsim.plan(points.tolist())
    with pytest.raises(ValueError, match="points"):
        graspsim.plan(np.asfortranarray(points))
    with pytest.raises(ValueError, match="normals"):
        graspsim.plan(points, normals[:-1].copy())
    with pytest.raises(TypeError, match="normals"):
        graspsim.plan(points, normals.astype(np.int64))


def test_bad_grasps_and_a_closed_world_are_refused():
    world = graspsim.load_scene(PINCH_SCENE)
    with pytest.raises(ValueError, match="grasps"):
        graspsim.simulate(world, [{"p": [0, 0, 0]}])
    with pytest.raises(TypeError, match="grasps"):
        graspsim.simulate(world, 42)
    world.close()
    assert world.closed
    with pytest.raises(ValueError, match="closed"):
        graspsim.simulate(world, [firm_pinch()])
