"""The rollout viewer's video as the page asks for it: GET /api/rollout/video on the running
dashboard renders the fixture's trained checkpoint's episode, which decodes (ffprobe) as H.264 at
480 x 320 with one frame per step of the same episode /api/rollout plays for that seed; a bad
run, seed or checkpoint (missing, outside the run, not a policy) is a clean 4xx naming the
problem; a range of it is a 206 with those bytes; no temporary file is left and the runs folder
is unchanged.

    video_test.py EDAC WORK
"""
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
import fixture  # noqa: E402
from fixture import check, get, get_json, start  # noqa: E402


def probe(path):
    r = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                        "stream=codec_name,width,height,nb_read_frames", "-of", "json", path],
                       capture_output=True, text=True, timeout=120)
    check(r.returncode == 0, f"ffprobe {path}: {r.stderr}")
    return json.loads(r.stdout)["streams"][0] if r.returncode == 0 else {}


def main():
    edac, work = sys.argv[1], sys.argv[2]
    runs = fixture.make(edac, work)
    # A checkpoint file that is not a policy, as a copy cut short would leave one.
    with open(os.path.join(runs, "trained", "checkpoints", "cut.safetensors"), "wb") as f:
        f.write(b"\x10\x00\x00\x00\x00\x00\x00\x00{\"a\":")
    scratch = os.path.join(work, "tmp")  # the server's temporary folder, to see that it is emptied
    os.makedirs(scratch)
    before = fixture.snapshot(runs)
    os.environ["TMPDIR"] = scratch
    server, port = start(edac, runs)
    try:
        status, episode = get_json(port, "/api/rollout?run=trained&seed=4")
        check(status == 200 and episode["length"] > 0, f"the rollout to compare with: {status}")
        status, body = get(port, "/api/rollout/video?run=trained&seed=4", timeout=300)
        check(status == 200 and body[4:8] == b"ftyp", f"the video: {status} {body[:80]!r}")
        video = os.path.join(work, "rollout.mp4")
        with open(video, "wb") as f:
            f.write(body)
        s = probe(video)
        check(s.get("codec_name") == "h264" and (s.get("width"), s.get("height")) == (480, 320),
              f"H.264 at 480 x 320: {s}")
        check(int(s.get("nb_read_frames", -1)) == episode["length"],
              f"a frame per step of the episode: {s.get('nb_read_frames')} frames, {episode['length']} steps")
        print(f"rollout video: {len(body)} bytes, {s.get('nb_read_frames')} frames for {episode['length']} steps")
        # A browser seeking in the video asks for a range: a 206 with those bytes of the same video,
        # from the one kept (not rendered again).
        started = time.time()
        status, headers, part = fixture.request(port, "GET", "/api/rollout/video?run=trained&seed=4",
                                                headers={"Range": "bytes=100-1099"}, timeout=300)
        check(status == 206 and part == body[100:1100] and headers.get("Content-Range") == f"bytes 100-1099/{len(body)}",
              f"a range of the video: {status} {headers.get('Content-Range')} {len(part)} bytes")
        print(f"the same video again, a range of it: {time.time() - started:.2f} s")

        for query, code, expected in [("run=trained&checkpoint=nope.safetensors", 404, "no checkpoint 'nope.safetensors'"),
                                      ("run=trained&checkpoint=../config.yaml", 404, "no checkpoint"),
                                      ("run=trained&checkpoint=cut.safetensors", 400, "cut.safetensors"),
                                      ("run=trained&seed=x", 400, "seed 'x'"),
                                      ("run=nope", 400, "unknown run 'nope'"),
                                      ("run=sweep/n10-seed0", 404, "no checkpoint yet"),
                                      ("run=broken", 400, "unreadable")]:
            status, body = get(port, "/api/rollout/video?" + query, timeout=60)
            try:
                error = json.loads(body).get("error", "")
            except ValueError:
                error = ""
            check(status == code and expected in error, f"/api/rollout/video?{query}: {status} {body[:200]!r}")
        check(os.listdir(scratch) == [], f"temporary files left: {os.listdir(scratch)}")
    finally:
        server.terminate()
        server.wait(timeout=10)
    check(fixture.snapshot(runs) == before, "the runs folder is as it was: the video was not written into the run")
    fixture.exit_with_failures()
    print("dashboard rollout video: all checks passed")


main()
