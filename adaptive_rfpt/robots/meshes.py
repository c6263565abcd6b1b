"""Mesh files of a URDF's visuals: where they are, and stand-ins for those that are not.

A ``<mesh filename>`` is found (:func:`resolve_mesh`) as

- ``package://PKG/REST``: ``DIR/PKG/REST`` or, when ``DIR`` is itself named
  ``PKG``, ``DIR/REST``, for each search folder ``DIR`` in order: the
  ``package_path`` given to the loader (``--package-path``, the scenario key
  ``robot.package_path``), then the folders of ``ROS_PACKAGE_PATH``, then the
  URDF's folder and its parents (a package laid out as ``PKG/urdf/robot.urdf``
  with ``PKG/meshes/...`` needs no search path);
- ``file://PATH`` or an absolute path: that file;
- a relative path: relative to the URDF's folder, then to each search folder.

:func:`with_resolved_meshes` rewrites a URDF so that every visual mesh names
its file by absolute path, and replaces each visual whose mesh is not found by
a stand-in: the box of uniform density with the link's mass and principal
moments of inertia, at its centre of mass and along its principal axes (a
small sphere at the visual's origin for a link without inertia), in a
translucent orange. The dynamics never depend on the visuals.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Colour (RGBA) of a stand-in shape.
STAND_IN_RGBA = "1.0 0.55 0.1 0.6"
#: Smallest side of a stand-in box [m]; radius of the sphere of a link without inertia.
STAND_IN_MIN_SIZE = 0.01
STAND_IN_SPHERE_RADIUS = 0.02


class MissingMeshWarning(UserWarning):
    """A URDF names mesh files that were not found; stand-in shapes replace them."""


@dataclass(frozen=True)
class MissingMesh:
    """A visual mesh that was not found: its link and the URDF's file name."""

    link: str
    filename: str


def search_folders(package_path: Sequence[str | os.PathLike] = ()) -> list[Path]:
    """The folders ``package://`` URIs are searched in: ``package_path``, then
    ``ROS_PACKAGE_PATH``'s folders."""
    folders = [Path(p).expanduser() for p in package_path]
    ros = os.environ.get("ROS_PACKAGE_PATH", "")
    folders += [Path(p) for p in ros.split(os.pathsep) if p]
    return folders


def resolve_mesh(filename: str, urdf_dir: str | os.PathLike | None,
                 package_path: Sequence[str | os.PathLike] = ()) -> Path | None:
    """The file a URDF's mesh ``filename`` names, or None if it is not found."""
    folders = search_folders(package_path)
    here = Path(urdf_dir) if urdf_dir is not None else None
    candidates: list[Path] = []
    if filename.startswith("package://"):
        package, _, rest = filename.removeprefix("package://").partition("/")
        homes = [*folders, *([here, *here.parents] if here is not None else [])]
        for folder in homes:
            candidates.append(folder / package / rest)
            if folder.name == package:
                candidates.append(folder / rest)
    elif filename.startswith("file://"):
        candidates.append(Path(filename.removeprefix("file://")))
    elif os.path.isabs(filename):
        candidates.append(Path(filename))
    else:
        candidates += [folder / filename for folder in ([here] if here else []) + folders]
    for path in candidates:
        if path.is_file():
            return path.resolve()
    return None


def with_resolved_meshes(text: str, urdf_dir: str | os.PathLike | None,
                         package_path: Sequence[str | os.PathLike] = ()
                         ) -> tuple[str, list[MissingMesh]]:
    """``(urdf, missing)``: the URDF ``text`` with every visual mesh named by its
    absolute path and a stand-in shape for each mesh not found (listed in
    ``missing``, in document order). A text that is not XML is returned as it is."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return text, []
    missing: list[MissingMesh] = []
    changed = False
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            filename = mesh.get("filename", "")
            path = resolve_mesh(filename, urdf_dir, package_path) if filename else None
            changed = True
            if path is not None:
                mesh.set("filename", str(path))
                continue
            missing.append(MissingMesh(str(link.get("name")), filename))
            _stand_in(visual, link)
    if not changed:
        return text, missing
    return ET.tostring(root, encoding="unicode"), missing


def missing_mesh_message(where: str, missing: Sequence[MissingMesh]) -> str:
    """One line naming the meshes not found, the links that show stand-ins, and the fix."""
    files = sorted({m.filename for m in missing})
    links = sorted({m.link for m in missing})
    shown = ", ".join(files[:4]) + (f", ... ({len(files)} files)" if len(files) > 4 else "")
    named = ", ".join(links[:6]) + (f", ... ({len(links)} links)" if len(links) > 6 else "")
    plural = "s" if len(links) != 1 else ""
    return (f"{where}: {len(files)} mesh file{'s' if len(files) != 1 else ''} not found "
            f"({shown}); the replay draws the link{plural} {named} as "
            f"{'stand-in shapes' if plural else 'a stand-in shape'} (the box of the link's "
            "inertia) and the other meshes as they are: give the folder "
            "that holds the packages with --package-path DIR (robot.package_path in a "
            "scenario file)")


def _stand_in(visual: ET.Element, link: ET.Element) -> None:
    """Replace ``visual``'s geometry, origin and material by a stand-in shape."""
    for tag in ("geometry", "origin", "material"):
        for child in visual.findall(tag):
            if tag == "origin" and _inertia_box(link) is None:
                continue  # the sphere stays at the visual's origin
            visual.remove(child)
    box = _inertia_box(link)
    geometry = ET.SubElement(visual, "geometry")
    if box is None:
        ET.SubElement(geometry, "sphere", radius=f"{STAND_IN_SPHERE_RADIUS:g}")
    else:
        sides, xyz, rpy = box
        ET.SubElement(geometry, "box", size=" ".join(f"{x:.6g}" for x in sides))
        ET.SubElement(visual, "origin", xyz=" ".join(f"{x:.9g}" for x in xyz),
                      rpy=" ".join(f"{x:.9g}" for x in rpy))
    material = ET.SubElement(visual, "material", name="adaptive_rfpt_stand_in")
    ET.SubElement(material, "color", rgba=STAND_IN_RGBA)


def _numbers(element: ET.Element | None, key: str, default: str) -> np.ndarray:
    text = default if element is None else element.get(key, default)
    try:
        return np.array([float(x) for x in text.split()], dtype=float)
    except ValueError:
        return np.array([float(x) for x in default.split()], dtype=float)


def _inertia_box(link: ET.Element):
    """``(sides, xyz, rpy)`` of the uniform box with the link's mass and principal
    moments, or None when the link has no usable inertia."""
    import pinocchio as pin

    inertial = link.find("inertial")
    if inertial is None:
        return None
    mass = _numbers(inertial.find("mass"), "value", "0")
    element = inertial.find("inertia")
    if element is None or mass.size != 1 or not np.isfinite(mass[0]) or mass[0] <= 0.0:
        return None
    get = {k: float(element.get(k, "0") or 0.0) for k in
           ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    inertia = np.array([[get["ixx"], get["ixy"], get["ixz"]],
                        [get["ixy"], get["iyy"], get["iyz"]],
                        [get["ixz"], get["iyz"], get["izz"]]])
    if not np.all(np.isfinite(inertia)):
        return None
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0.0:
        axes[:, 0] = -axes[:, 0]
    # A box a x b x c of mass m: I_a = m (b^2 + c^2) / 12, so a^2 = 6 (I_b + I_c - I_a) / m.
    total = moments.sum()
    squares = 6.0 * (total - 2.0 * moments) / mass[0]
    sides = np.sqrt(np.clip(squares, STAND_IN_MIN_SIZE ** 2, None))
    origin = inertial.find("origin")
    xyz = _numbers(origin, "xyz", "0 0 0")
    rpy = _numbers(origin, "rpy", "0 0 0")
    if xyz.size != 3 or rpy.size != 3:
        return None
    rotation = pin.rpy.rpyToMatrix(*rpy) @ axes
    return sides, xyz, np.array(pin.rpy.matrixToRpy(rotation))


__all__ = [
    "STAND_IN_RGBA",
    "MissingMesh",
    "MissingMeshWarning",
    "missing_mesh_message",
    "resolve_mesh",
    "search_folders",
    "with_resolved_meshes",
]
