"""What every fuzz kind shares: running edac on one input as a user would, and sorting the
outcome into accepted, clean error, crash or hang.

A clean error is exit 1 (or 2, the command line's usage error) with an "edac: error:" message
and no sanitizer report; anything else that is not exit 0 counts as a crash."""
import os
import shutil
import subprocess

CRASH_MARKERS = ("AddressSanitizer", "LeakSanitizer", "runtime error:", "terminate called",
                 "std::bad_alloc", "what():")


class Outcome:
    ACCEPTED, CLEAN, CRASH, HANG = "accepted", "clean error", "crash", "hang"


def classify(returncode, output):
    if returncode is None:
        return Outcome.HANG
    if any(m in output for m in CRASH_MARKERS) or returncode < 0:
        return Outcome.CRASH
    if returncode == 0:
        return Outcome.ACCEPTED
    if returncode in (1, 2) and "error" in output:
        return Outcome.CLEAN
    return Outcome.CRASH


def report_tail(outcome, output):
    """The end of a failed command's output for a report: a hang's whole stack dump, else the last lines."""
    return output[-12000:] if outcome == Outcome.HANG else output[-800:]


def thread_stacks(pid):
    """Every thread's stack of a running process, from gdb (empty without gdb): what a hang
    report needs, since a killed process prints nothing (its stdout is a pipe, fully buffered)."""
    if not shutil.which("gdb"):
        return "(no gdb: no stacks)"
    try:
        p = subprocess.run(["gdb", "-p", str(pid), "-batch", "-nx", "-ex", "thread apply all bt 30"],
                           capture_output=True, timeout=60)
    except subprocess.TimeoutExpired:
        return "(gdb timed out)"
    lines = p.stdout.decode("utf-8", "replace").splitlines()
    return "\n".join(line for line in lines if line.startswith(("#", "Thread")))


def run(command, timeout, stdin=None):
    """(outcome, returncode, output) of one edac command; the output as text, bad bytes replaced.
    A hang's output ends with the process's thread stacks, taken before it is killed."""
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")
    p = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    try:
        out, err = p.communicate(input=stdin, timeout=timeout)
    except subprocess.TimeoutExpired:
        stacks = thread_stacks(p.pid)
        p.kill()
        out, err = p.communicate()
        return Outcome.HANG, None, (out + err).decode("utf-8", "replace") + "\nthreads when stopped:\n" + stacks
    output = (out + err).decode("utf-8", "replace")
    return classify(p.returncode, output), p.returncode, output


def snapshot(folder):
    """Every file under `folder` (but the lock) and its bytes: to check that nothing changed."""
    out = {}
    for root, _, files in os.walk(folder):
        for name in files:
            if name == ".lock":
                continue
            path = os.path.join(root, name)
            with open(path, "rb") as f:
                out[os.path.relpath(path, folder)] = f.read()
    return out
