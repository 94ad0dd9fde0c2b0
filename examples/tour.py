"""A tour of semfuse from Python: fuse the shared 7-Scenes frames, reconstruct a generated room with
the shipped model, score it and plot a slice (docs/python.md).

    PYTHONPATH=build/python /usr/bin/python3 examples/tour.py [OUT_DIR]
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # files, no display needed
import matplotlib.pyplot as plt
import numpy as np

import semfuse as sf

repo = pathlib.Path(__file__).resolve().parents[1]
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/tour")
out.mkdir(parents=True, exist_ok=True)


def show(stage, done, total):
    print(f"\r  {stage}: {done}/{total}", end="" if done < total else "\n", flush=True)


# %% 1. Real frames: 50 Kinect views of a 7-Scenes office, fused at 2 cm.
seven = repo.parent / "shared" / "data" / "7scenes-50"
if seven.exists():
    ds = sf.open_dataset(str(seven))
    print(f"{ds.name}: sensors {ds.sensors}, {len(ds.sensor('kinect'))} frames, intrinsics {ds.sensor('kinect').intrinsics}")
    fused = sf.fuse(ds, voxel_size=0.02, progress=show)
    print(f"  grid {fused.grid}, bounds from {fused.bounds_source}")
    vertices, faces, colours = fused.tsdf_mesh()
    print(f"  surface: {len(vertices)} vertices, {len(faces)} triangles")
    # The same thing from arrays: any depth source with poses can be fused.
    frames = [ds.sensor("kinect").frame(i) for i in range(0, 50, 10)]
    mine = sf.Dataset("five-views")
    k = ds.sensor("kinect").intrinsics
    mine.add_sensor("kinect", np.stack([f.depth for f in frames]), (k["fx"], k["fy"], k["cx"], k["cy"]),
                    np.stack([f.pose for f in frames]))
    print(f"  five views alone observe {int(sf.fuse(mine, voxel_size=0.02).observed.sum())} voxels "
          f"of the {int(fused.observed.sum())} the fifty do")
else:
    print(f"(no {seven}: skipping the real frames)")

# %% 2. A generated room seen by a Kinect, reconstructed by the shipped model.
room = sf.simulate_room(seed=7, sensors=["perfect", "kinect"], frames=100, progress=show)
model = sf.Model(str(repo / "models" / "kinect.standard.pt"))
print(f"model: {model.fusion} fusion of {model.sensors}, {model.num_parameters} parameters, classes {model.classes}")
result = model.reconstruct(room, progress=show)
metrics = sf.evaluate(result, room)
print(f"  SA {metrics['sa']:.3f}  SA(visible) {metrics['sa_visible']:.3f}  mIoU {metrics['miou']:.3f}")
baseline = sf.evaluate(sf.fuse(room, sensors=["kinect"], voxel_size=model.voxel_size), room)
print(f"  the input alone (argmin of the fused data term): SA {baseline['sa']:.3f}")

# %% 3. A horizontal slice at 1 m: ground truth against the reconstruction.
grid = result.grid
k = int(round((1.0 - grid.origin[2]) / grid.voxel_size))
palette = np.array([[214, 214, 140], [152, 223, 138], [174, 199, 232], [31, 119, 180], [188, 189, 34],
                    [255, 152, 150], [140, 86, 75], [255, 127, 14], [148, 103, 189], [44, 160, 44],
                    [227, 119, 194], [255, 255, 255]], np.uint8)  # SSCNet classes, free white


def colour(labels):
    rgb = palette[np.minimum(labels, len(palette) - 1)]
    rgb[labels == 255] = 60  # unknown
    return rgb


fig, axes = plt.subplots(1, 2, figsize=(10, 5))
for ax, (title, labels) in zip(axes, [("ground truth", room.ground_truth.labels[k]), ("reconstruction", result.labels[k])]):
    ax.imshow(colour(labels), origin="lower", extent=[grid.origin[0], grid.origin[0] + grid.dims[0] * grid.voxel_size,
                                                       grid.origin[1], grid.origin[1] + grid.dims[1] * grid.voxel_size])
    ax.set_title(f"{title}, z = 1 m")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
fig.tight_layout()
fig.savefig(out / "slice.png", dpi=100)
print(f"wrote {out / 'slice.png'}")
