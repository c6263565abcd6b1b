"""Joint limits a URDF sets to zero, which the loader reads as "no limit".

urdfdom stores a missing ``effort`` or ``velocity`` attribute of ``<limit>`` as
0, and so does Pinocchio; adaptive_rfpt takes a zero effort limit as "no
saturation" and a zero velocity limit as "no speed limit". A URDF that writes
``effort="0"`` or ``velocity="0"`` explicitly most likely means something else
(a placeholder, a joint it never drives), so :func:`zero_limit_message` names
those joints in one line.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable


class JointLimitWarning(UserWarning):
    """A URDF gives a joint an effort or velocity limit of zero (read as none)."""


def zero_limits(text: str, joints: Iterable[str]) -> dict[str, list[str]]:
    """``{"effort": [joint, ...], "velocity": [...]}``: the ``joints`` whose URDF
    ``<limit>`` writes that attribute as zero (a text that is not XML: none)."""
    wanted = set(joints)
    found: dict[str, list[str]] = {"effort": [], "velocity": []}
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return found
    for joint in root.iter("joint"):
        name, limit = joint.get("name"), joint.find("limit")
        if name not in wanted or limit is None:
            continue
        for key in found:
            value = limit.get(key)
            try:
                if value is not None and float(value) == 0.0:
                    found[key].append(name)
            except ValueError:
                continue  # urdfdom refuses the file first
    return found


def zero_limit_message(where: str, found: dict[str, list[str]]) -> str | None:
    """One line for :func:`zero_limits`' joints, or None if there are none."""
    parts = []
    if found.get("effort"):
        parts.append(f"effort=\"0\" at {', '.join(found['effort'])} (taken as no effort "
                     "limit: the torque is not saturated there)")
    if found.get("velocity"):
        parts.append(f"velocity=\"0\" at {', '.join(found['velocity'])} (taken as no velocity "
                     "limit: the default excitation is not slowed for it)")
    if not parts:
        return None
    return (f"{where}: the URDF's <limit> sets " + "; ".join(parts)
            + ": give the real limits in the URDF if these joints have them")


__all__ = ["JointLimitWarning", "zero_limit_message", "zero_limits"]
