"""Shared fixtures of the Python tests: the edac command, the C++ trajectory helper, the
source tree, and datasets made once per session (CTest sets the paths; see python/CMakeLists.txt)."""
import os
import subprocess
import sys

import pytest

import edac  # noqa: F401  (fail early, with the import error, if the module is not built)

SOURCE_DIR = os.environ.get("EDAC_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
EDAC = os.environ.get("EDAC_BINARY", os.path.join(SOURCE_DIR, "build", "edac"))
ENV_TRAJECTORY = os.environ.get("EDAC_ENV_TRAJECTORY", os.path.join(SOURCE_DIR, "build", "python", "env_trajectory"))


def run_edac(*args, **kwargs):
    """The edac command; its stdout as text (a failure shows its stderr)."""
    r = subprocess.run([EDAC, *map(str, args)], capture_output=True, text=True, **kwargs)
    if r.returncode != 0:
        raise AssertionError(f"edac {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stderr}")
    return r.stdout


def make_test_file(script, *args):
    subprocess.run([sys.executable, os.path.join(SOURCE_DIR, "tests", script), *map(str, args)], check=True)


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("edac_python")


@pytest.fixture(scope="session")
def d4rl_file(work):
    """tests/make_d4rl_file.py's file: 25 hopper-shaped rows written by h5py as D4RL does (bools,
    float32, gzip), a terminal at row 9, a timeout at row 19, a partial episode after."""
    path = work / "h5py_d4rl.hdf5"
    make_test_file("make_d4rl_file.py", path)
    return path


@pytest.fixture(scope="session")
def hostile_dir(work):
    """tests/make_hostile_d4rl_files.py's files (cycle.hdf5, huge.hdf5, float64.hdf5)."""
    path = work / "hostile"
    make_test_file("make_hostile_d4rl_files.py", path)
    return path


@pytest.fixture(scope="session")
def minari_dir(work):
    path = work / "minari"
    make_test_file("make_minari_dataset.py", path)
    return path


@pytest.fixture(scope="session")
def medium_dataset(work):
    """A halfcheetah-medium dataset of 5 episodes from the shipped medium policy (normalised score about 35)."""
    path = work / "halfcheetah_medium-v2.hdf5"
    run_edac("collect", "dataset", "halfcheetah", "medium", "--size", 5000, "--seed", 3, "--out", path, "--envs", 2)
    return path
