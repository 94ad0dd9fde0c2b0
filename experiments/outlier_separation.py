"""Do a noisy sensor's confidence features, or its learned confidence, single out its outlier voxels?

Usage: PYTHONPATH=build/python /usr/bin/python3 experiments/outlier_separation.py ROOM LEARNED_MODEL [FRAME_STEP]
ROOM: a generated room with kinect and noisy-kinect (the simulator records each frame's outlier
pixels); LEARNED_MODEL: a kinect + noisy-kinect learned model. Splits the noisy sensor's frames by
their outlier masks into an outliers-only and an inliers-only sensor; an outlier voxel is one both
sensors observe where at least half of the noisy sensor's observations came through outlier
pixels (the confidence cancels where one sensor alone observes). Prints the ROC AUC of simple
feature scores and of the learned confidence for those voxels (0.5: no separation), and of a
candidate feature not (yet) among the 13: the fraction of a voxel's observations that came
through "suspect" pixels, whose depth differs from all 8 neighbours' by more than 5 %.
"""
import sys

import numpy as np

import semfuse as sf


def auc(score, positive):
    """Mann–Whitney AUC, ties counted half."""
    order = np.argsort(score, kind="stable")
    s = score[order]
    ranks = np.empty(len(score))
    i = 0
    while i < len(s):
        j = i
        while j < len(s) and s[j] == s[i]:
            j += 1
        ranks[order[i:j]] = 0.5 * (i + 1 + j)
        i = j
    p = positive.sum()
    return (ranks[positive].sum() - p * (p + 1) / 2) / (p * (len(score) - p))


def suspect_pixels(depth, threshold=0.05):
    """Pixels whose depth differs from every valid 8-neighbour's by more than threshold·depth:
    an outlier differs from all of them, a pixel on a true depth edge agrees with some."""
    pad = np.pad(depth, ((0, 0), (1, 1), (1, 1)), mode="edge")
    h, w = depth.shape[1:]
    closest = np.full(depth.shape, np.inf)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dy or dx:
                nb = pad[:, 1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
                closest = np.minimum(closest, np.where(nb > 0, np.abs(depth - nb), np.inf))
    return (depth > 0) & (closest > threshold * np.maximum(depth, 1e-3))


def main(room, model_path, step=10):
    ds = sf.open_dataset(room)
    gt = ds.ground_truth
    clean, noisy = ds.sensor("kinect"), ds.sensor("noisy-kinect")
    k = noisy.intrinsics
    K = (k["fx"], k["fy"], k["cx"], k["cy"])
    idx = range(0, len(noisy), step)
    fk, fn = [clean.frame(i) for i in idx], [noisy.frame(i) for i in idx]
    dk, dn = np.stack([f.depth for f in fk]), np.stack([f.depth for f in fn])
    pk, pn = np.stack([f.pose for f in fk]), np.stack([f.pose for f in fn])
    mask = np.stack([f.outlier_mask for f in fn]).astype(bool)

    split = sf.Dataset("split", classes=ds.classes)
    split.add_sensor("kinect", dk, K, pk, model="kinect")
    split.add_sensor("noisy-kinect", dn, K, pn, model="noisy-kinect")
    split.add_sensor("outliers", np.where(mask, dn, 0), K, pn)
    split.add_sensor("inliers", np.where(mask, 0, dn), K, pn)
    suspect = suspect_pixels(dn)
    split.add_sensor("suspect", np.where(suspect, dn, 0), K, pn)
    split.set_ground_truth(gt.labels, gt.grid.origin, gt.grid.voxel_size)
    model = sf.Model(model_path)
    fused = sf.fuse(split, voxel_size=model.voxel_size, features=True)
    n_noisy, n_clean, n_out = (fused.sensor_count(s) for s in ("noisy-kinect", "kinect", "outliers"))
    both = (n_noisy > 0) & (n_clean > 0)
    positive = ((2 * n_out >= n_noisy) & both)[both]
    features = fused.sensor_features("noisy-kinect")[both]
    suspect_fraction = (fused.sensor_count("suspect") / np.maximum(n_noisy, 1))[both]

    pair = sf.Dataset("pair", classes=ds.classes)
    pair.add_sensor("kinect", dk, K, pk, model="kinect")
    pair.add_sensor("noisy-kinect", dn, K, pn, model="noisy-kinect")
    pair.set_ground_truth(gt.labels, gt.grid.origin, gt.grid.voxel_size)
    confidence = model.reconstruct(pair).confidences["noisy-kinect"][both]

    print(f"{room}: every {step}th frame, {both.sum()} voxels both sensors observe, {positive.sum()} outlier voxels")
    print(f"  AUC, mean |3x3 depth-patch residual|:  {auc(np.abs(features[:, :9]).mean(axis=1), positive):.3f}")
    print(f"  AUC, |centre residual|:                {auc(np.abs(features[:, 4]), positive):.3f}")
    print(f"  AUC, learned confidence (low = outlier): {auc(-confidence, positive):.3f}")
    print(f"  AUC, fraction through suspect pixels:  {auc(suspect_fraction, positive):.3f} "
          f"(suspect pixels: {suspect.sum()}, {(suspect & mask).sum() / mask.sum():.3f} of the outliers)")
    print(f"  AUC, feature 13 (group o, isolated):   {auc(features[:, 13], positive):.3f}")
    print(f"  confidence: outlier voxels {confidence[positive].mean():.4f}, others {confidence[~positive].mean():.4f}")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) == 4 else 10)
