"""A meshcat scene kept in this process: the self-contained page without a server.

:class:`RecordingWindow` takes the place of meshcat's server window (``Visualizer(window=...)``):
each drawing command is packed as meshcat packs it for its server and kept in meshcat's own scene
tree (:mod:`meshcat.servers.tree`) as its server keeps it (an object replaces the node's
properties, a ``delete`` removes the node). :meth:`RecordingWindow.get_scene` is then the page:
meshcat's viewer (its ``main.min.js``, inlined) replaying the tree's commands in order. No
process is started and no socket opened (docs/performance.md: what it saves).
"""

from __future__ import annotations

import base64
import json
from pathlib import Path

PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>jumper</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
for (const packed of {commands}) {{
  viewer.handle_command_bytearray(Uint8Array.from(atob(packed), (c) => c.charCodeAt(0)));
}}
</script>
</body>
</html>
"""
"""The page: meshcat's viewer, then the scene's commands (msgpack, base64) replayed in order."""


def _viewer_js() -> str:
    import meshcat

    return (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text("utf-8")


class RecordingWindow:
    """A meshcat window whose scene stays in this process (module docstring)."""

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()

    def send(self, command) -> None:
        """Keep one drawing command in the scene tree, as meshcat's server does.

        ``set_object``, ``set_transform``, ``set_property``, ``set_animation`` or ``delete``.
        """
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        kind = data["type"]
        path = [part for part in data["path"].split("/") if part]
        packed = umsgpack.packb(data)
        if kind == "delete":
            if not path:
                self.tree = SceneTree()
                return
            parent = find_node(self.tree, path[:-1])
            if path[-1] in parent:
                del parent[path[-1]]
            return
        node = find_node(self.tree, path)
        if kind == "set_object":
            node.object, node.properties = packed, []
        elif kind == "set_transform":
            node.transform = packed
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        else:
            raise ValueError(f"meshcat command {kind!r}: not a drawing command")

    def commands(self) -> list[bytes]:
        """The scene's commands in the order the page replays them.

        Node by node: its object, its properties, its transform, its animation.
        """
        from meshcat.servers.tree import walk

        out = []
        for node in walk(self.tree):
            blobs = (node.object, *node.properties, node.transform, node.animation)
            out += [blob for blob in blobs if blob is not None]
        return out

    def get_scene(self) -> str:
        """The self-contained page of the scene (no URL fetched)."""
        packed = [base64.b64encode(blob).decode("ascii") for blob in self.commands()]
        return PAGE.format(viewer=_viewer_js(), commands=json.dumps(packed))

    def close(self) -> None:
        """Nothing to stop: no server."""


def recording_visualizer():
    """A ``meshcat.Visualizer`` drawing into a :class:`RecordingWindow`."""
    import meshcat

    return meshcat.Visualizer(window=RecordingWindow())
