"""edac plot as a user runs it: a valid SVG with one line per run (or per group, with its mean
± std) and the published score of the runs' task as a dashed line, reference labels that lie
close together stacked apart, a run named twice counted once, a valid PNG, and bad input refused
by name with any existing figure left as it was.

    plot_test.py EDAC WORK
"""
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(__file__))
import fixture  # noqa: E402

SVG = "{http://www.w3.org/2000/svg}"
PLOT_SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "web", "dist", "plot.mjs")  # edac plot's renderer
failures = []


def check(condition, what):
    if not condition:
        failures.append(what)
        print("FAIL:", what, flush=True)


def plot(edac, *args):
    return subprocess.run([edac, "plot", *args], capture_output=True, text=True, timeout=120)


def lines_and_dots(path):
    """The paths of the line mark and the circles of the dot mark (Observable Plot's aria labels)."""
    root = ET.parse(path).getroot()
    check(root.tag == SVG + "svg", f"{path}: root element {root.tag}")
    groups = {g.get("aria-label"): g for g in root.iter(SVG + "g")}
    lines = len(list(groups["line"].iter(SVG + "path"))) if "line" in groups else 0
    dots = len(list(groups["dot"].iter(SVG + "circle"))) if "dot" in groups else 0
    labels = sorted(t.text or "" for t in groups["text"].iter(SVG + "text")) if "text" in groups else []
    return lines, dots, labels


def references(path):
    """The reference lines drawn and the labels with the y of each (the SVG's pixels)."""
    root = ET.parse(path).getroot()
    groups = {g.get("aria-label"): g for g in root.iter(SVG + "g")}
    rules = len(list(groups["reference"].iter(SVG + "line"))) if "reference" in groups else 0
    labels = []
    for t in groups["reference label"].iter(SVG + "text") if "reference label" in groups else []:
        m = re.fullmatch(r"translate\(([-\d.e]+),([-\d.e]+)\)", t.get("transform", ""))
        labels.append((t.text or "", float(m.group(2)) if m else float("nan")))
    return rules, labels


def main():
    edac, work = sys.argv[1], sys.argv[2]
    runs = fixture.make(edac, work)
    sweep = os.path.join(runs, "sweep")
    out = os.path.join(work, "curves.svg")

    r = plot(edac, sweep, "--out", out)
    check(r.returncode == 0, f"edac plot: {r.returncode} {r.stderr}")
    lines, dots, labels = lines_and_dots(out)
    check(lines == 3 and dots == 4 + 4 + 2, f"one line per run, a dot per score: {lines} lines, {dots} dots")
    check(labels == sorted(os.path.join(sweep, n) for n in ["n10-seed0", "n10-seed1", "n20-seed0"]), f"labels {labels}")

    # A run named twice (on its own and inside its sweep, or as ./x and x) is one run, one seed.
    r = plot(edac, sweep, os.path.join(sweep, "n10-seed0"), os.path.join(sweep, ".", "n10-seed0"), "--group-by", "num_critics",
             "--out", out)
    check(r.returncode == 0 and "3 runs" in r.stdout and "named twice" in r.stderr, f"a run named twice: {r.stdout} {r.stderr}")

    r = plot(edac, os.path.join(sweep, "n10-seed0"), os.path.join(sweep, "n10-seed1"), "--metric", "q_mean",
             "--group-by", "num_critics", "--out", out)
    lines, dots, labels = lines_and_dots(out)
    check(r.returncode == 0 and lines == 1 and dots == 4 and labels == ["num_critics=10"],
          f"grouped: {lines} lines, {labels}, {r.stderr}")

    # The published score of the runs' task (EDAC on halfcheetah-random: the paper's 28.4) as a
    # dashed line with its label; none for a metric that is not the normalised score.
    r = plot(edac, sweep, "--out", out)
    rules, reference_labels = references(out)
    check(r.returncode == 0 and rules == 1 and reference_labels == [("paper edac 28.4", reference_labels[0][1])],
          f"the paper's score as a reference line: {rules} lines, labels {reference_labels}")
    r = plot(edac, sweep, "--metric", "q_mean", "--out", out)
    check(r.returncode == 0 and references(out) == (0, []), f"no reference line for q_mean: {references(out)}")

    # Two references 0.5 apart: their labels are stacked, not drawn over each other.
    close = os.path.join(work, "close.json")
    with open(close, "w") as f:
        json.dump({"metric": "normalized_score", "group_by": None,
                   "groups": [{"name": "a", "runs": ["a"], "points": [{"update": 1000, "mean": 20, "std": 0, "n": 1},
                                                                   {"update": 2000, "mean": 35, "std": 0, "n": 1}]}],
                   "references": [{"label": "paper edac 28.4", "value": 28.4}, {"label": "CORL edac 28.9", "value": 28.9},
                                  {"label": "paper sac-n 10", "value": 10}]}, f)
    close_svg = os.path.join(work, "close.svg")
    r = subprocess.run(["node", PLOT_SCRIPT, close, close_svg], capture_output=True, text=True, timeout=60)
    check(r.returncode == 0, f"plot.mjs: {r.stderr}")
    rules, labels = references(close_svg)
    ys = dict(labels)
    font = 11  # the figure's font size, in pixels: a label's box is that tall
    check(rules == 3 and len(ys) == 3, f"three reference lines and labels: {rules}, {labels}")
    if len(ys) == 3:
        check(abs(ys["paper edac 28.4"] - ys["CORL edac 28.9"]) >= font,
              f"labels 0.5 apart overlap: their boxes' centres are {abs(ys['paper edac 28.4'] - ys['CORL edac 28.9']):.1f} px apart")
        check(ys["CORL edac 28.9"] < ys["paper edac 28.4"] < ys["paper sac-n 10"], f"labels keep their order: {ys}")
        check(abs(ys["paper sac-n 10"] - ys["paper edac 28.4"]) > 100, f"a label far from the others stays at its line: {ys}")
    # Three close together at the bottom of the figure: stacked upwards, all inside the frame.
    with open(close, "w") as f:
        json.dump({"metric": "normalized_score", "group_by": None,
                   "groups": [{"name": "a", "runs": ["a"], "points": [{"update": 1000, "mean": 20.5, "std": 0, "n": 1},
                                                                   {"update": 2000, "mean": 35, "std": 0, "n": 1}]}],
                   "references": [{"label": f"r{i}", "value": 20 + i / 10} for i in range(3)]}, f)
    r = subprocess.run(["node", PLOT_SCRIPT, close, close_svg], capture_output=True, text=True, timeout=60)
    rules, labels = references(close_svg)
    ys = sorted(y for _, y in labels)
    height = float(ET.parse(close_svg).getroot().get("height"))
    check(r.returncode == 0 and len(ys) == 3 and all(b - a >= font for a, b in zip(ys, ys[1:])) and ys[-1] <= height - 6,
          f"labels at the bottom: {labels} in a figure {height} px high")

    # A run logged at more points than are dotted (400 epochs): its line, and no dot per point.
    dense = os.path.join(work, "dense")
    shutil.copytree(os.path.join(sweep, "n10-seed0"), os.path.join(dense, "long"))
    with open(os.path.join(dense, "long", "metrics.jsonl"), "w") as f:
        f.writelines(fixture.metrics_line(e, float(e)) for e in range(1, 401))
    r = plot(edac, dense, "--out", out)
    lines, dots, _ = lines_and_dots(out)
    check(r.returncode == 0 and lines == 1 and dots == 0, f"a dense run: {lines} lines, {dots} dots (want 1, 0) {r.stderr}")

    png = os.path.join(work, "curves.png")
    r = plot(edac, runs, "--out", png)
    with open(png, "rb") as f:
        head = f.read(24)
    check(r.returncode == 0 and head[:8] == b"\x89PNG\r\n\x1a\n", f"PNG signature: {head[:8]!r} {r.stderr}")
    width, height = struct.unpack(">II", head[16:24])
    check(width >= 760 and height >= 420, f"PNG size {width}x{height}")
    check("leaving out" in r.stderr and "broken" in r.stderr, f"an unreadable run is named and left out: {r.stderr!r}")

    # Bad input: named, exit 1, the existing figure untouched.
    with open(out, "rb") as f:
        kept = f.read()
    empty = os.path.join(work, "empty")
    os.makedirs(empty)
    for args, expected in [([sweep, "--metric", "normalised_score", "--out", out], "did you mean 'normalized_score'"),
                           ([sweep, "--group-by", "critics", "--out", out], "num_critics"),
                           ([sweep, "--out", os.path.join(work, "curves.pdf")], ".svg or .png"),
                           ([empty, "--out", out], "no run under"),
                           ([os.path.join(work, "outside"), "--out", out], "no readable run")]:
        r = plot(edac, *args)
        check(r.returncode == 1 and expected in r.stderr, f"{args}: {r.returncode} {r.stderr!r}")
    with open(out, "rb") as f:
        check(f.read() == kept, "a refused plot leaves the existing figure as it was")
    if failures:
        sys.exit(f"{len(failures)} failures")
    print("edac plot: all checks passed")


main()
