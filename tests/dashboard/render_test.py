"""edac render as a user runs it: the video decodes (ffprobe) with one frame per env step of the
episode `edac eval` plays with the same seed, its frames change, a GIF works too, and bad input
is refused by name with an existing video left as it was, and so is a render stopped by Ctrl-C
(which leaves no half-written file either).

    render_test.py EDAC REPO WORK
"""
import json
import os
import signal
import subprocess
import sys
import time

failures = []


def check(condition, what):
    if not condition:
        failures.append(what)
        print("FAIL:", what, flush=True)


def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True, timeout=300)


def probe(path):
    r = run("ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
            "stream=codec_name,width,height,nb_read_frames", "-of", "json", path)
    check(r.returncode == 0, f"ffprobe {path}: {r.stderr}")
    return json.loads(r.stdout)["streams"][0] if r.returncode == 0 else {}


def frames(path, count, size):
    raw = subprocess.run(["ffmpeg", "-v", "error", "-i", path, "-frames:v", str(count), "-f", "rawvideo", "-pix_fmt",
                          "rgb24", "-"], capture_output=True, timeout=60).stdout
    return [raw[i * size:(i + 1) * size] for i in range(len(raw) // size)]


def main():
    edac, repo, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    policy = os.path.join(repo, "policies", "hopper", "medium.safetensors")
    # The episode edac eval plays with seed 6: its length is the video's frame count.
    ev = json.loads(run(edac, "eval", policy, "--episodes", "1", "--seed", "6", "--json").stdout)
    steps = int(ev["mean_length"])
    video = os.path.join(work, "hopper.mp4")
    r = run(edac, "render", policy, "--out", video, "--width", "160", "--height", "120", "--seed", "6")
    check(r.returncode == 0 and f"{steps} frames at 125 fps" in r.stdout, f"render: {r.returncode} {r.stdout} {r.stderr}")
    s = probe(video)
    check(s.get("codec_name") == "h264" and s.get("width") == 160 and s.get("height") == 120, f"stream {s}")
    check(int(s.get("nb_read_frames", 0)) == steps, f"{s.get('nb_read_frames')} frames, the episode has {steps} steps")
    shots = frames(video, 40, 160 * 120 * 3)
    check(len(shots) == 40 and all(a != b for a, b in zip(shots, shots[1:])), "consecutive frames differ")
    check(len(set(shots[0])) > 8, "a frame is a picture, not one colour")

    gif = os.path.join(work, "hopper.gif")
    r = run(edac, "render", policy, "--out", gif, "--width", "64", "--height", "48", "--seed", "6")
    s = probe(gif)
    expected = -(-steps * 50 // 125)  # 125 fps dropped to GIF's 50
    check(r.returncode == 0 and s.get("codec_name") == "gif" and abs(int(s.get("nb_read_frames", 0)) - expected) <= 1,
          f"gif: {s} (want about {expected} frames) {r.stderr}")

    with open(video, "rb") as f:
        kept = f.read()
    for args, expected_text in [(["--out", os.path.join(work, "x.avi")], ".mp4 or .gif"),
                                (["--out", video, "--env", "walker2d"], "walker2d has 17 -> 6"),
                                (["--out", video, "--width", "97"], "must be even"),
                                (["--out", video, "--best"], "--best needs a run directory")]:
        r = run(edac, "render", policy, *args)
        check(r.returncode == 1 and expected_text in r.stderr, f"{args}: {r.returncode} {r.stderr!r}")
    with open(video, "rb") as f:
        check(f.read() == kept, "a refused render leaves the existing video as it was")
    check(not [n for n in os.listdir(work) if ".tmp-" in n], f"no temporary files left: {os.listdir(work)}")

    # Ctrl-C while ffmpeg writes: the process ends of the signal, the old video is as it was, and
    # the half-written one is gone (50 episodes: it is still rendering when the signal comes).
    p = subprocess.Popen([edac, "render", policy, "--out", video, "--episodes", "50", "--seed", "6"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while time.time() < deadline and p.poll() is None and not [n for n in os.listdir(work) if ".tmp-" in n]:
        time.sleep(0.01)
    started = [n for n in os.listdir(work) if ".tmp-" in n]
    check(bool(started) and p.poll() is None, f"the 50-episode render is writing its temporary file: {os.listdir(work)}")
    p.send_signal(signal.SIGINT)
    p.wait(timeout=60)
    check(p.returncode == -signal.SIGINT, f"Ctrl-C ends edac render of the signal: {p.returncode} {p.stderr.read()!r}")
    with open(video, "rb") as f:
        check(f.read() == kept, "a render stopped by Ctrl-C leaves the existing video as it was")
    time.sleep(0.5)  # ffmpeg, also stopped by the terminal's Ctrl-C, is gone too
    check(not [n for n in os.listdir(work) if ".tmp-" in n], f"Ctrl-C leaves no temporary file: {os.listdir(work)}")
    if failures:
        sys.exit(f"{len(failures)} failures")
    print(f"edac render: all checks passed ({steps} frames)")


main()
