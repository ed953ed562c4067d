"""edac.train: `edac train` in-process."""
import os

import numpy as np

from . import _edac


def _value_text(key, value):
    """A config value as the command line writes it: NumPy's scalars (np.arange's values) as
    Python's, paths (pathlib.Path) as their text."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, str):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if value is None:
        return "null"
    raise TypeError(f"config key '{key}': {type(value).__name__} is not a config value (numbers, bools, text, paths)")


def train(config=None, *, preset=None, resume=None, overwrite=False, callback=None, print_config=False, **overrides):
    """Runs `edac train` in this process and returns what `edac train --json` prints.

    config: a dict of config keys (CORL's names, as a YAML config holds them) or the path of a
    YAML config; preset: a built-in preset ("edac/hopper-medium"); **overrides: keys applied
    last, as `--key value` on the command line. Sources apply in the CLI's order: defaults,
    preset, YAML file, then the dict's keys and the overrides. resume: a run directory to
    continue (with only the overrides a resume allows). callback(metrics) runs after every
    epoch with that epoch's row of metrics.jsonl as a dict; returning False stops the run
    (checkpointed, status "interrupted"). Ctrl-C (KeyboardInterrupt) checkpoints and stops the
    run as SIGINT does, then raises; `edac.train(resume=run_dir)` continues it exactly."""
    config_file = ""
    pairs = []
    if isinstance(config, dict):
        pairs += [(str(k), _value_text(k, v)) for k, v in config.items()]
    elif isinstance(config, (str, os.PathLike)):
        config_file = os.fspath(config)
    elif config is not None:
        raise TypeError(f"config must be a dict, a path or None, not {type(config).__name__}")
    pairs += [(k, _value_text(k, v)) for k, v in overrides.items()]
    result = _edac._train(preset or "", config_file, pairs, os.fspath(resume) if resume else "", overwrite,
                          print_config, callback)
    return result["config"] if print_config else result
