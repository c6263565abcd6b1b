"""Packaging: the wheel ships every subpackage and the bundled URDF, and an
installed wheel (not the checkout) loads the bundled robot."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import adaptive_rfpt
from adaptive_rfpt.robots import BUNDLED, bundled_urdf_path

REPO = Path(__file__).resolve().parents[1]


def _can_build_wheels() -> bool:
    """The build needs setuptools >= 77 (SPDX license expressions; no wheel package)."""
    if importlib.util.find_spec("setuptools") is None:
        return False
    import setuptools

    return int(setuptools.__version__.split(".")[0]) >= 77


def _pyproject() -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    return tomllib.loads((REPO / "pyproject.toml").read_text())


def test_packaging_metadata():
    data = _pyproject()
    project = data["project"]
    assert project["license"] == "BSD-3-Clause"  # an SPDX expression
    assert not any(r.split(">")[0].strip() == "wheel" for r in data["build-system"]["requires"])
    assert project["urls"]
    # the test extra is built from the others (but the empty compatibility alias
    # "fast": numba is a core dependency), so it never drifts from them
    extras = project["optional-dependencies"]
    assert extras["fast"] == [] and "numba>=0.60" in project["dependencies"]
    own = [r for r in extras["test"] if r.startswith("adaptive_rfpt[")]
    assert len(own) == 1 and set(own[0][len("adaptive_rfpt["):-1].split(",")) == \
        {name for name, deps in extras.items() if deps} - {"test"}
    assert project["scripts"]["adaptive-rfpt"] == "adaptive_rfpt.cli.entry:main"


def test_every_imported_distribution_is_declared():
    """The third-party modules the package imports at module level are its own
    dependencies (or an extra's, for the optional engines)."""
    import ast

    project = _pyproject()["project"]
    declared = " ".join(project["dependencies"]).lower()
    optional = " ".join(" ".join(v) for v in project["optional-dependencies"].values()).lower()
    distribution = {"pinocchio": "pin", "zmq": "pyzmq", "umsgpack": "u-msgpack-python",
                    "tomli_w": "tomli-w", "example_robot_data": "example-robot-data",
                    "distributed": "dask", "pyarrow": "pyarrow", "mujoco": "mujoco",
                    "numba": "numba", "coal": "pin"}  # coal is part of the pin wheel
    stdlib = set(sys.stdlib_module_names)
    for path in (REPO / "adaptive_rfpt").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and not node.level
                     else [])
            for name in names:
                top = name.split(".")[0]
                if top in stdlib or top in ("adaptive_rfpt", "tomli", "__future__"):
                    continue
                wanted = distribution.get(top, top)
                assert wanted in declared or wanted in optional, (path.name, top)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel built from a copy of the checkout's sources (so no build/ or
    egg-info leftovers in the checkout can leak into it)."""
    if not _can_build_wheels():
        pytest.skip("building a wheel needs setuptools>=70.1 or the wheel package")
    root = tmp_path_factory.mktemp("wheel")
    src = root / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        if (REPO / name).exists():
            shutil.copy2(REPO / name, src / name)
    for name in ("adaptive_rfpt", "robots"):
        shutil.copytree(REPO / name, src / name, ignore=ignore)
    dist = root / "dist"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-q",
            "-w",
            str(dist),
            str(src),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    wheels = list(dist.glob("adaptive_rfpt-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def test_bundled_urdf_exists_from_the_checkout():
    for name in BUNDLED:
        path = bundled_urdf_path(name)
        assert path.is_file(), path
        assert path.read_text().lstrip().startswith("<?xml")
    if Path(adaptive_rfpt.__file__).resolve().is_relative_to(REPO):
        # The editable install maps adaptive_rfpt._robot_files onto robots/.
        expected = REPO / "robots" / "cart_beam_hamper.urdf"
        assert bundled_urdf_path("cart_beam_hamper").resolve() == expected.resolve()


def test_wheel_contains_the_urdf_and_every_subpackage(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for filename, _ in BUNDLED.values():
        assert f"adaptive_rfpt/_robot_files/{filename}" in names
    # Every package of the checkout (a folder with __init__.py) is in the wheel.
    for init in (REPO / "adaptive_rfpt").rglob("__init__.py"):
        if "__pycache__" in init.parts:
            continue
        relative = init.relative_to(REPO).as_posix()
        assert relative in names, f"{relative} is missing from the wheel: list it in pyproject.toml"


def test_installed_wheel_loads_the_bundled_robot(wheel, tmp_path):
    site = tmp_path / "site"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--no-index",
            "-q",
            "--target",
            str(site),
            str(wheel),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code = (
        "import json, adaptive_rfpt\n"
        "from adaptive_rfpt.robots import bundled_urdf_path, load_robot\n"
        "robot = load_robot('cart_beam_hamper')\n"
        "print(json.dumps({'file': adaptive_rfpt.__file__, 'n': robot.n,\n"
        "                  'joints': robot.joint_names,\n"
        "                  'urdf': str(bundled_urdf_path('cart_beam_hamper'))}))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    run = subprocess.run(
        [sys.executable, "-c", code],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    result = json.loads(run.stdout.strip().splitlines()[-1])
    assert Path(result["file"]).resolve().is_relative_to(site.resolve()), result["file"]
    assert Path(result["urdf"]).resolve().is_relative_to(site.resolve()), result["urdf"]
    assert result["n"] == 3
    assert result["joints"] == ["cart", "beam", "hamper"]
