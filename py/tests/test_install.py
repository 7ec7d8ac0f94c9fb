"""The installed package: importable from anywhere, typed, and the
extension module inside the package."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import gmrnav
from gmrnav import _gmrnav


def test_import_from_outside_the_source_tree(tmp_path):
    # Nothing may point at the source tree: the installed package must work alone.
    src = pathlib.Path(__file__).resolve().parents[1] / "python"
    env = dict(os.environ)
    keep = [p for p in env.get("PYTHONPATH", "").split(os.pathsep)
            if p and not pathlib.Path(p).resolve().is_relative_to(src)]
    env["PYTHONPATH"] = os.pathsep.join(keep)
    out = subprocess.run(
        [sys.executable, "-c",
         "import gmrnav, numpy as np; "
         "m = gmrnav.GaussianMixture.from_params([1.0], [[0.0]], [[[1.0]]]); "
         "print(gmrnav.__file__); print(m.score_samples(np.zeros((1, 1)))[0])"],
        cwd=tmp_path, env=env, check=True, capture_output=True, text=True,
    )
    path, value = out.stdout.split()
    assert pathlib.Path(path).name == "__init__.py"
    assert not pathlib.Path(path).is_relative_to(tmp_path)
    assert abs(float(value) + 0.5 * __import__("math").log(2 * __import__("math").pi)) < 1e-12


def test_stubs_and_py_typed_ship_with_the_package():
    pkg = pathlib.Path(gmrnav.__file__).parent
    assert (pkg / "py.typed").is_file()
    assert (pkg / "_gmrnav.pyi").is_file()
    assert pathlib.Path(_gmrnav.__file__).parent == pkg


def test_public_api_names():
    for name in ["GaussianMixture", "select_n_components", "dtw", "GmrnavError"]:
        assert hasattr(gmrnav, name)
    for name in ["World", "read_run", "Observation", "LaserScan", "Odometry"]:
        assert hasattr(gmrnav.sim, name)
    for name in ["Demonstrator", "run_episode"]:
        assert hasattr(gmrnav.control, name)
    for name in ["trim", "filter", "unwrap", "resample"]:
        assert hasattr(gmrnav.preprocess, name)
