"""How much can confidences gain at all on kinect + noisy-kinect? The oracle row.

Usage: PYTHONPATH=build/python /usr/bin/python3 experiments/outlier_oracle.py STANDARD_MODEL ROOM...
STANDARD_MODEL: a kinect + noisy-kinect standard model; ROOM: generated rooms with both sensors
(the simulator records each noisy frame's outlier pixels). Per room, inputs from every 10th frame,
scored against the visible ground truth (the paper's protocol), the standard network on
  standard   both sensors, uniform mean (what the learned confidences start from);
  oracle     both sensors, the noisy sensor's outlier pixels removed: confidence 0 exactly on the
             outliers' rays and 1 elsewhere, the best a per-pixel confidence can do;
  kinect     the clean sensor alone.
Prints SA_visible per room and the mean of oracle − standard: the head-room of learned fusion.
"""
import sys

import numpy as np

import semfuse as sf

STEP = 10


def sa_visible(model, room, noisy_depth):
    ds = sf.open_dataset(room)
    clean, noisy = ds.sensor("kinect"), ds.sensor("noisy-kinect")
    k = clean.intrinsics
    K = (k["fx"], k["fy"], k["cx"], k["cy"])
    idx = range(0, len(clean), STEP)
    fk = [clean.frame(i) for i in idx]
    fn = [noisy.frame(i) for i in idx]
    pair = sf.Dataset("pair", classes=ds.classes)
    pair.add_sensor("kinect", np.stack([f.depth for f in fk]), K, np.stack([f.pose for f in fk]),
                    labels=np.stack([f.labels for f in fk]), model="kinect")
    if noisy_depth is not None:
        pair.add_sensor("noisy-kinect", noisy_depth(fn), K, np.stack([f.pose for f in fn]),
                        labels=np.stack([f.labels for f in fn]), model="noisy-kinect")
    gt = ds.ground_truth
    pair.set_ground_truth(gt.labels, gt.grid.origin, gt.grid.voxel_size, visible=ds.visible)
    sensors = ["kinect"] if noisy_depth is None else ["kinect", "noisy-kinect"]
    return sf.evaluate(model.reconstruct(pair, sensors=sensors), pair)["sa_visible"]


def main(model_path, rooms):
    model = sf.Model(model_path)
    rows = {"standard": lambda fn: np.stack([f.depth for f in fn]),
            "oracle": lambda fn: np.stack([np.where(f.outlier_mask, 0, f.depth) for f in fn]),
            "kinect": None}
    results = {name: [] for name in rows}
    for room in rooms:
        for name, depth in rows.items():
            results[name].append(sa_visible(model, room, depth))
        print(room, " ".join(f"{n} {v[-1]:.4f}" for n, v in results.items()), flush=True)
    for name, values in results.items():
        print(f"{name:9s} SA_visible {np.mean(values):.4f} +- {np.std(values):.4f}")
    gain = np.array(results["oracle"]) - np.array(results["standard"])
    print(f"oracle - standard: {gain.mean():+.4f} +- {gain.std():.4f} (min {gain.min():+.4f}, max {gain.max():+.4f})")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
