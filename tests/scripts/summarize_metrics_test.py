"""scripts/summarize_metrics.py on metrics.json files of known values: the table's means, spreads
and ranges, paired differences, seed groups and the per-class IoU table, to the printed digit."""
import json
import pathlib
import subprocess
import sys
import tempfile
import unittest

SCRIPT = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "summarize_metrics.py"


def write_room(out, model, room, sa_visible, dist, ious):
    d = out / model / room
    d.mkdir(parents=True)
    classes = [{"class": c, "gt_voxels": n, "iou": iou, "pred_voxels": n} for c, (n, iou) in ious.items()]
    d.joinpath("metrics.json").write_text(json.dumps({"sa_visible": sa_visible, "dist_visible_vox": dist,
                                                      "classes": classes}))


def run(out, *args):
    return subprocess.run([sys.executable, str(SCRIPT), str(out), *args], check=True, capture_output=True,
                          text=True).stdout


class SummarizeMetrics(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.out = pathlib.Path(self.tmp.name)
        # a: SA vis 0.90 / 0.80, b: 0.85 / 0.81; "window" absent from room 1's ground truth.
        write_room(self.out, "a", "scene_0000", 0.90, 1.0, {"wall": (300, 0.8), "window": (100, 0.4)})
        write_room(self.out, "a", "scene_0001", 0.80, 3.0, {"wall": (600, 0.6), "window": (0, 0.0)})
        write_room(self.out, "b", "scene_0000", 0.85, 2.0, {"wall": (300, 0.7), "window": (100, 0.6)})
        write_room(self.out, "b", "scene_0001", 0.81, 2.0, {"wall": (600, 0.5), "window": (0, 0.0)})

    def tearDown(self):
        self.tmp.cleanup()

    def test_rows_are_mean_sd_and_range_over_the_rooms(self):
        text = run(self.out, "a", "b")
        # mean 0.85, sample sd of (0.90, 0.80) = 0.0707; missing keys print as –.
        self.assertIn("| a | 2 | 0.850 ± 0.071 (0.800–0.900) | – |", text)
        self.assertIn("| b | 2 | 0.830 ± 0.028 (0.810–0.850) | – |", text)

    def test_paired_differences_count_where_the_first_is_better(self):
        text = run(self.out, "a", "b", "--paired", "a,b")
        # SA: +0.05 and −0.01; distance: −1 (better) and +1 (worse).
        self.assertIn("- SA vis: +0.0200 ± 0.0424 (range -0.0100 … +0.0500; ahead in 1 of 2)", text)
        self.assertIn("- dist vis (vox): +0.000 ± 1.414 (range -1.000 … +1.000; ahead in 1 of 2)", text)

    def test_seed_groups_give_the_spread_of_the_room_means(self):
        text = run(self.out, "a", "--seeds", "s=a,b")
        self.assertIn("- SA vis: 0.8500 / 0.8300; across seeds 0.8400 ± 0.0141 (range 0.8300 … 0.8500)", text)

    def test_per_class_iou_skips_rooms_without_the_class(self):
        text = run(self.out, "a", "b", "--per-class")
        # wall: 900 of 1000 occupied voxels, both rooms; window: room 0 only.
        self.assertIn("| wall | 0.900 | 2 | 0.700 | 0.600 |", text)
        self.assertIn("| window | 0.100 | 1 | 0.400 | 0.600 |", text)


if __name__ == "__main__":
    unittest.main()
