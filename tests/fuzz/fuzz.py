#!/usr/bin/python3
"""edac's fuzzer: structured mutations of every kind of input edac reads (datasets, configs,
checkpoints, actor files, `edac act` lines), each run through the edac command as a user would.
Every case must end in exit 0 or a clean error (never a signal, a sanitizer report or a
timeout); refused checkpoints must leave their run untouched and accepted ones must give the
original results. First replays the corpus (tests/fuzz/corpus/<kind>/: every crasher found so
far), then the seeded cases. A failing case is saved under WORK/crashers/<kind>/ to be added to
the corpus.

usage: fuzz.py EDAC WORK [--kinds hdf5,yaml,checkpoint,actor,act,sweep] [--cases N] [--seed S]
                         [--minutes M] [--timeout SECONDS]
The seed defaults to $EDAC_FUZZ_SEED, else the clock; it is printed first, and a run is
replayed exactly with --seed."""
import argparse
import os
import random
import shutil
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import harness  # noqa: E402
from kind_hdf5 import Hdf5Kind  # noqa: E402
from kind_safetensors import ActorKind, CheckpointKind  # noqa: E402
from kind_text import ActKind, YamlKind  # noqa: E402
from kind_sweep import SweepKind  # noqa: E402

KINDS = {k.name: k for k in (Hdf5Kind, YamlKind, CheckpointKind, ActorKind, ActKind, SweepKind)}


def replay_corpus(kind, work):
    """Outcomes of the corpus files of `kind`; (failures, count)."""
    folder = os.path.join(HERE, "corpus", kind.name)
    failures, count = [], 0
    for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
        case_dir = os.path.join(work, "corpus-" + name)
        os.makedirs(case_dir, exist_ok=True)
        path = os.path.join(case_dir, name)
        shutil.copy(os.path.join(folder, name), path)
        outcome, detail = kind.run_file(path)
        count += 1
        if outcome in (harness.Outcome.CRASH, harness.Outcome.HANG):
            failures.append("corpus %s: %s: %s" % (name, outcome, detail))
        shutil.rmtree(case_dir, ignore_errors=True)
    return failures, count


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("edac")
    parser.add_argument("work")
    parser.add_argument("--kinds", default=",".join(KINDS))
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--minutes", type=float, default=0, help="run until this much time is spent instead")
    parser.add_argument("--timeout", type=float, default=60)
    args = parser.parse_args()
    seed = args.seed if args.seed is not None else int(os.environ.get("EDAC_FUZZ_SEED", int(time.time()) % 1000000))
    print("fuzz seed %d (replay with --seed %d)" % (seed, seed), flush=True)
    names = args.kinds.split(",")
    for name in names:
        if name not in KINDS:
            sys.exit("unknown kind '%s' (known: %s)" % (name, ", ".join(KINDS)))
    os.makedirs(args.work, exist_ok=True)
    deadline = time.monotonic() + 60 * args.minutes if args.minutes else None
    rows, failures = [], []
    for name in names:
        work = os.path.join(args.work, name)
        shutil.rmtree(work, ignore_errors=True)
        os.makedirs(work)
        kind = KINDS[name](os.path.abspath(args.edac), os.path.dirname(os.path.dirname(HERE)), work, args.timeout)
        kind.prepare()
        kind_failures, corpus = replay_corpus(kind, work)
        failures += ["%s: %s" % (name, f) for f in kind_failures]
        rng = random.Random("%d-%s" % (seed, name))
        counts = {o: 0 for o in (harness.Outcome.ACCEPTED, harness.Outcome.CLEAN, harness.Outcome.CRASH, harness.Outcome.HANG)}
        start = time.monotonic()
        case = 0
        kind_deadline = start + (deadline - start) / (len(names) - names.index(name)) if deadline else None
        while (case < args.cases) if not deadline else (time.monotonic() < kind_deadline):
            case_dir = os.path.join(work, "case")
            shutil.rmtree(case_dir, ignore_errors=True)
            os.makedirs(case_dir)
            outcome, what, detail, inputs = kind.run_case(rng, case_dir)
            counts[outcome] += 1
            if outcome in (harness.Outcome.CRASH, harness.Outcome.HANG):
                saved = os.path.join(args.work, "crashers", name)
                os.makedirs(saved, exist_ok=True)
                for path in inputs:
                    shutil.copy(path, os.path.join(saved, "seed%d-case%d%s" % (seed, case, kind.suffix)))
                detail = detail[-12000:] if outcome == harness.Outcome.HANG else detail[-600:]
                failures.append("%s case %d (%s): %s: %s" % (name, case, what, outcome, detail))
                print("  %s case %d (%s): %s\n    %s" % (name, case, what, outcome, detail), flush=True)
            case += 1
        rows.append((name, case, counts, corpus, time.monotonic() - start))
        print("%s: %d cases in %.0f s" % (name, case, time.monotonic() - start), flush=True)
    print("\n| input kind | cases | clean errors | accepted | crashes | hangs | corpus replayed |")
    print("|---|---|---|---|---|---|---|")
    for name, cases, c, corpus, _ in rows:
        print("| %s | %d | %d | %d | %d | %d | %d |" % (name, cases, c["clean error"], c["accepted"], c["crash"], c["hang"],
                                                     corpus))
    print("\nseed %d: %d failures" % (seed, len(failures)))
    for f in failures:
        print("  " + f)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
