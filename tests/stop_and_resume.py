"""Shared by the resume tests: run a job, stop it at random moments with SIGKILL, SIGINT and SIGTERM in
turn, resume it each time, and let it finish."""
import signal
import subprocess
import sys

SIGNALS = [signal.SIGKILL, signal.SIGINT, signal.SIGTERM]


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def stop_and_resume(start, resume, can_resume, rng, max_delay, check_stopped, stops=8):
    """Runs `start` (a command that creates or overwrites the run), then `resume` whenever
    `can_resume()` says the stopped run left something to resume from, else `start` again. The first
    `stops` runs still going after a random delay in [0.05, max_delay] s get the next signal of
    SIGNALS. After a SIGINT or SIGTERM the process must exit 128 + signal (or die of the signal, when it
    came before the handlers were installed); `check_stopped(sig, stdout)` checks what it left.
    Returns the number of signals sent."""
    kills = 0
    first = True
    while True:
        command = resume if not first and can_resume() else start
        first = False
        proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if kills < stops:
            delay = rng.uniform(0.05, max_delay)
            try:
                proc.wait(timeout=delay)
            except subprocess.TimeoutExpired:
                sig = SIGNALS[kills % len(SIGNALS)]
                proc.send_signal(sig)
                kills += 1
                out, err = proc.communicate(timeout=120)
                print(f"  sent {sig.name} after {delay:.2f} s: exit {proc.returncode}")
                if proc.returncode == 0:
                    return kills  # the signal came after the last step: the run finished normally
                if sig != signal.SIGKILL:
                    if proc.returncode not in (128 + sig, -sig):
                        fail(f"{sig.name} gave exit code {proc.returncode}: {err}")
                    if proc.returncode == 128 + sig:
                        check_stopped(sig, out)
                continue
        _, err = proc.communicate(timeout=600)
        if proc.returncode != 0:
            fail(f"{' '.join(command)} exited {proc.returncode}: {err}")
        return kills
