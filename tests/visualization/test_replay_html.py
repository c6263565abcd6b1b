"""The self-contained HTML replay: size, frames, offline, ghost, inputs."""

from __future__ import annotations

import base64
import re

import meshcat
import numpy as np
import pytest
import umsgpack

from adaptive_rfpt.simulation.result import ResultFileError
from adaptive_rfpt.visualization import (
    GHOST_NODE,
    SceneRecorder,
    default_camera,
    frame_box,
    frame_indices,
    robot_for_result,
    workspace_bounds,
    write_replay_html,
)

MB = 1024 * 1024


def page_commands(page) -> list[dict]:
    """The Meshcat commands embedded in a replay page (a path or the text), decoded."""
    text = page if isinstance(page, str) else page.read_text(encoding="utf-8")
    block = re.search(r"var commands = \[(.*?)\];", text, re.S).group(1)
    encoded = re.findall(r'"([A-Za-z0-9+/=]+)"', block)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in encoded]


def animation(commands: list[dict]) -> dict:
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    return anim


def object_paths(commands: list[dict]) -> list[str]:
    return [c["path"] for c in commands if c["type"] == "set_object"]


# -- frames ----------------------------------------------------------------------------


def test_frame_indices_decimate_to_the_frame_rate():
    t = np.arange(20001) * 1e-3
    idx = frame_indices(t, 30.0)
    assert len(idx) == 601
    assert idx[0] == 0 and idx[-1] == 20000
    np.testing.assert_allclose(t[idx], np.arange(601) / 30.0, atol=0.5e-3)
    assert len(frame_indices(t, 60.0)) == 1201
    assert list(frame_indices(np.array([3.0]), 30.0)) == [0]
    # a log coarser than the frame rate repeats its samples
    assert list(frame_indices(np.array([0.0, 0.1]), 30.0)) == [0, 0, 1, 1]


@pytest.mark.parametrize("fps", [0.0, -30.0, float("nan"), float("inf")])
def test_frame_rate_must_be_positive_and_finite(fps):
    with pytest.raises(ValueError, match="fps"):
        frame_indices(np.arange(10) * 0.1, fps)


# -- the 20 s cart-beam-hamper page ------------------------------------------------------


def test_20s_replay_is_small_and_holds_one_key_per_frame(cbh_replay_html):
    assert cbh_replay_html.is_file()
    assert cbh_replay_html.stat().st_size < 5 * MB
    anim = animation(page_commands(cbh_replay_html))
    clips = anim["animations"]
    assert clips, "the page has no animation"
    for clip in clips:
        assert clip["clip"]["fps"] == 30.0
        for track in clip["clip"]["tracks"]:
            keys = track["keys"]
            assert len(keys) == 601  # 20 s at 30 frames per second, both ends included
            assert [k["time"] for k in keys] == list(range(601))
    # the moving links of robot and ghost are animated; the rail is not
    paths = sorted(c["path"] for c in clips)
    assert paths == sorted(
        f"/meshcat/{node}/visuals/{name}"
        for node in ("robot", GHOST_NODE)
        for name in ("cart_link_0", "beam_link_0", "hamper_link_0", "hamper_link_1")
    )
    assert anim["options"]["play"] is True


def test_replay_needs_no_network(cbh_replay_html):
    text = cbh_replay_html.read_text(encoding="utf-8")
    assert not re.search(r"<(script|img|iframe|link|source)\b[^>]*\b(src|href)\s*=", text, re.I)
    assert not re.search(r"@import|url\(\s*['\"]?(https?:)?//", text, re.I)
    assert not re.search(r"\b(fetch|XMLHttpRequest|WebSocket)\s*\(\s*['\"]https?:", text)
    # The only web addresses left are XML namespace names inside Meshcat's
    # bundle, which browsers compare as strings and never fetch.
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", text))
    assert urls <= {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}, urls


def test_ghost_follows_the_nominal_trajectory(cbh_replay_html, cbh_result_20s):
    commands = page_commands(cbh_replay_html)
    ghost = [p for p in object_paths(commands) if p.startswith(f"/meshcat/{GHOST_NODE}/")]
    # the moving geometry only: the world-fixed rail is not duplicated
    assert sorted(p.rsplit("/", 1)[1] for p in ghost) == [
        "beam_link_0",
        "cart_link_0",
        "hamper_link_0",
        "hamper_link_1",
    ]
    for command in commands:
        if command["type"] == "set_object" and command["path"] in ghost:
            (material,) = command["object"]["materials"]
            assert material["transparent"] is True
            assert material["opacity"] == pytest.approx(0.3)
    # frame k of the cart tracks is the cart position at t = k / 30 s
    tracks = {
        (clip["path"], track["name"]): track["keys"]
        for clip in animation(commands)["animations"]
        for track in clip["clip"]["tracks"]
    }
    result = cbh_result_20s
    for node, logged in (("robot", result.q), (GHOST_NODE, result.qN)):
        keys = tracks[(f"/meshcat/{node}/visuals/cart_link_0", ".position")]
        x = np.array([k["value"][0] for k in keys])
        np.testing.assert_allclose(x, logged[frame_indices(result.t, 30.0), 0], atol=1e-9)


def test_ghost_can_be_switched_off(cbh_result_20s, cbh_replay_html, tmp_path):
    path = write_replay_html(cbh_result_20s, tmp_path / "solo.html", ghost=False, fps=60.0)
    commands = page_commands(path)
    assert not [p for p in object_paths(commands) if GHOST_NODE in p]
    clips = animation(commands)["animations"]
    assert all(GHOST_NODE not in c["path"] for c in clips)
    assert {len(t["keys"]) for c in clips for t in c["clip"]["tracks"]} == {1201}
    assert path.stat().st_size < 5 * MB


def test_ur5_replay_embeds_its_meshes(viz_ur5, make_result, tmp_path):
    result = make_result(viz_ur5, duration=2.0)
    path = write_replay_html(result, tmp_path / "ur5.html")
    commands = page_commands(path)
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    actual = {p: o for p, o in objects.items() if p.startswith("/meshcat/robot/")}
    ghost = {p: o for p, o in objects.items() if p.startswith(f"/meshcat/{GHOST_NODE}/")}
    assert len(actual) == len(viz_ur5.visual_model.geometryObjects) == 7
    # the robot keeps its Collada meshes (with their materials) ...
    assert all(o["object"]["type"] == "_meshfile_object" for o in actual.values())
    assert all(o["object"]["format"] == "dae" for o in actual.values())
    # ... the ghost (the six moving links) is drawn from the same triangles, translucent
    assert len(ghost) == 6
    for obj in ghost.values():
        (geometry,) = obj["geometries"]
        assert geometry["type"] == "BufferGeometry"
        assert obj["materials"][0]["opacity"] == pytest.approx(0.3)
    compact = write_replay_html(result, tmp_path / "ur5_compact.html", compact_meshes=True)
    assert compact.stat().st_size < 0.6 * path.stat().st_size


def test_replay_reads_a_result_file(cbh_result_20s, tmp_path):
    npz = cbh_result_20s.save(tmp_path / "run.npz")
    path = write_replay_html(npz, tmp_path / "from_file.html", fps=30.0)
    assert path.is_file() and len(animation(page_commands(path))["animations"]) == 8


def test_missing_or_corrupt_result_file_is_a_result_file_error(tmp_path):
    with pytest.raises(ResultFileError, match="not found"):
        write_replay_html(tmp_path / "absent.npz", tmp_path / "x.html")
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not a zip file")
    with pytest.raises(ResultFileError, match="cannot read"):
        write_replay_html(broken, tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()


def test_diverged_rows_hold_the_last_finite_pose(viz_cbh, make_result, tmp_path):
    result = make_result(viz_cbh, duration=2.0)
    result.q[1000:] = np.nan
    result.status = "diverged"
    commands = page_commands(write_replay_html(result, tmp_path / "diverged.html"))
    for clip in animation(commands)["animations"]:
        for track in clip["clip"]["tracks"]:
            assert np.all(np.isfinite([k["value"] for k in track["keys"]]))


# -- which robot -----------------------------------------------------------------------


def test_robot_is_rebuilt_from_the_metadata(viz_cbh, make_result):
    robot = robot_for_result(make_result(viz_cbh, duration=0.1))
    assert robot.joint_names == viz_cbh.joint_names
    assert robot.spec == viz_cbh.spec


def test_a_robot_that_does_not_fit_is_a_value_error_naming_both(
    viz_cbh, viz_ur5, make_result, tmp_path
):
    result = make_result(viz_cbh, duration=0.1)
    with pytest.raises(ValueError) as info:
        write_replay_html(result, tmp_path / "x.html", robot=viz_ur5)
    message = str(info.value)
    assert "'ur5'" in message and "cart_beam_hamper" in message
    assert "6 joints" in message and "3 joints" in message
    renamed = make_result(viz_cbh, duration=0.1)
    renamed.joint_names = ["cart", "beam", "basket"]
    with pytest.raises(ValueError, match="basket"):
        robot_for_result(renamed, viz_cbh)


def test_a_result_without_robot_needs_one(viz_cbh, make_result):
    result = make_result(viz_cbh, duration=0.1)
    result.metadata = {}
    with pytest.raises(ValueError, match="pass the robot"):
        robot_for_result(result)
    assert robot_for_result(result, viz_cbh) is viz_cbh


# -- camera ----------------------------------------------------------------------------


def test_default_camera_frames_the_cart_beam_hamper_workspace(viz_cbh, cbh_result_20s):
    q = cbh_result_20s.q[::100]
    lower, upper = workspace_bounds(viz_cbh, q)
    # the rail (5.2 m), the hamper (radius 0.4 m) on the 2 m beam
    assert lower[0] <= -2.6 + 1e-9 and upper[0] >= 2.6 - 1e-9
    assert upper[2] > 2.0 and lower[2] < 0.0
    view = default_camera(viz_cbh, q)
    np.testing.assert_allclose(view.target, 0.5 * (lower + upper))
    offset = view.position - view.target
    assert offset[1] < 0 and abs(offset[1]) > abs(offset[0])  # in front of the x-z plane
    # every corner of the box lies inside the 75 degree (vertical) view
    forward = -offset / np.linalg.norm(offset)
    right = np.cross(forward, [0, 0, 1])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    for corner in np.array(np.meshgrid(*zip(lower, upper, strict=True))).reshape(3, -1).T:
        rel = corner - view.position
        depth = rel @ forward
        assert depth > 0
        assert abs(rel @ up) / depth <= np.tan(np.radians(37.5))
        assert abs(rel @ right) / depth <= np.tan(np.radians(37.5)) * 4 / 3


def test_camera_distance_grows_with_the_workspace():
    near = frame_box(np.array([-1.0, -1, 0]), np.array([1.0, 1, 1]))
    far = frame_box(np.array([-4.0, -4, 0]), np.array([4.0, 4, 4]))
    assert np.linalg.norm(far.position - far.target) > 3 * np.linalg.norm(
        near.position - near.target
    )


# -- the recorder ----------------------------------------------------------------------


def test_recorder_keeps_the_scene_like_a_server():
    recorder = SceneRecorder()
    vis = meshcat.Visualizer(window=recorder)
    vis["a/b"].set_object(meshcat.geometry.Box([1, 1, 1]))
    vis["a/b"].set_property("visible", False)
    vis["a/b"].set_object(meshcat.geometry.Sphere(1.0))  # replaces object and properties
    vis["a/b"].set_transform(np.eye(4))
    vis["a/c"].set_object(meshcat.geometry.Box([1, 2, 3]))
    vis["a/c"].delete()
    decoded = [umsgpack.unpackb(c) for c in recorder.commands()]
    assert [(c["type"], c["path"]) for c in decoded] == [
        ("set_object", "/meshcat/a/b"),
        ("set_transform", "/meshcat/a/b"),
    ]
    assert decoded[0]["object"]["geometries"][0]["type"] == "SphereGeometry"
    page = vis.static_html()  # Meshcat's own export call works on a recorder too
    assert "new MeshCat.Viewer" in page
    assert page_commands(page) == decoded
