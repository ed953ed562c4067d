"""Text inputs: YAML configs read by `edac train --config FILE --print-config`, and the lines
`edac act` answers (one answer per line, always; the process never exits on input)."""
import glob
import json
import math
import os
import subprocess

import harness
import mutate

CORL_CONFIG = """actor_learning_rate: 0.0003
batch_size: 256
checkpoints_path: null
device: cuda
env_name: hopper-medium-v2
eta: 1.0
eval_every: 5
name: EDAC
num_critics: 10
num_epochs: 3000
project: CORL
"""

YAML_SNIPPETS = ["a: &x 1\nb: *x\n", "x: " + "[" * 3000 + "]" * 3000 + "\n", "x: " + "{a: " * 800 + "1" + "}" * 800 + "\n",
                 "\ttabbed: 1\n", "\ufeffeta: 1\n", "eta: 1\r\nnum_critics: 5\r\n", "? [complex, key]\n: value\n",
                 "%YAML 1.2\n---\neta: 1\n...\n", "eta: !!binary aGVsbG8=\n", "eta: !custom 1\n", "---\n---\n",
                 "lol: &a [x, x, x, x, x, x, x, x, x]\nlol2: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
                 "lol3: [*b, *b, *b, *b, *b, *b, *b, *b, *b]\n", "run_dir: \"r\\xff\"\n", "dataset: \"a\\nb\"\n",
                 "eta: 1\n" * 3, "- list\n- items\n", "'unterminated: 1\n", "key: \"\\u0000\"\n", "eta: 1 # comment\n"]


class YamlKind:
    name = "yaml"
    suffix = ".yaml"
    file_name = "config.yaml"  # what a case's file is called in its directory

    def __init__(self, edac, repo, work, timeout):
        self.edac, self.repo, self.work, self.timeout = edac, repo, work, timeout
        self.seeds = []

    def prepare(self):
        for path in sorted(glob.glob(os.path.join(self.repo, "configs", "*", "*.yaml")))[::6]:
            with open(path, "rb") as f:
                self.seeds.append(f.read())
        self.seeds.append(CORL_CONFIG.encode())

    def mutate(self, rng, text):
        lines = text.split(b"\n")
        choice = rng.randrange(8)
        i = rng.randrange(len(lines))
        if choice == 0 and b":" in lines[i]:
            key = lines[i].split(b":", 1)[0]
            value = mutate.interesting_text(rng).encode("utf-8", "surrogatepass")
            if rng.random() < 0.5:
                value = b'"' + value.replace(b"\\", b"\\\\").replace(b'"', b'\\"') + b'"'
            lines[i] = key + b": " + value.replace(b"\n", b" ")
            return b"\n".join(lines), "value of " + key.decode("utf-8", "replace")
        if choice == 1 and b":" in lines[i]:
            rest = lines[i].split(b":", 1)[1]
            lines[i] = mutate.interesting_text(rng).encode("utf-8", "surrogatepass").replace(b"\n", b" ") + b":" + rest
            return b"\n".join(lines), "a key"
        if choice == 2:
            del lines[i]
            return b"\n".join(lines), "a line deleted"
        if choice == 3:
            lines.insert(i, lines[rng.randrange(len(lines))])
            return b"\n".join(lines), "a line duplicated"
        if choice == 4:
            lines.insert(i, rng.choice(YAML_SNIPPETS).encode("utf-8", "surrogatepass"))
            return b"\n".join(lines), "a snippet inserted"
        if choice == 5:
            return rng.choice(YAML_SNIPPETS).encode("utf-8", "surrogatepass"), "a snippet alone"
        if choice == 6:
            lines[i] = b" " * rng.randint(1, 6) + lines[i]
            return b"\n".join(lines), "an indented line"
        return mutate.mutate_bytes(rng, text), "bytes"

    def run_file(self, path):
        outcome, rc, output = harness.run([self.edac, "train", "--config", path, "--print-config"], self.timeout)
        return outcome, output.strip().splitlines()[-1] if output.strip() and outcome != "accepted" else ""

    def run_case(self, rng, case_dir):
        text, what = self.mutate(rng, rng.choice(self.seeds))
        if rng.random() < 0.3:
            text, more = self.mutate(rng, text)
            what += ", " + more
        path = os.path.join(case_dir, self.file_name)
        with open(path, "wb") as f:
            f.write(text)
        outcome, detail = self.run_file(path)
        return outcome, what, detail, [path]


def act_line(rng, obs_dim):
    """One input line for `edac act` (bytes, no newline)."""
    obs = [rng.uniform(-2, 2) for _ in range(obs_dim)]
    choice = rng.randrange(10)
    if choice == 0:
        return json.dumps(obs).encode()
    if choice == 1:
        return json.dumps({"observation": obs}).encode()
    if choice == 2:  # a number token replaced by raw text
        tokens = [repr(x) for x in obs]
        tokens[rng.randrange(len(tokens))] = mutate.interesting_text(rng)
        return ("[" + ", ".join(tokens) + "]").encode("utf-8", "surrogatepass").replace(b"\n", b" ")
    if choice == 3:
        return bytes(rng.randrange(256) for _ in range(rng.randint(0, 64))).replace(b"\n", b" ")
    if choice == 4:
        return rng.choice([b"", b" ", b"   \t ", b"\r", b"[]", b"{}", b"null", b"[[1]]", b'{"observation": 5}', b"\x00",
                           b"[" * 5000, b"\xff\xfe", b'"\xff"', b"1e999999", b"[" + b"1," * 200000 + b"1]"])
    if choice == 5:
        return (json.dumps(obs) + "\r").encode()
    if choice == 6:  # the wrong number of values
        return json.dumps(obs[: rng.randrange(obs_dim)] + obs * rng.randint(0, 2)).encode()
    if choice == 7:
        return mutate.mutate_bytes(rng, json.dumps(obs).encode()).replace(b"\n", b" ")
    if choice == 8:
        return json.dumps({"observation": obs, "extra": mutate.interesting_text(rng)}).encode("utf-8", "surrogatepass")
    return json.dumps([rng.choice([1e300, 3.5e38, -3.5e38, 1e-320, 0.0]) for _ in range(obs_dim)]).encode()


def check_answers(output, lines, act_dim):
    """Empty, or what is wrong with `edac act`'s answers to `lines`."""
    answers = output.split(b"\n")
    if answers and answers[-1] == b"":
        answers.pop()
    if len(answers) != lines:
        return "%d answers to %d lines" % (len(answers), lines)
    for n, a in enumerate(answers, 1):
        try:
            value = json.loads(a)
        except ValueError:
            return "answer %d is not JSON: %r" % (n, a[:100])
        if isinstance(value, dict):
            if not isinstance(value.get("error"), str) or "line %d" % n not in value["error"]:
                return "answer %d: an error object without 'line %d': %r" % (n, n, a[:100])
        elif not (isinstance(value, list) and len(value) == act_dim and
                  all(isinstance(x, float) and math.isfinite(x) for x in value)):
            return "answer %d is neither an action nor an error: %r" % (n, a[:100])
    return ""


class ActKind:
    name = "act"
    suffix = ".jsonl"
    lines_per_case = 25

    def __init__(self, edac, repo, work, timeout):
        self.edac, self.repo, self.work, self.timeout = edac, repo, work, timeout
        self.policy = os.path.join(repo, "policies", "hopper", "medium.safetensors")

    def prepare(self):
        pass

    def run_file(self, path):
        with open(path, "rb") as f:
            data = f.read()
        lines = data.count(b"\n") + (0 if data.endswith(b"\n") or not data else 1)
        try:
            p = subprocess.run([self.edac, "act", self.policy], input=data, capture_output=True, timeout=self.timeout)
        except subprocess.TimeoutExpired:
            return harness.Outcome.HANG, "no end after %d lines" % lines
        stderr = p.stderr.decode("utf-8", "replace")
        outcome = harness.classify(p.returncode, stderr)
        if outcome != harness.Outcome.ACCEPTED:
            return harness.Outcome.CRASH, "exit %d: %s" % (p.returncode, stderr[-500:])
        problem = check_answers(p.stdout, lines, 3)
        if problem:
            return harness.Outcome.CRASH, problem
        return harness.Outcome.ACCEPTED, ""

    def run_case(self, rng, case_dir):
        lines = [act_line(rng, 11) for _ in range(self.lines_per_case)]
        path = os.path.join(case_dir, "lines.jsonl")
        with open(path, "wb") as f:
            f.write(b"\n".join(lines) + b"\n")
        outcome, detail = self.run_file(path)
        return outcome, "%d lines" % len(lines), detail, [path]

