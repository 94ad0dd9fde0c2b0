"""One markdown table of the metrics of several models over the same rooms.

Usage: python3 scripts/summarize_metrics.py OUTDIR NAME... [--paper NAME=VALUES ...] [--paper-heading TEXT]
                                           [--paired A,B ...]
Reads OUTDIR/NAME/scene_*/metrics.json (semfuse eval) and prints, per model, the mean, the
standard deviation over rooms and the per-room range of each score: the paper's protocol
(visible ground truth) first, then the full ground truth. --paper adds the paper's figures for a
row in a last column, as given (e.g. "standard=0.837,1.606,0.79,0.96" for TP, distance, SA, FA);
--paper-heading names what they are (default "TP / dist / SA / FA"). --paired A,B adds, after
the table, the per-room differences A − B over the rooms both have (mean ± standard deviation,
range, and in how many rooms A is ahead) — differences between models are paired: they share the
rooms, whose spread is far larger than the models' difference.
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
    names, paper, heading, paired = [], {}, "TP / dist / SA / FA", []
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
    for first, second in paired:
        print_paired(out, first, second)


def load_rooms(out, name):
    files = sorted((out / name).glob("scene_*/metrics.json"))
    if not files:
        sys.exit(f"summarize_metrics.py: no metrics under {out / name}")
    return {f.parent.name: json.loads(f.read_text()) for f in files}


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
