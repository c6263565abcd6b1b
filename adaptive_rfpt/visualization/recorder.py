"""An in-memory Meshcat window: records the scene instead of sending it to a server.

``meshcat.Visualizer(window=SceneRecorder())`` accepts every command a live
viewer does; the recorder keeps the resulting scene the way ``meshcat-server``
does (one object, its properties and transform per path; later commands
replace earlier ones; a delete drops a subtree), so :meth:`SceneRecorder.commands`
yields what a browser needs to rebuild the scene, and :meth:`SceneRecorder.get_scene`
the static HTML export, without starting a server process.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import umsgpack

from .static_page import static_html


@dataclass
class _Node:
    object: bytes | None = None
    properties: list[bytes] = field(default_factory=list)
    transform: bytes | None = None
    children: dict[str, _Node] = field(default_factory=dict)


def _split(path: str) -> list[str]:
    return [part for part in path.split("/") if part]


class SceneRecorder:
    """Stand-in for ``meshcat.visualizer.ViewerWindow`` that records commands."""

    web_url = ""

    def __init__(self) -> None:
        self._root = _Node()
        self._animation: bytes | None = None

    def _find(self, path: list[str]) -> _Node:
        node = self._root
        for part in path:
            node = node.children.setdefault(part, _Node())
        return node

    def send(self, command) -> None:
        """Record one Meshcat command (an object with ``lower()``)."""
        data = command.lower()
        kind = data["type"]
        packed = umsgpack.packb(data)
        path = _split(data.get("path", ""))
        if kind == "set_object":
            node = self._find(path)
            node.object, node.properties = packed, []
        elif kind == "set_transform":
            self._find(path).transform = packed
        elif kind == "set_property":
            self._find(path).properties.append(packed)
        elif kind == "set_animation":
            self._animation = packed
        elif kind == "delete":
            if path:
                self._find(path[:-1]).children.pop(path[-1], None)
            else:
                self._root, self._animation = _Node(), None
        else:
            raise ValueError(f"a recorded scene cannot hold a {kind!r} command")

    def commands(self) -> list[bytes]:
        """The msgpack-encoded commands that rebuild the scene, parents before
        children (object, properties, transform per node), the animation last."""
        out: list[bytes] = []

        def walk(node: _Node) -> None:
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            for child in node.children.values():
                walk(child)

        walk(self._root)
        if self._animation is not None:
            out.append(self._animation)
        return out

    def get_scene(self) -> str:
        """The recorded scene as one self-contained HTML page (what
        ``meshcat.Visualizer.static_html()`` asks its window for)."""
        return static_html(self.commands())
