"""One self-contained HTML page: Meshcat's viewer bundle plus a recorded scene.

The page inlines Meshcat's ``main.min.js`` and the scene's msgpack commands
(base64), so it opens offline from a file. The commands are applied in order,
synchronously, when the page loads. Meshcat's controls (top right; shown
from the start in windows at least :data:`OPEN_CONTROLS_WIDTH` px wide, else
behind "Open Controls") hold the animation player: play, pause, reset and a
time scrubber. The address fragment
``#t=SECONDS`` opens the replay paused at that time of the animation.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

import meshcat

#: Narrowest window [px] in which the page opens with Meshcat's controls shown.
OPEN_CONTROLS_WIDTH = 1000
#: Marker the page sets on ``window`` once the scene is loaded (for tests and tools).
READY_FLAG = "meshcatReplayReady"


def viewer_bundle() -> str:
    """Meshcat's viewer JavaScript bundle (``viewer/dist/main.min.js``)."""
    path = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


_TEMPLATE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
  body {{ margin: 0; }}
  #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
  #replay-legend {{
    position: absolute; left: 8px; bottom: 8px; padding: 4px 8px;
    font: 12px sans-serif; color: #fff; background: rgba(0, 0, 0, 0.45);
    border-radius: 4px; pointer-events: none;
  }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="replay-legend">{legend}</div>
<script>
{bundle}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var commands = [
{commands}
  ];
  function bytes(text) {{
    var raw = atob(text), out = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) {{ out[i] = raw.charCodeAt(i); }}
    return out;
  }}
  for (var i = 0; i < commands.length; i++) {{
    try {{
      viewer.handle_command_bytearray(bytes(commands[i]));
    }} catch (error) {{  // one bad object must not hide the rest of the scene
      console.error("replay: command " + i + " failed:", error);
    }}
  }}
  // In a wide window show the controls with the animation player (in a narrow
  // one they would hide the robot); fold the scene tree away.
  if (window.innerWidth >= {open_controls_width}) {{ viewer.gui.open(); }}
  if (viewer.gui.__folders.Scene) {{ viewer.gui.__folders.Scene.close(); }}
  var seek = /(?:^#|&)t=([-+0-9.eE]+)/.exec(window.location.hash);
  if (seek && viewer.animator.actions.length > 0) {{
    var time = parseFloat(seek[1]);
    viewer.animator.play();
    viewer.animator.pause();
    viewer.animator.seek(time);
    viewer.animator.display_progress(Math.max(0, Math.min(viewer.animator.duration, time)));
  }}
  window.{ready} = true;
}})();
</script>
</body>
</html>
"""


def static_html(commands: list[bytes], *, title: str = "MeshCat", legend: str = "") -> str:
    """The page that replays ``commands`` (msgpack-encoded Meshcat commands).

    ``title`` and ``legend`` (a line of text shown bottom left) are plain text.
    """
    encoded = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in commands)
    return _TEMPLATE.format(
        title=html.escape(title),
        legend=html.escape(legend),
        bundle=viewer_bundle(),
        commands=encoded,
        ready=READY_FLAG,
        open_controls_width=OPEN_CONTROLS_WIDTH,
    )
