"""edac plot as a user runs it: a valid SVG with one line per run (or per group, with its mean
± std), a valid PNG, and bad input refused by name with any existing figure left as it was.

    plot_test.py EDAC WORK
"""
import os
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(__file__))
import fixture  # noqa: E402

SVG = "{http://www.w3.org/2000/svg}"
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

    r = plot(edac, os.path.join(sweep, "n10-seed0"), os.path.join(sweep, "n10-seed1"), "--metric", "q_mean",
             "--group-by", "num_critics", "--out", out)
    lines, dots, labels = lines_and_dots(out)
    check(r.returncode == 0 and lines == 1 and dots == 4 and labels == ["num_critics=10"],
          f"grouped: {lines} lines, {labels}, {r.stderr}")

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
