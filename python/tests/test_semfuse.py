"""The Python module against the CLI and its own contract: equal results, clear errors, NumPy views,
the GIL released during long work. Run by ctest (`python`) with the build tree on PYTHONPATH."""
import json
import os
import pathlib
import subprocess
import threading

import numpy as np
import pytest

import semfuse as sf

REPO = pathlib.Path(__file__).resolve().parents[2]
CLI = os.environ.get("SEMFUSE_CLI", str(REPO / "build" / "apps" / "semfuse" / "semfuse"))
DATA = pathlib.Path(os.environ.get("SEMFUSE_TEST_DATA_DIR", str(REPO.parent / "shared" / "data")))
MODEL = REPO / "models" / "kinect.standard.pt"


def shared(name):
    """../shared/data/NAME; skipped where absent, failed under CI=true (CI cannot pass by skipping)."""
    path = DATA / name
    if not path.exists():
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but test data '{name}' is missing under {DATA}")
        pytest.skip(f"test data '{name}' not found under {DATA} (clone ../shared beside the repo)")
    return path


def cli(*args):
    result = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    return result


@pytest.fixture(scope="module")
def seven_scenes():
    return sf.open_dataset(str(shared("7scenes-50")))


@pytest.fixture(scope="module")
def room():
    """Room 0 of `semfuse simulate --seed 5`, 24 frames of a perfect sensor and a Kinect."""
    return sf.simulate_room(seed=5, sensors=["perfect", "kinect"], frames=24, width=160, height=120)


def test_fusion_through_python_equals_the_cli(seven_scenes, tmp_path):
    fused = sf.fuse(seven_scenes, voxel_size=0.04)
    cli("fuse", "-q", "--dataset", shared("7scenes-50"), "--voxel-size", 0.04, "--out", tmp_path / "out")
    with np.load(tmp_path / "out" / "volumes.npz") as v:
        assert fused.tsdf.shape == v["tsdf"].shape == fused.grid.shape
        np.testing.assert_array_equal(fused.tsdf, v["tsdf"])
        np.testing.assert_array_equal(fused.weight, v["weight"])
        np.testing.assert_array_equal(fused.labels, v["labels"])
        np.testing.assert_array_equal(fused.data_term, v["data_term"])
        np.testing.assert_array_equal(fused.sensor_count("kinect"), v["sensor_kinect_count"])
        np.testing.assert_array_equal(fused.sensor_data_term("kinect"), v["sensor_kinect_data_term"])
        np.testing.assert_allclose(fused.grid.origin, v["origin"])
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert fused.grid.dims == tuple(summary["grid"]["dims"])
    vertices, faces, colours = fused.tsdf_mesh()
    assert vertices.shape[1] == 3 and faces.shape[1] == 3 and len(faces) > 1000
    assert faces.max() < len(vertices) and colours.shape == vertices.shape


def test_frames_given_as_arrays_fuse_like_the_files_they_came_from(seven_scenes):
    kinect = seven_scenes.sensor("kinect")
    frames = [kinect.frame(i) for i in range(0, len(kinect), 5)]
    depth = np.stack([f.depth for f in frames])
    poses = np.stack([f.pose for f in frames])
    assert depth.dtype == np.float32 and depth.shape == (10, 480, 640)
    ds = sf.Dataset("arrays")
    k = kinect.intrinsics
    ds.add_sensor("kinect", depth, (k["fx"], k["fy"], k["cx"], k["cy"]), poses)
    bounds = (-2.5, -1.5, 1.0, 0.5, 1.0, 3.5)
    a = sf.fuse(ds, voxel_size=0.05, bounds=bounds)
    b = sf.fuse(seven_scenes, voxel_size=0.05, bounds=bounds, frame_step=5)
    np.testing.assert_array_equal(a.tsdf, b.tsdf)
    np.testing.assert_array_equal(a.labels, b.labels)
    # A 3×3 K and a dict name the same camera.
    K = np.array([[k["fx"], 0, k["cx"]], [0, k["fy"], k["cy"]], [0, 0, 1]])
    ds.add_sensor("k2", depth[:2], K, poses[:2])
    ds.add_sensor("k3", depth[:2], dict(fx=k["fx"], fy=k["fy"], cx=k["cx"], cy=k["cy"]), poses[:2])
    assert ds.sensor("k2").intrinsics == ds.sensor("k3").intrinsics == kinect.intrinsics


def test_bad_inputs_raise_the_clis_errors(tmp_path):
    ds = sf.Dataset("bad")
    depth = np.ones((2, 12, 16), np.float32)
    poses = np.stack([np.eye(4)] * 2)
    intrinsics = (20.0, 20.0, 8.0, 6.0)
    for value, word in [(np.nan, "NaN"), (np.inf, "inf"), (-1.0, "negative")]:
        d = depth.copy()
        d[1, 3, 4] = value
        with pytest.raises(ValueError, match=word):
            ds.add_sensor("s", d, intrinsics, poses)
    with pytest.raises(ValueError, match="millimetre"):
        ds.add_sensor("s", (depth * 1000).astype(np.uint16), intrinsics, poses)
    with pytest.raises(ValueError, match=r"poses: expected shape \(2, 4, 4\)"):
        ds.add_sensor("s", depth, intrinsics, poses[:1])
    skewed = poses.copy()
    skewed[1, 0, 0] = 2
    with pytest.raises(ValueError, match="pose 1"):
        ds.add_sensor("s", depth, intrinsics, skewed)
    with pytest.raises(ValueError, match="intrinsics"):
        ds.add_sensor("s", depth, (20.0, 20.0), poses)
    ds.add_sensor("s", depth, intrinsics, poses)
    with pytest.raises(ValueError, match="already has a sensor 's'"):
        ds.add_sensor("s", depth, intrinsics, poses)
    with pytest.raises(ValueError, match="no sensor 'lidar'"):
        sf.fuse(ds, sensors=["lidar"])
    with pytest.raises(sf.IoError, match="nowhere"):
        sf.open_dataset(str(tmp_path / "nowhere"))
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(sf.ModelError, match="junk.pt"):
        sf.Model(str(tmp_path / "junk.pt"))
    # IoError is an OSError, ModelError a ValueError: generic handlers catch them.
    assert issubclass(sf.IoError, OSError) and issubclass(sf.ModelError, ValueError)


def test_volumes_are_read_only_views_that_keep_their_owner_alive(room):
    fused = sf.fuse(room, sensors=["perfect"])
    tsdf = fused.tsdf
    assert not tsdf.flags.writeable and tsdf.base is not None
    with pytest.raises(ValueError):
        tsdf[0, 0, 0] = 1
    expected = np.array(tsdf)  # a copy
    del fused
    import gc

    gc.collect()
    np.testing.assert_array_equal(tsdf, expected)
    grid = room.ground_truth.grid
    centres = grid.voxel_centers(np.array([[0, 0, 0], [2, 1, 3]]))
    np.testing.assert_allclose(centres[1] - centres[0], grid.voxel_size * np.array([2, 1, 3]))


def test_a_simulated_room_is_the_clis_and_its_perfect_fusion_matches_its_ground_truth(room, tmp_path):
    cli("simulate", "-q", "--seed", 5, "--sensors", "perfect,kinect", "--frames", 24, "--width", 160, "--height", 120,
        "--out", tmp_path / "sim")
    with np.load(tmp_path / "sim" / "scene_0000" / "ground_truth.npz") as g:
        np.testing.assert_array_equal(room.ground_truth.labels, g["labels"])
        np.testing.assert_array_equal(room.visible, g["visible"])
    fused = sf.fuse(room, sensors=["perfect"])
    metrics = sf.evaluate(fused, room)
    assert metrics["observed_occupied"] > 1000
    assert metrics["sa_observed"] > 0.85, metrics["sa_observed"]
    assert {"sa", "fa", "miou", "sa_visible", "classes"} <= metrics.keys()
    with pytest.raises(ValueError, match="features=True"):
        fused.sensor_features("perfect")
    kinect = sf.fuse(room, sensors=["kinect"], features=True)
    features = kinect.sensor_features("kinect")
    observed = fused.sensor_count("perfect") > 0
    assert features.shape == fused.grid.shape + (15,)
    assert np.abs(features[..., :9]).max() <= 3 + 1e-5  # depth-patch residuals clamped to ±3 bands (a mean: rounding)
    assert (features[..., 11:13] == 0).all()  # no stereo: no NCC
    assert ((features[..., 13] >= 0) & (features[..., 13] <= 1)).all()  # a fraction of the observations
    assert (features[..., 14][kinect.sensor_count("kinect") > 0] > 0).all()  # the measured depth
    assert np.count_nonzero(features[..., 9]) > 0.5 * observed.sum()


def test_ground_truth_given_as_arrays_scores_like_the_simulators(room):
    fused = sf.fuse(room, sensors=["kinect"])
    gt = room.ground_truth
    mine = sf.Dataset("copy", classes=room.classes)
    kinect = room.sensor("kinect")
    frames = [kinect.frame(i) for i in range(len(kinect))]
    k = kinect.intrinsics
    mine.add_sensor("kinect", np.stack([f.depth for f in frames]), (k["fx"], k["fy"], k["cx"], k["cy"]),
                    np.stack([f.pose for f in frames]), labels=np.stack([f.labels for f in frames]))
    mine.set_ground_truth(gt.labels, gt.grid.origin, gt.grid.voxel_size, visible=room.visible)
    again = sf.fuse(mine, sensors=["kinect"])
    np.testing.assert_array_equal(again.labels, fused.labels)
    assert sf.evaluate(again, mine) == sf.evaluate(fused, room)
    with pytest.raises(ValueError, match="label 40"):
        mine.set_ground_truth(np.full((2, 2, 2), 40, np.uint8), (0, 0, 0), 0.05)


def test_reconstruction_through_python_equals_the_cli(room, tmp_path):
    if not MODEL.exists():
        pytest.fail(f"the shipped model {MODEL} is missing")
    model = sf.Model(str(MODEL))
    assert model.fusion == "standard" and model.sensors == ["kinect"] and len(model.classes) == 11
    result = model.reconstruct(room)  # in memory: the simulator's float depth
    assert result.probabilities.shape == result.grid.shape + (12,)
    np.testing.assert_allclose(result.probabilities.sum(axis=-1), 1, atol=1e-4)
    np.testing.assert_array_equal(result.labels, result.probabilities.argmax(axis=-1))
    assert result.confidences == {}
    meshes = result.class_meshes()
    assert "floor" in meshes and meshes["floor"][1].shape[1] == 3
    assert sf.evaluate(result, room)["sa_visible"] > 0.5

    # The same room written by the CLI (depth stored in millimetres) and read back: Python and
    # the CLI reconstruct and score it identically.
    cli("simulate", "-q", "--seed", 5, "--sensors", "perfect,kinect", "--frames", 24, "--width", 160, "--height", 120,
        "--out", tmp_path / "sim")
    scene = tmp_path / "sim" / "scene_0000"
    on_disk = sf.open_dataset(str(scene))
    from_disk = model.reconstruct(on_disk)
    python_metrics = sf.evaluate(from_disk, on_disk)
    cli("reconstruct", "-q", "--dataset", scene, "--model", MODEL, "--out", tmp_path / "rec")
    cli("eval", "--pred", tmp_path / "rec", "--gt", scene)
    with np.load(tmp_path / "rec" / "volumes.npz") as v:
        np.testing.assert_array_equal(from_disk.labels, v["labels"])
        np.testing.assert_array_equal(from_disk.probabilities, v["probabilities"])
    cli_metrics = json.loads((tmp_path / "rec" / "metrics.json").read_text())
    for key in ["sa", "fa", "sa_visible", "completion_tp_rate", "miou", "sa_observed"]:
        assert python_metrics[key] == pytest.approx(cli_metrics[key], abs=1e-12), key


def test_a_real_scans_box_gets_the_border_bounds_do_not(seven_scenes, tmp_path):
    model = sf.Model(str(REPO / "models" / "kinect.geometry.pt"))
    auto = model.reconstruct(seven_scenes)  # the box of what the frames observed
    assert auto.border == 16
    cli("reconstruct", "-q", "--dataset", shared("7scenes-50"), "--out", tmp_path / "rec")
    with np.load(tmp_path / "rec" / "volumes.npz") as v:
        np.testing.assert_array_equal(auto.labels, v["labels"])
    none = model.reconstruct(seven_scenes, border=0)
    assert none.border == 0
    # Without context past the faces the network builds structure on them.
    faces = np.concatenate([a[[0, -1]].ravel() for a in (none.labels, none.labels.transpose(1, 0, 2),
                                                         none.labels.transpose(2, 0, 1))])
    faces_auto = np.concatenate([a[[0, -1]].ravel() for a in (auto.labels, auto.labels.transpose(1, 0, 2),
                                                              auto.labels.transpose(2, 0, 1))])
    assert (faces == 0).mean() > (faces_auto == 0).mean() + 0.2
    box = model.reconstruct(seven_scenes, bounds=(-2, -1.5, 1, 0, 0.5, 3))
    assert box.border == 0  # a box the user gave is the scene's own
    assert box.grid.dims == (40, 40, 40)
    with pytest.raises(ValueError, match="border"):
        model.reconstruct(seven_scenes, border=-2)
    with pytest.raises(ValueError, match="bounds"):
        model.reconstruct(seven_scenes, bounds=(0, 0, 2, 1, 1, 1))


def test_progress_reaches_the_callback_and_its_exceptions_come_back(room):
    calls = []
    sf.fuse(room, sensors=["kinect"], progress=lambda stage, done, total: calls.append((stage, done, total)))
    assert calls and calls[-1][1] == calls[-1][2] == 24 and calls[-1][0] == "kinect"

    class Stop(Exception):
        pass

    def stop(stage, done, total):
        raise Stop(f"stopped at {done}")

    with pytest.raises(Stop, match="stopped at"):
        sf.fuse(room, sensors=["kinect"], progress=stop)


def test_fusion_releases_the_gil(room):
    """A second Python thread keeps running while fusion works in C++: between the first and the
    last progress call (made from the fusing thread) the main thread's loop advances. Were the
    GIL held across the call, it could not run at all in between."""
    ticks = [0]
    seen = []
    done = threading.Event()

    def work():
        sf.fuse(room, voxel_size=0.03, progress=lambda stage, n, total: seen.append(ticks[0]))
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    while not done.is_set():
        ticks[0] += 1
    worker.join()
    assert len(seen) >= 48  # two sensors × 24 frames
    assert seen[-1] - seen[0] > 10000, (seen[0], seen[-1])
