"""The stale-cache purge of `solver._jit`: Numba's cache checks only the cached function's own
source file, so after any solver/*.py changes the solver's cache files must go before a kernel
loads, whichever solver module is imported first. Run on a copy of the package."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import solver


def _import_in_copy(root: Path, module: str) -> None:
    env = dict(os.environ, PYTHONPATH=str(root))
    env.pop("NUMBA_CACHE_DIR", None)
    code = f"import {module}, sys; assert {module}.__file__.startswith({str(root)!r}), {module}.__file__"
    subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=root)


def _fake_caches(cache: Path) -> list[Path]:
    files = [cache / "contact._pp_contact-1.py311.nbi", cache / "contact._pp_contact-1.py311.1.nbc"]
    for f in files:
        f.write_bytes(b"stale")
    return files


def test_a_changed_solver_source_purges_the_caches_on_any_import(tmp_path):
    pkg = tmp_path / "solver"
    shutil.copytree(Path(solver.__file__).parent, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    cache = pkg / "__pycache__"
    _import_in_copy(tmp_path, "solver._jit")  # a fresh copy: the sources are stamped
    assert (cache / "solver-sources.sha256").is_file()
    files = _fake_caches(cache)
    _import_in_copy(tmp_path, "solver._jit")  # nothing changed: the caches stay
    assert all(f.exists() for f in files)
    with open(pkg / "ellipse_pair.py", "a") as fh:  # a callee's source changes ...
        fh.write("\n# edited\n")
    _import_in_copy(tmp_path, "solver._jit")  # ... and the cache of a caller in contact.py goes
    assert not any(f.exists() for f in files)
    files = _fake_caches(cache)
    _import_in_copy(tmp_path, "solver._jit")  # stamped anew: the next caches are kept
    assert all(f.exists() for f in files)
