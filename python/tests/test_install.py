"""cmake --install puts the package into Debian's site directory under the prefix, where python3
imports it without PYTHONPATH pointing into the build tree."""
import glob
import os
import subprocess
import sys

import pytest

BUILD_DIR = os.environ.get("EDAC_BUILD_DIR")


@pytest.mark.skipif(not BUILD_DIR, reason="run from CTest (EDAC_BUILD_DIR)")
def test_installed_package_imports(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run([os.environ.get("EDAC_CMAKE", "cmake"), "--install", BUILD_DIR, "--prefix", str(prefix)], check=True, stdout=subprocess.DEVNULL)
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    site = prefix / "lib" / version / "dist-packages"
    assert (site / "edac" / "__init__.py").is_file() and (site / "edac" / "compat" / "d4rl.py").is_file()
    assert glob.glob(str(site / "edac" / "_edac*.so"))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    code = ("import edac, edac.compat.gym as gym; e = gym.make('hopper-medium-v2'); e.seed(0); e.reset(); "
            "print(edac.__file__, len(e.step(e.action_space.sample())))")
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith(str(site)) and out.stdout.split()[-1] == "4"
