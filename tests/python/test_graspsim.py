"""The Python module graspsim (python/; docs/api.md, "Python"). Run by CTest (label python) with
PYTHONPATH set to the build tree's python/ folder and GRASPSIM_SOURCE_DIR to the source tree."""
import math
import os
import threading
import time

import numpy as np
import pytest

import graspsim

SOURCE = os.environ.get("GRASPSIM_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
PINCH_SCENE = os.path.join(SOURCE, "scenes", "pinch_test.yaml")
T_HANDLE_SCENE = os.path.join(SOURCE, "scenes", "t_handle_tool_station.yaml")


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
    assert points.shape == (4000, 3) and points.dtype == np.float32
    plan = graspsim.plan(points, normals, world=world, top=1)
    trials = graspsim.simulate(world, plan, top=1)
    assert trials["trials"][0]["outcome"] in ("held", "slipped", "lost", "no_contact", "collision",
                                               "unreachable", "unstable", "pushed")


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
        graspsim.plan(points.astype(np.float16))
    with pytest.raises(TypeError, match="points"):
        graspsim.plan(points.tolist())
    with pytest.raises(ValueError, match="points"):
        graspsim.plan(np.asfortranarray(points))
    with pytest.raises(ValueError, match="points must be C-contiguous"):
        graspsim.plan(np.vstack([points, points])[::2])  # a strided view: refused, not copied behind your back
    with pytest.raises(ValueError, match="normals must be C-contiguous"):
        graspsim.plan(points, np.asfortranarray(normals.astype(np.float32)))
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


def test_close_while_a_stage_runs_is_safe_and_later_use_is_refused():
    # simulate() runs without the GIL and holds the model by shared ownership: close() in another
    # thread meanwhile frees nothing under it; its result is the same as an undisturbed run's
    alone = graspsim.simulate(graspsim.load_scene(PINCH_SCENE), [firm_pinch()] * 3)
    for _ in range(3):
        world = graspsim.load_scene(PINCH_SCENE)
        out = {}
        t = threading.Thread(target=lambda: out.update(r=graspsim.simulate(world, [firm_pinch()] * 3)))
        t.start()
        time.sleep(0.05)
        world.close()
        t.join()
        assert world.closed
        assert [x["outcome"] for x in out["r"]["trials"]] == [x["outcome"] for x in alone["trials"]]
        assert out["r"]["trials"][0]["max_slip_m"] == alone["trials"][0]["max_slip_m"]
        with pytest.raises(ValueError, match="closed"):
            graspsim.view(world)
        with pytest.raises(ValueError, match="closed"):
            world.target_surface()


def test_thread_counts_go_through_the_clis_rule(world):
    points, normals = box_cloud(per_face=6)
    # 0 is all cores, more than the cores are clamped: the same results as one thread
    for threads in (0, 64, 1024):
        assert graspsim.plan(points, normals, top=2, threads=threads)["grasps"] == \
            graspsim.plan(points, normals, top=2, threads=1)["grasps"]
    for f in (lambda: graspsim.scan(os.path.join(SOURCE, "models", "box_6cm.stl"), threads=100000),
              lambda: graspsim.align(points, points, threads=100000),
              lambda: graspsim.plan(points, normals, threads=-5)):
        with pytest.raises(graspsim.InputError, match="^threads: must be from 0 to 1024"):
            f()


def test_deep_nesting_and_huge_arrays_are_refused_before_work(world):
    deep = [firm_pinch()]
    for _ in range(30000):  # far beyond what the C stack would take in a recursive conversion
        deep = [deep]
    with pytest.raises(graspsim.InputError, match="nested more than 100 levels deep"):
        graspsim.simulate(world, deep)
    nested = {"frame": "O", "grasps": [firm_pinch()]}
    for _ in range(200):
        nested = {"x": nested}
    with pytest.raises(graspsim.InputError, match="nested more than 100 levels deep"):
        graspsim.simulate(world, nested)
    # one row more than a cloud may have: refused before a byte is copied (np.empty touches no page)
    big = np.empty((10_000_001, 3), np.float32)
    with pytest.raises(graspsim.InputError, match="^points: has 10000001 rows, more than the 10000000 points"):
        graspsim.plan(big)
    with pytest.raises(graspsim.InputError, match="^count: must be at most 10000000"):
        world.target_surface(count=10_000_001)


# ---- numpy in and out -------------------------------------------------------------------------

def test_float32_and_float64_clouds_give_the_same_plan():
    points, normals = box_cloud()
    p32, n32 = points.astype(np.float32), normals.astype(np.float32)
    a = graspsim.plan(p32, n32, top=3)
    b = graspsim.plan(p32.astype(np.float64), n32.astype(np.float64), top=3)  # the same values, as float64
    assert a["grasps"] and a["grasps"] == b["grasps"]


def test_arrays_out_own_their_data(world):
    points, normals = world.target_surface(1000, 3)
    assert points.dtype == np.float32 and points.shape == (1000, 3) and points.flags["C_CONTIGUOUS"]
    assert points.flags["WRITEABLE"] and not np.shares_memory(points, normals)
    # the stage's own storage handed over (a capsule frees it with the array), not a copy owned by numpy
    assert type(points.base).__name__ == "PyCapsule"
    again, _ = world.target_surface(1000, 3)
    assert np.array_equal(points, again) and not np.shares_memory(points, again)
    norms = np.linalg.norm(normals, axis=1)
    assert np.all(np.abs(norms - 1) < 1e-5)
    # and they round-trip into plan() (float32: one memcpy)
    assert graspsim._graspsim._convert_cloud(points, normals) == 1000


def test_converting_a_100k_cloud_is_cheap():
    """plan()'s conversion of 100k points and normals alone: float32 is one memcpy, float64 one pass
    (docs/api.md has the figures). A bound loose enough for a loaded machine, but far below what a
    per-element Python conversion costs (about 100 ms)."""
    rng = np.random.default_rng(1)
    points = rng.uniform(-0.1, 0.1, (100_000, 3))
    normals = points / np.linalg.norm(points, axis=1, keepdims=True)
    for dtype in (np.float32, np.float64):
        p, n = points.astype(dtype), normals.astype(dtype)
        best = min(_timed(lambda: graspsim._graspsim._convert_cloud(p, n)) for _ in range(5))
        assert best < 0.02, (dtype, best)


def _timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


# ---- the GIL ----------------------------------------------------------------------------------

def test_simulate_releases_the_gil(world):
    """A Python thread keeps counting while another is inside simulate(): the call does not hold the GIL."""
    grasps = [firm_pinch(0.03 + 0.0002 * k) for k in range(6)]
    state = {"inside": False, "done": False, "seconds": 0.0}

    def work():
        state["inside"] = True
        t0 = time.perf_counter()
        graspsim.simulate(world, grasps)
        state["seconds"] = time.perf_counter() - t0
        state["inside"] = False
        state["done"] = True

    counted = 0
    worker = threading.Thread(target=work)
    worker.start()
    while not state["done"]:
        if state["inside"]:
            counted += 1
    worker.join()
    assert state["seconds"] > 0.05
    # held GIL: the counter would stand still for the whole call (a few counts at most, before the call)
    assert counted > 10_000, (counted, state["seconds"])


# ---- view, extract, align ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def t_handle():
    return graspsim.load_scene(T_HANDLE_SCENE)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def pose_error(X, Y):
    """(translation m, rotation deg) between two 4x4 poses"""
    R = X[:3, :3].T @ Y[:3, :3]
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))
    return float(np.linalg.norm(X[:3, 3] - Y[:3, 3])), angle


def test_align_recovers_a_known_pose(t_handle):
    model, model_normals = t_handle.target_surface(6000, 1)
    # the view: another sample of the surface placed at a known X_SM 0.6 m in front of the sensor,
    # the side facing it only, with 0.5 mm of noise
    X_SM = np.eye(4)
    X_SM[:3, :3] = rotation([0.3, -0.5, 0.8], 0.7)
    X_SM[:3, 3] = [0.03, -0.02, 0.6]
    points, normals = t_handle.target_surface(6000, 2)
    p_S = points.astype(np.float64) @ X_SM[:3, :3].T + X_SM[:3, 3]
    n_S = normals.astype(np.float64) @ X_SM[:3, :3].T
    facing = np.einsum("ij,ij->i", n_S, -p_S) > 0
    view = p_S[facing] + np.random.default_rng(3).normal(0, 0.0005, (int(facing.sum()), 3))
    a = graspsim.align(model, view, model_normals=model_normals, seed=1, threads=2)
    assert a["converged"] is True, a["message"]
    assert isinstance(a["transform"], np.ndarray) and a["transform"].shape == (4, 4)
    translation_m, rotation_deg = pose_error(a["transform"], X_SM)
    assert translation_m < 0.002 and rotation_deg < 2.0, (translation_m, rotation_deg)
    assert a["fitness"] > 0.8 and 0.0 <= a["confidence"] <= 1.0 and a["rmse_m"] < 0.005  # to the model at its working voxel
    for key in ("ambiguous", "score", "rival_score", "view_model_ratio", "method", "seed"):
        assert key in a
    assert a["seconds"] is None  # no wall-clock figures: the same dict on every call
    # the result does not depend on threads
    b = graspsim.align(model, view, model_normals=model_normals, seed=1, threads=1)
    assert np.array_equal(a["transform"], b["transform"]) and a["fitness"] == b["fitness"]


def test_view_extract_align_plan_on_a_scene(t_handle):
    v = graspsim.view(t_handle, seed=1)
    assert v["points"].dtype == np.float32 and v["points"].shape == (v["scene_points"], 3)
    assert v["labels"].shape == (v["scene_points"],) and v["frame"] == "S"
    assert np.allclose(v["X_WS"][3], [0, 0, 0, 1])
    e = graspsim.extract(v["points"], t_handle, seed=1)
    assert e["found"] is True and e["planes_removed"] >= 1
    indices = e["indices"]
    assert e["object_points"] == len(indices) == len(e["points"])
    assert np.array_equal(e["points"], v["points"][indices])
    on_target = v["labels"] == v["target_label"]
    precision = on_target[indices].mean()
    recall = on_target[indices].sum() / on_target.sum()
    assert precision > 0.95 and recall > 0.9, (precision, recall)

    model, model_normals = t_handle.target_surface(6000, 1)
    a = graspsim.align(model, e["points"], model_normals=model_normals, world=t_handle)
    assert np.allclose(a["X_WO_estimated"], a["X_WS"] @ a["transform"], atol=1e-9)
    assert set(a["error"]) >= {"translation_m", "rotation_deg", "add_m", "add_s_m", "within_tolerance"}
    plan = graspsim.plan(model, model_normals, alignment=a, world=t_handle, frame="O", top=2)
    assert plan["frame"] == "O" and plan["grasps"]
    assert "X_WO_estimated" in plan


def test_extract_and_align_refuse_bad_input(t_handle):
    with pytest.raises(graspsim.InputError, match="cluster_tolerance_m"):
        graspsim.extract(np.zeros((10, 3), np.float32), t_handle, cluster_tolerance_m=0)
    with pytest.raises(TypeError, match="view_points"):
        graspsim.extract([[0, 0, 0]], t_handle)
    model, _ = t_handle.target_surface(2000, 1)
    with pytest.raises(graspsim.InputError, match="view_points"):
        graspsim.align(model, model[:20])  # too few points for one feature neighbourhood
    with pytest.raises(graspsim.InputError, match="method"):
        graspsim.align(model, model, method="icp")
    with pytest.raises(ValueError, match="X_WS"):
        graspsim.align(model, model, X_WS=np.ones((4, 4)))


# ---- messages name Python's arguments ---------------------------------------------------------

@pytest.mark.parametrize("kwargs, message", [
    ({"top": 0}, "top: must be at least 1, got 0"),
    ({"friction": -1.0}, "friction: must be a positive number"),
    ({"max_width_m": 0.0}, "max_width_m: must be positive"),
    ({"min_width_m": -0.01}, "min_width_m: must be non-negative"),
    ({"min_width_m": 0.2, "max_width_m": 0.1}, "min_width_m: 0.2 m must be below max_width_m"),
    ({"threads": -1}, "threads: must be from 0 to 1024 (0: all cores), got -1"),
    ({"threads": 100000}, "threads: must be from 0 to 1024 (0: all cores), got 100000"),
    ({"mode": "best"}, "plan: mode must be 'ranked' or 'paper'"),
])
def test_plan_messages_name_python_arguments(kwargs, message):
    points, normals = box_cloud(per_face=6)
    with pytest.raises(graspsim.InputError) as e:
        graspsim.plan(points, normals, **kwargs)
    assert str(e.value).startswith(message), str(e.value)
    assert "--" not in str(e.value)


def test_simulate_messages_name_python_arguments(world):
    with pytest.raises(graspsim.InputError, match="^simulate: top must be at least 0"):
        graspsim.simulate(world, [firm_pinch()], top=-1)
    with pytest.raises(graspsim.InputError, match=r"^threads: must be from 0 to 1024 \(0: all cores\), got 100000"):
        graspsim.simulate(world, [firm_pinch()], threads=100000)


def test_simulate_verify_reruns_at_the_refined_step_and_names_a_bad_gate(world):
    t = graspsim.simulate(world, [firm_pinch()], verify="all")["trials"][0]
    assert t["outcome"] == "held"
    assert t["convergence"]["refine_factor"] == 4
    assert t["convergence"]["converged"] == (t["convergence"]["coarse"]["outcome"] == "held")
    assert t["tolerance_margins"]["slip_m"] > 0
    assert t["near_tolerance"] is False
    with pytest.raises(graspsim.InputError, match="^verify: must be off, near or all, not 'sometimes'"):
        graspsim.simulate(world, [firm_pinch()], verify="sometimes")


def test_load_scene_uses_the_clis_cache_by_default(tmp_path, monkeypatch):
    # as the CLI: $XDG_CACHE_HOME/graspsim unless cache_dir says otherwise ("" for none)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    graspsim.load_scene(T_HANDLE_SCENE)
    entries = os.listdir(tmp_path / "xdg" / "graspsim")
    assert any(e.startswith("decomp-") for e in entries), entries
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "none"))
    graspsim.load_scene(T_HANDLE_SCENE, cache_dir="")
    assert not (tmp_path / "none").exists()
    graspsim.load_scene(T_HANDLE_SCENE, cache_dir=str(tmp_path / "mine"))
    assert any(e.startswith("decomp-") for e in os.listdir(tmp_path / "mine"))
