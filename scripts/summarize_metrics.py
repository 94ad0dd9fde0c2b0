"""One markdown table of the metrics of several models over the same rooms.

Usage: python3 scripts/summarize_metrics.py OUTDIR NAME... [--paper NAME=VALUES ...] [--paper-heading TEXT]
                                           [--paired A,B ...] [--seeds LABEL=NAME,NAME,... ...] [--per-class]
Reads OUTDIR/NAME/scene_*/metrics.json (semfuse eval) and prints, per model, the mean, the
standard deviation over rooms and the per-room range of each score: the paper's protocol
(visible ground truth) first, then the full ground truth. --paper adds the paper's figures for a
row in a last column, as given (e.g. "standard=0.837,1.606,0.79,0.96" for TP, distance, SA, FA);
--paper-heading names what they are (default "TP / dist / SA / FA"). --paired A,B adds, after
the table, the per-room differences A − B over the rooms both have (mean ± standard deviation,
range, and in how many rooms A is ahead) — differences between models are paired: they share the
rooms, whose spread is far larger than the models' difference.
--seeds LABEL=N1,N2,N3 groups the models of one row trained with different seeds: after the
table, the mean of each score over the rooms for every seed, and the mean, standard deviation
and range of those means across the seeds (the training-seed spread). A --paired of two such
labels pairs seed with seed (N1 of A with N1 of B, …): each seed's room-mean of the paired
differences, and their mean, standard deviation and range across the seeds.
--per-class adds a table of each class's IoU against the full ground truth per model: the mean
over the rooms whose ground truth has the class, and the class's share of the occupied
ground-truth voxels (what loss weighting by class frequency acts on).
"""
import json
import pathlib
import statistics
import sys

COLUMNS = [  # (metrics.json key, heading, digits)
    ("sa_visible", "SA vis", 3),
    ("fa_visible", "FA vis", 3),
    ("tp_visible", "TP vis", 3),
    ("dist_visible_vox", "dist vis (vox)", 2),
    ("miou_visible", "mIoU vis", 3),
    ("sa", "SA full", 3),
    ("completion_tp_rate", "TP full", 3),
    ("miou", "mIoU full", 3),
]


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    out = pathlib.Path(argv[1])
    names, paper, heading, paired, seeds, per_class = [], {}, "TP / dist / SA / FA", [], {}, False
    args = iter(argv[2:])
    for a in args:
        if a == "--paper":
            row, _, values = next(args).partition("=")
            paper[row] = values.replace(",", " / ")
        elif a == "--paper-heading":
            heading = next(args)
        elif a == "--paired":
            first, sep, second = next(args).partition(",")
            if not sep:
                sys.exit("summarize_metrics.py: --paired takes A,B")
            paired.append((first, second))
        elif a == "--seeds":
            label, sep, members = next(args).partition("=")
            if not sep or not members:
                sys.exit("summarize_metrics.py: --seeds takes LABEL=NAME,NAME,...")
            seeds[label] = members.split(",")
        elif a == "--per-class":
            per_class = True
        else:
            names.append(a)
    extra = f" paper ({heading}) |" if paper else ""
    print("| model | rooms | " + " | ".join(h for _, h, _ in COLUMNS) + " |" + extra)
    print("| --- | --- |" + " --- |" * len(COLUMNS) + (" --- |" if paper else ""))
    for name in names:
        rooms = list(load_rooms(out, name).values())
        cells = []
        for key, _, digits in COLUMNS:
            values = [r[key] for r in rooms if key in r]
            if not values:
                cells.append("–")
                continue
            mean = statistics.fmean(values)
            spread = statistics.stdev(values) if len(values) > 1 else 0.0
            cells.append(f"{mean:.{digits}f} ± {spread:.{digits}f} ({min(values):.{digits}f}–{max(values):.{digits}f})")
        print(f"| {name} | {len(rooms)} | " + " | ".join(cells) + " |" + (f" {paper.get(name, '–')} |" if paper else ""))
    if per_class:
        print_per_class(out, names)
    for label, members in seeds.items():
        print_seed_spread(out, label, members)
    for first, second in paired:
        if first in seeds and second in seeds:
            print_seed_paired(out, first, seeds[first], second, seeds[second])
        else:
            print_paired(out, first, second)


def load_rooms(out, name):
    files = sorted((out / name).glob("scene_*/metrics.json"))
    if not files:
        sys.exit(f"summarize_metrics.py: no metrics under {out / name}")
    return {f.parent.name: json.loads(f.read_text()) for f in files}


def spread(values):
    """Mean ± standard deviation (range) of a few numbers."""
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return statistics.fmean(values), sd, min(values), max(values)


def print_across_seeds(heading, means, digits, sign):
    """One score's per-seed values, then their mean ± sd and range; sign "+" for differences."""
    m, sd, lo, hi = spread(means)
    f = f"{sign}.{digits + 1}f"
    seeds_text = " / ".join(format(v, f) for v in means)
    print(f"- {heading}: {seeds_text}; across seeds {m:{f}} ± {sd:.{digits + 1}f} "
          f"(range {lo:{f}} … {hi:{f}})")


def print_seed_spread(out, label, members):
    per_seed = [list(load_rooms(out, m).values()) for m in members]
    print(f"\nSeeds of {label} ({', '.join(members)}), each the mean over its rooms:")
    for key, heading, digits in COLUMNS:
        means = [statistics.fmean(r[key] for r in rooms) for rooms in per_seed if all(key in r for r in rooms)]
        if len(means) != len(members):
            continue
        print_across_seeds(heading, means, digits, "")


def print_seed_paired(out, first, first_members, second, second_members):
    if len(first_members) != len(second_members):
        sys.exit(f"summarize_metrics.py: --paired {first},{second}: the seed groups differ in size")
    pairs = [(load_rooms(out, a), load_rooms(out, b)) for a, b in zip(first_members, second_members)]
    print(f"\nPaired seed by seed, {first} − {second} (each seed's mean over the rooms both have):")
    for key, heading, digits in COLUMNS:
        means = []
        for a, b in pairs:
            diffs = [a[r][key] - b[r][key] for r in sorted(set(a) & set(b)) if key in a[r] and key in b[r]]
            if diffs:
                means.append(statistics.fmean(diffs))
        if len(means) != len(pairs):
            continue
        print_across_seeds(heading, means, digits, "+")


def print_per_class(out, names):
    models = {name: list(load_rooms(out, name).values()) for name in names}
    classes = [c["class"] for c in next(iter(models.values()))[0]["classes"]]
    voxels = {c: 0 for c in classes}
    for room in next(iter(models.values())):
        for c in room["classes"]:
            voxels[c["class"]] += c["gt_voxels"]
    total = max(sum(voxels.values()), 1)
    print("\nIoU per class (full ground truth; mean over the rooms that have the class):\n")
    print("| class | share of occupied | rooms | " + " | ".join(names) + " |")
    print("| --- | --- | --- |" + " --- |" * len(names))
    for cls in classes:
        cells, rooms_with = [], 0
        for name in names:
            ious = [c["iou"] for room in models[name] for c in room["classes"] if c["class"] == cls and c["gt_voxels"] > 0]
            rooms_with = len(ious)
            cells.append(f"{statistics.fmean(ious):.3f}" if ious else "–")
        print(f"| {cls} | {voxels[cls] / total:.3f} | {rooms_with} | " + " | ".join(cells) + " |")


def print_paired(out, first, second):
    a, b = load_rooms(out, first), load_rooms(out, second)
    rooms = sorted(set(a) & set(b))
    print(f"\nPaired over {len(rooms)} rooms, {first} − {second}:")
    for key, heading, digits in COLUMNS:
        diffs = [a[r][key] - b[r][key] for r in rooms if key in a[r] and key in b[r]]
        if not diffs:
            continue
        spread = statistics.stdev(diffs) if len(diffs) > 1 else 0.0
        # Lower is better for the distance; "ahead" counts the rooms where the first is better.
        ahead = sum(d < 0 for d in diffs) if key.startswith("dist") else sum(d > 0 for d in diffs)
        print(f"- {heading}: {statistics.fmean(diffs):+.{digits + 1}f} ± {spread:.{digits + 1}f} "
              f"(range {min(diffs):+.{digits + 1}f} … {max(diffs):+.{digits + 1}f}; ahead in {ahead} of {len(diffs)})")


if __name__ == "__main__":
    main(sys.argv)
