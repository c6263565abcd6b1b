"""Layer 0: the kernel decorator's cache directory follows the kernels' sources."""

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt import kernels
from adaptive_rfpt.kernels import kernel_cache_dir, kernel_sources_digest, record, specialise


def test_cache_directory_changes_with_any_kernel_source(tmp_path, monkeypatch):
    (tmp_path / "laws.py").write_text("@kernel\ndef law(x):\n    return x\n")
    (tmp_path / "other.py").write_text("def helper():\n    return 1\n")
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "more.py").write_text("@kernel\ndef more(x):\n    return x\n")
    first = kernel_sources_digest(tmp_path)
    (tmp_path / "other.py").write_text("def helper():\n    return 2\n")  # no kernel: same
    assert kernel_sources_digest(tmp_path) == first
    (sub / "more.py").write_text("@kernel\ndef more(x):\n    return 2 * x\n")
    assert kernel_sources_digest(tmp_path) != first
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    assert kernel_cache_dir(tmp_path).parent == tmp_path / "cache"
    assert kernel_cache_dir(tmp_path).name == f"kernels-{kernel_sources_digest(tmp_path)}"


def test_the_package_cache_digest_covers_its_kernel_modules():
    root = Path(kernels.__file__).parent
    with_kernels = {p.relative_to(root).as_posix() for p in root.rglob("*.py")
                    if b"@kernel" in p.read_bytes()}
    assert {"controllers/rfpt.py", "controllers/tuning.py", "simulation/closed_loop.py",
            "dynamics/column_maps.py", "trajectories.py", "disturbances.py"} <= with_kernels


@pytest.mark.skipif(not kernels.NUMBA_ENABLED, reason="needs numba: its on-disk cache")
def test_a_copy_of_the_package_uses_the_checkouts_compiled_kernels(tmp_path):
    """An installed copy (here: a copied tree) of the same sources finds the kernels
    this process compiled in the shared cache: a cache hit, no second compile."""
    import shutil
    import subprocess
    import sys

    from adaptive_rfpt.dynamics.symmetric_matrices import smallest_eigenvalue

    A, W = np.diag([3.0, 1.0, 2.0]), np.zeros((3, 3))
    assert smallest_eigenvalue(A, W) == pytest.approx(1.0)  # compiled or loaded here
    shutil.copytree(Path(kernels.__file__).parent, tmp_path / "adaptive_rfpt",
                    ignore=shutil.ignore_patterns("__pycache__"))
    code = ("import numpy as np, adaptive_rfpt\n"
            "from adaptive_rfpt.dynamics.symmetric_matrices import smallest_eigenvalue as f\n"
            "print(f(np.diag([3.0, 1.0, 2.0]), np.zeros((3, 3))))\n"
            "print(adaptive_rfpt.__file__)\n"
            "print(sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values()))\n")
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, text=True,
                         capture_output=True, timeout=600, check=True).stdout.split("\n")
    assert float(out[0]) == pytest.approx(1.0)
    assert out[1].startswith(str(tmp_path))  # the copy ran, not the checkout
    assert out[2] == "1 0", out  # loaded from the cache, not compiled


def test_specialise_calls_the_same_law():
    @kernels.kernel
    def add(rec, x):
        rec[0]["value"] += x[0]
        return rec[0]["value"]

    rec = record(np.dtype([("value", np.float64)]))
    fast = specialise(add, (rec, np.ones(1)))
    assert fast(rec, np.ones(1)) == 1.0 and add(rec, np.full(1, 2.0)) == 3.0


@pytest.mark.skipif(not kernels.NUMBA_ENABLED or os.name != "posix",
                    reason="needs numba and POSIX signals")
def test_a_signal_during_compilation_arrives_when_it_ends():
    """Ctrl-C inside numba's compiler (its C callbacks swallow the interrupt and
    leave the compiler broken) is held back until the compilation ends."""
    finished = []

    class Compiling:
        def typeof_pyval(self, value):
            return type(value)

        def compile(self, signature):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # an unblocked SIGINT would interrupt here
            finished.append(signature)
            return "compiled"

    # Python's own Ctrl-C handler for the test: a process started in the background
    # inherits SIGINT ignored, and a held signal goes to the handler that was in place
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            kernels.specialise(Compiling(), (1.0,))
    finally:
        signal.signal(signal.SIGINT, previous)
    assert finished == [(float,)]
