#!/usr/bin/python3
"""env.step from Python against the C++ step, and make_vec's scaling (a benchmark, not a test).

    PYTHONPATH=build/python bench/python_env.py [--edac build/edac] [--env hopper] [--steps 20000]

Prints the CPU time per step of Environment::step in C++ (the same steps in one call) and of
edac.Env.step from Python, their difference (the overhead of a step from Python), `edac bench
env`'s wall-clock rate for reference, then make_vec with 1, 2 and 4 envs (steps/s of wall time
in total, the median of --vec-repeats runs, and the speed-up over one env). The make_vec runs
interleave (1, 2, 4, 1, 2, 4, ...) so that a change in the machine's other load falls on every
size alike; the load average is printed beside them, as make_vec's scaling needs idle cores.
Beside make_vec from Python: the same rounds stepped in C++ (what the Python part costs) and
`edac bench env --envs n`, n envs on their own threads with no per-step wait (what the cores
give; the difference from the C++ rounds is the thread pool's per-step hand-off)."""
import argparse
import json
import os
import statistics
import subprocess
import time

import numpy as np

import edac


def step_times(name, steps, seed=0):
    """CPU seconds per step of the same steps stepped from Python and in C++ (one call), on this
    thread: time.thread_time leaves out the time other processes take the core."""
    env = edac.make(name)
    actions = np.random.default_rng(seed).uniform(-1, 1, (steps,) + env.action_space.shape)
    env.reset(seed=seed)
    start = time.thread_time()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    python = (time.thread_time() - start) / steps
    env.reset(seed=seed)
    start = time.thread_time()
    env._bench_steps(actions)
    cpp = (time.thread_time() - start) / steps
    return python, cpp


def vector_steps_per_s(name, num_envs, steps, seed=0, in_cpp=False):
    """make_vec's steps/s of wall time in total: stepped from Python, or (in_cpp) the same rounds
    stepped in C++ alone, one pool run per round as from Python."""
    vec = edac.make_vec(name, num_envs)
    rounds = max(1, steps // num_envs)
    actions = np.random.default_rng(seed).uniform(-1, 1, (rounds, num_envs) + vec.single_action_space.shape)
    vec.reset(seed=seed)
    start = time.perf_counter()
    if in_cpp:
        vec._bench_steps(actions)
    else:
        for a in actions:
            vec.step(a)
    return rounds * num_envs / (time.perf_counter() - start)


def independent_steps_per_s(edac_binary, name, num_envs, steps):
    """`edac bench env --envs n`: n envs each stepping on its own thread with no step in step,
    the most the cores give to n envs."""
    return json.loads(subprocess.run([edac_binary, "bench", "env", name, "--steps", str(steps), "--envs", str(num_envs),
                                      "--json"], check=True, capture_output=True, text=True).stdout)["parallel_steps_per_s"]


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edac", default=os.path.join(here, "..", "build", "edac"))
    parser.add_argument("--env", default="hopper")
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5, help="best of this many measurements")
    parser.add_argument("--vec", default="1,2,4", help="make_vec sizes")
    parser.add_argument("--vec-repeats", type=int, default=3, help="make_vec: the median of this many runs")
    args = parser.parse_args()

    cpp_command = json.loads(subprocess.run([args.edac, "bench", "env", args.env, "--steps", str(args.steps), "--envs",
                                             "1", "--json"], check=True, capture_output=True, text=True).stdout)
    times = [step_times(args.env, args.steps, seed) for seed in range(args.repeats)]
    py, cpp = min(t[0] for t in times), min(t[1] for t in times)
    print(f"{args.env}, {args.steps} steps, best of {args.repeats} (CPU time of this thread)")
    print(f"  C++ Environment::step   {1 / cpp:10.0f} steps/s  ({1e6 * cpp:6.2f} µs/step)"
          f"  [edac bench env, wall time: {cpp_command['env_steps_per_s']:.0f} steps/s]")
    print(f"  Python edac.Env.step    {1 / py:10.0f} steps/s  ({1e6 * py:6.2f} µs/step)")
    print(f"  overhead from Python    {1e6 * (py - cpp):6.2f} µs/step")
    sizes = [int(x) for x in args.vec.split(",")]
    load_before = os.getloadavg()[0]
    kinds = {"python": "from Python", "cpp": "C++ rounds", "independent": "independent"}
    rates = {(kind, n): [] for kind in kinds for n in sizes}
    for _ in range(args.vec_repeats):
        for n in sizes:
            rates["python", n].append(vector_steps_per_s(args.env, n, args.steps))
            rates["cpp", n].append(vector_steps_per_s(args.env, n, args.steps, in_cpp=True))
            rates["independent", n].append(independent_steps_per_s(args.edac, args.env, n, args.steps // n))
    print(f"  make_vec, steps/s of wall time in total, median of {args.vec_repeats} (load average "
          f"{load_before:.1f} before, {os.getloadavg()[0]:.1f} after, {os.cpu_count()} cores):")
    print("    from Python: vec.step; C++ rounds: the same rounds in one call (one pool run each);")
    print("    independent: edac bench env --envs n, each env on its own thread, no per-step wait")
    for kind, label in kinds.items():
        base = statistics.median(rates[kind, sizes[0]])
        cells = "  ".join(f"{n}: {statistics.median(rates[kind, n]):6.0f} ({statistics.median(rates[kind, n]) / base:4.2f}x)"
                          for n in sizes)
        print(f"  {label:12s} {cells}")


if __name__ == "__main__":
    main()
