#!/usr/bin/python3
"""Training curves of semfuse models: loss per epoch and validation SA/FA, one PNG.

Usage: scripts/plot_training.sh OUT.png MODEL.log.csv [MORE.log.csv ...]
Reads the logs `semfuse train` writes beside every checkpoint (columns epoch, steps, loss,
loss_semantic, loss_free, seconds, val_sa, val_fa, val_tp[, lr]).
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_log(path):
    rows = list(csv.DictReader(open(path)))
    def col(name):
        return [(int(r["epoch"]), float(r[name])) for r in rows if r.get(name) not in (None, "")]
    return {k: col(k) for k in ("loss", "loss_semantic", "loss_free", "val_sa", "val_fa", "val_tp", "lr")}


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    out, logs = argv[1], argv[2:]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, path in enumerate(logs):
        name = os.path.basename(path).replace(".log.csv", "")
        log = read_log(path)
        colour = colours[i % len(colours)]  # one colour per model in every panel
        for ax, key, style in ((axes[0], "loss", "-"), (axes[1], "val_sa", "o-"), (axes[2], "lr", "-")):
            if log[key]:
                xs, ys = zip(*log[key])
                ax.plot(xs, ys, style, color=colour, label=name, markersize=3)
        if log["val_fa"]:
            xs, ys = zip(*log["val_fa"])
            axes[1].plot(xs, ys, "s--", color=colour, label=name + " FA", markersize=3, alpha=0.6)
    for ax, title in zip(axes, ("training loss L_s + λ_f L_f (epoch mean)", "validation SA (and FA)", "learning rate")):
        ax.set_title(title)
        ax.set_xlabel("epoch")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    axes[0].set_yscale("log")
    axes[2].set_yscale("log")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print("wrote", out)


if __name__ == "__main__":
    main(sys.argv)
