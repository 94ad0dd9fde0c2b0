"""One markdown table of the metrics of several models over the same rooms.

Usage: python3 scripts/summarize_metrics.py OUTDIR NAME... [--paper NAME=VALUES ...] [--paper-heading TEXT]
Reads OUTDIR/NAME/scene_*/metrics.json (semfuse eval) and prints, per model, the mean, the
standard deviation over rooms and the per-room range of each score: the paper's protocol
(visible ground truth) first, then the full ground truth. --paper adds the paper's figures for a
row in a last column, as given (e.g. "standard=0.837,1.606,0.79,0.96" for TP, distance, SA, FA);
--paper-heading names what they are (default "TP / dist / SA / FA").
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
    names, paper, heading = [], {}, "TP / dist / SA / FA"
    args = iter(argv[2:])
    for a in args:
        if a == "--paper":
            row, _, values = next(args).partition("=")
            paper[row] = values.replace(",", " / ")
        elif a == "--paper-heading":
            heading = next(args)
        else:
            names.append(a)
    extra = f" paper ({heading}) |" if paper else ""
    print("| model | rooms | " + " | ".join(h for _, h, _ in COLUMNS) + " |" + extra)
    print("| --- | --- |" + " --- |" * len(COLUMNS) + (" --- |" if paper else ""))
    for name in names:
        files = sorted((out / name).glob("scene_*/metrics.json"))
        if not files:
            sys.exit(f"summarize_metrics.py: no metrics under {out / name}")
        rooms = [json.loads(f.read_text()) for f in files]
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


if __name__ == "__main__":
    main(sys.argv)
