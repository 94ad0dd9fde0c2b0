"""The rows of experiments/seven_scenes_noisy.sh, through the Python module: the real frames and a
noisy copy as one dataset, the all-frames ground truth, each row reconstructed and scored.

Usage: seven_scenes_noisy.py FRAMES_DIR EVAL_DIR STANDARD_MODEL LEARNED_MODEL
Writes EVAL_DIR/<row>/scene_7scenes/metrics.json (the layout scripts/summarize_metrics.py reads).
"""
import json
import pathlib
import sys

import numpy as np

import semfuse as sf

OUTLIER_FRACTION, OUTLIER_SIGMA_M, SEED = 0.01, 2.0, 2026


def noisy_copy(depth, rng):
    """1 % of the valid pixels get N(0, (2 m)²) added, reflected to stay positive (the simulator's
    noisy-kinect, on real depth)."""
    out = depth.copy()
    hit = (out > 0) & (rng.random(out.shape) < OUTLIER_FRACTION)
    out[hit] = np.maximum(np.abs(out[hit] + rng.normal(0, OUTLIER_SIGMA_M, hit.sum())), 1e-3)
    return out, hit.mean() / max((depth > 0).mean(), 1e-9)


def main(frames_dir, eval_dir, standard_model, learned_model):
    real = sf.open_dataset(frames_dir)
    kinect = real.sensor("kinect")
    frames = [kinect.frame(i) for i in range(len(kinect))]
    depth = np.stack([f.depth for f in frames])
    poses = np.stack([f.pose for f in frames])
    k = kinect.intrinsics
    intrinsics = (k["fx"], k["fy"], k["cx"], k["cy"])
    noisy, fraction = noisy_copy(depth, np.random.default_rng(SEED))
    model = sf.Model(standard_model)
    voxel = model.voxel_size

    # Ground truth: every frame of the real sensor, fused; unobserved voxels unknown. The same
    # voxels are the "visible" ground truth (what the dense trajectory sees).
    gt = sf.fuse(real, voxel_size=voxel)
    labels = np.array(gt.labels)
    data = sf.Dataset("7scenes-noisy", classes=["occupied"])
    data.add_sensor("kinect", depth, intrinsics, poses, model="kinect")
    data.add_sensor("noisy-kinect", noisy, intrinsics, poses, model="noisy-kinect")
    data.set_ground_truth(labels, gt.grid.origin, gt.grid.voxel_size, visible=(labels != 255).astype(np.uint8))
    print(f"7-Scenes: {len(frames)} frames, ground truth {gt.grid}, noisy copy {fraction:.4f} outliers (seed {SEED})")

    inputs = dict(frame_step=10)
    rows = {
        "input": lambda: sf.fuse(data, voxel_size=voxel, **inputs),  # on the ground truth's grid
        "standard": lambda: model.reconstruct(data, **inputs),
        "inverse-variance": lambda: model.reconstruct(data, weighting="inverse-variance", **inputs),
        "inverse-depth": lambda: model.reconstruct(data, weighting="inverse-depth", **inputs),
        "learned": lambda: sf.Model(learned_model).reconstruct(data, **inputs),
    }
    # What no frame observed is unknown in the ground truth and unscored; the share of it a row
    # labels occupied says whether the networks close the scan's box with walls.
    unknown = labels == 255
    for row, run in rows.items():
        result = run()
        metrics = sf.evaluate(result, data)
        metrics["seed"] = SEED
        metrics["unknown_labelled_occupied"] = float((np.array(result.labels)[unknown] == 0).mean())
        out = pathlib.Path(eval_dir) / row / "scene_7scenes"
        out.mkdir(parents=True, exist_ok=True)
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
        print(f"{row:17s} SA {metrics['sa']:.3f}  FA {metrics['fa']:.3f}  TP {metrics['completion_tp_rate']:.3f}  "
              f"dist {metrics['surface_distance_vox']:.2f} vox  unobserved labelled occupied "
              f"{metrics['unknown_labelled_occupied']:.3f}")


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    main(*sys.argv[1:])
