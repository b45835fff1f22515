"""Loading the learner's meshes (trimesh) and writing results (OBJ sequence, GLB, GIF), safely."""
import json
import os
import shutil
import subprocess
import warnings

import numpy as np
import pytest
import trimesh

from data_gen import humanoid
from lart_mini.cli import main as cli
from lart_mini.meshes.export import export_gif, export_glb, export_obj_sequence, read_glb_frames
from lart_mini.meshes.meshio import load_mesh, load_sequence
from lart_mini.meshes.validate import InputError, MeshWarning


@pytest.fixture(scope="module")
def body():
    t = humanoid("small")
    return t.vertices.astype(np.float32), t.faces


def _frames(body, n=4):
    v, _ = body
    return np.stack([v + np.float32([0.0, 0.02 * i, 0.0]) for i in range(n)])


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".glb", ".off"])
def test_formats_load_with_the_vertex_order_kept(body, tmp_path, suffix):
    v, f = body
    path = tmp_path / f"body{suffix}"
    trimesh.Trimesh(v, f, process=False).export(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshWarning)  # a clean closed mesh: nothing to warn about
        mesh = load_mesh(path)
    np.testing.assert_allclose(mesh.vertices, v, atol=1e-5)
    np.testing.assert_array_equal(mesh.faces, f)
    assert mesh.vertices.dtype == np.float32 and mesh.faces.dtype == np.int64


def test_stl_corners_are_merged_back_into_shared_vertices(body, tmp_path):
    v, f = body
    trimesh.Trimesh(v, f, process=False).export(tmp_path / "body.stl")
    mesh = load_mesh(tmp_path / "body.stl")
    assert len(mesh.vertices) == len(v) and len(mesh.faces) == len(f)


def test_a_scene_is_merged_into_one_mesh_with_a_warning(body, tmp_path):
    v, f = body
    scene = trimesh.Scene([trimesh.Trimesh(v, f, process=False), trimesh.Trimesh(v + [1.0, 0, 0], f, process=False)])
    scene.export(tmp_path / "two.glb")
    with pytest.warns(MeshWarning, match="merged 2 meshes"):
        mesh = load_mesh(tmp_path / "two.glb")
    assert mesh.vertices.shape == (2 * len(v), 3) and len(mesh.faces) == 2 * len(f)


def test_unreferenced_vertices_are_dropped_with_a_warning(tmp_path):
    path = tmp_path / "extra.off"  # (trimesh's OBJ reader already drops them itself, silently)
    path.write_text("OFF\n5 4 0\n0 0 0\n1 0 0\n9 9 9\n0 1 0\n0 0 1\n3 0 1 3\n3 0 1 4\n3 0 3 4\n3 1 3 4\n")
    with pytest.warns(MeshWarning, match="dropped 1 vertices"):
        mesh = load_mesh(path)
    assert len(mesh.vertices) == 4 and mesh.faces.max() == 3
    assert not (mesh.vertices == 9).any()


def test_non_manifold_edges_are_warned_about(tmp_path):
    path = tmp_path / "fin.obj"  # three triangles share the edge 1-2
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 2 5\n")
    with pytest.warns(MeshWarning, match="1 non-manifold edges"):
        load_mesh(path)


@pytest.mark.parametrize("name, content, words", [
    ("missing.obj", None, "no such file"),
    ("notes.txt", b"hello", "unsupported format '.txt'"),
    ("garbage.ply", b"\x00\x01 this is not a ply file", "cannot read it as PLY"),
    ("garbage.glb", b"glTF\x02\x00\x00\x00\xff", "cannot read it as GLB"),
    ("points.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                   b"property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n", "no triangle mesh"),
    ("empty.obj", b"", "no triangle mesh"),
    ("nan.obj", b"v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n", "NaN or inf"),
])
def test_unreadable_files_raise_input_error_naming_the_file(tmp_path, name, content, words):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(InputError) as err:
        load_mesh(path)
    assert str(path) in str(err.value) and words in str(err.value)


def test_a_folder_of_frames_loads_in_numeric_order(body, tmp_path):
    v, f = body
    for i in (2, 10, 1):  # frame_10 after frame_2, not before it
        trimesh.Trimesh(v + [0.0, i, 0.0], f, process=False).export(tmp_path / f"frame_{i}.obj")
    seq = load_sequence(tmp_path)
    assert seq.vertices.shape == (3, len(v), 3)
    np.testing.assert_allclose(seq.vertices[:, 0, 1] - v[0, 1], [1, 2, 10], atol=1e-5)


def test_frames_of_different_meshes_are_refused(body, tmp_path):
    v, f = body
    trimesh.Trimesh(v, f, process=False).export(tmp_path / "a_0.obj")
    trimesh.Trimesh(v[:-1], f[(f < len(v) - 1).all(1)], process=False).export(tmp_path / "a_1.obj")
    with pytest.raises(InputError, match="a_1.obj: has 1199 vertices but a_0.obj has 1200"):
        load_sequence(tmp_path)
    with pytest.raises(InputError, match="no mesh files"):
        load_sequence(tmp_path / "nothing_here" if (tmp_path / "nothing_here").mkdir() is None else tmp_path)


def test_obj_sequence_never_overwrites_without_force(body, tmp_path):
    frames, f = _frames(body), body[1]
    paths = export_obj_sequence(frames, f, tmp_path / "seq")
    assert [p.name for p in paths] == [f"frame_{i:04d}.obj" for i in range(4)]
    before = paths[0].read_bytes()
    with pytest.raises(FileExistsError, match="force"):
        export_obj_sequence(frames[:2] + 1, f, tmp_path / "seq")
    assert paths[0].read_bytes() == before and len(list((tmp_path / "seq").iterdir())) == 4
    export_obj_sequence(frames[:2], f, tmp_path / "seq", force=True)
    assert sorted(p.name for p in (tmp_path / "seq").iterdir()) == ["frame_0000.obj", "frame_0001.obj"]
    np.testing.assert_allclose(load_sequence(tmp_path / "seq").vertices, frames[:2], atol=1e-5)


def test_glb_loads_back_with_trimesh_with_the_right_number_of_frames(body, tmp_path):
    frames, f = _frames(body, 7), body[1]
    path = export_glb(frames, f, tmp_path / "motion.glb", fps=24)
    scene = trimesh.load(path)
    assert scene.metadata["frames"] == 7 and scene.metadata["fps"] == 24
    (mesh,) = scene.geometry.values()
    assert mesh.vertices.shape == frames[0].shape and len(mesh.faces) == len(f)
    np.testing.assert_allclose(read_glb_frames(path), frames, atol=1e-6)
    header = json.loads(path.read_bytes()[20:20 + int.from_bytes(path.read_bytes()[12:16], "little")])
    assert len(header["meshes"][0]["primitives"][0]["targets"]) == 7
    assert header["animations"][0]["channels"][0]["target"]["path"] == "weights"


def test_glb_is_not_overwritten_and_a_failed_write_leaves_the_old_file(body, tmp_path, monkeypatch):
    frames, f = _frames(body), body[1]
    path = export_glb(frames, f, tmp_path / "m.glb")
    before = path.read_bytes()
    with pytest.raises(FileExistsError):
        export_glb(frames[:2], f, path)
    import lart_mini.meshes.export as ex

    def boom(*a, **k):
        raise OSError("disk full")
    monkeypatch.setattr(ex.struct, "pack", boom)  # fails inside the atomic write
    with pytest.raises(OSError, match="disk full"):
        export_glb(frames[:2], f, path, force=True)
    assert path.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["m.glb"]


def test_gif_has_one_image_per_frame_and_is_not_overwritten(body, tmp_path):
    from PIL import Image

    path = export_gif(_frames(body, 5), body[1], tmp_path / "m.gif", fps=10)
    assert Image.open(path).n_frames == 5
    with pytest.raises(FileExistsError):
        export_gif(_frames(body, 2), body[1], path)
    assert Image.open(path).n_frames == 5 and sorted(p.name for p in tmp_path.iterdir()) == ["m.gif"]


@pytest.mark.skipif(not os.environ.get("LART_GLTF_VALIDATOR"), reason="Khronos glTF validator not installed "
                    "(set LART_GLTF_VALIDATOR to a node_modules folder holding gltf-validator; .ci/run does)")
def test_glb_passes_the_khronos_gltf_validator(body, tmp_path):
    path = export_glb(_frames(body), body[1], tmp_path / "m.glb")
    script = ("const v=require('gltf-validator');const d=new Uint8Array(require('fs').readFileSync(process.argv[1]));"
              "v.validateBytes(d).then(r=>console.log(JSON.stringify(r.issues)))")
    done = subprocess.run([shutil.which("node") or "node", "-e", script, str(path)], capture_output=True, text=True,
                          env={**os.environ, "NODE_PATH": os.environ["LART_GLTF_VALIDATOR"]}, timeout=120)
    issues = json.loads(done.stdout)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"][:5]


def test_cli_transfer_writes_a_glb_and_an_obj_sequence(body, tmp_path, capsys):
    v, f = body
    trimesh.Trimesh(v, f, process=False).export(tmp_path / "me.obj")
    assert cli(["transfer", "--motion", "wave", "--frames", "4", "--target", str(tmp_path / "me.obj"),
                "--out", str(tmp_path / "me.glb")]) == 0
    assert trimesh.load(tmp_path / "me.glb").metadata["frames"] == 4
    assert cli(["transfer", "--driving", str(tmp_path / "me.glb"), "--target", str(tmp_path / "me.obj"),
                "--out", str(tmp_path / "objs")]) == 0
    assert len(load_sequence(tmp_path / "objs").vertices) == 4
    assert cli(["transfer", "--motion", "wave", "--frames", "4", "--target", str(tmp_path / "me.obj"),
                "--out", str(tmp_path / "me.glb")]) == 2
    assert "exists" in capsys.readouterr().err


def test_a_z_up_mesh_is_detected_turned_y_up_and_said(body, tmp_path):
    from lart_mini.meshes.meshio import detect_up, from_y_up, to_y_up

    v, f = body                                   # the template: Y up, facing +Z
    z_up = from_y_up(v, "z")                      # as Blender would hold it: Z up, facing -Y
    assert np.ptp(z_up[:, 2]) == pytest.approx(np.ptp(v[:, 1])) and detect_up(z_up) == "z" and detect_up(v) == "y"
    np.testing.assert_allclose(to_y_up(z_up, "z"), v, atol=1e-6)
    path = tmp_path / "blender.obj"
    trimesh.Trimesh(z_up, f, process=False).export(path)
    with pytest.warns(MeshWarning, match="looks Z-up"):
        mesh = load_mesh(path)
    assert mesh.up == "z"
    np.testing.assert_allclose(mesh.vertices, v, atol=1e-5)  # back in the model's frame, vertex order kept
    with warnings.catch_warnings():
        warnings.simplefilter("error")            # said explicitly: no warning either way
        assert np.allclose(load_mesh(path, up="z").vertices, v, atol=1e-5)
        kept = load_mesh(path, up="y")
    assert kept.up == "y" and np.allclose(kept.vertices, z_up, atol=1e-5)
    with pytest.raises(InputError, match="up must be one of"):
        load_mesh(path, up="x")


def test_a_z_up_sequence_turns_every_frame_alike_and_the_cli_writes_obj_frames_back_z_up(body, tmp_path, capsys):
    from lart_mini.meshes.meshio import from_y_up

    v, f = body
    frames = _frames(body, 3)
    for i, frame in enumerate(frames):
        trimesh.Trimesh(from_y_up(frame, "z"), f, process=False).export(tmp_path / f"frame_{i}.obj")
    with pytest.warns(MeshWarning, match="looks Z-up"):
        seq = load_sequence(tmp_path)
    assert seq.up == "z" and np.allclose(seq.vertices, frames, atol=1e-5)
    target = tmp_path / "me_z_up.obj"
    trimesh.Trimesh(from_y_up(v, "z"), f, process=False).export(target)
    assert cli(["transfer", "--motion", "wave", "--frames", "2", "--target", str(target),
                "--out", str(tmp_path / "out")]) == 0
    assert "looks Z-up" in capsys.readouterr().err  # the command says it in one line
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        written = load_sequence(tmp_path / "out", up="y").vertices  # as written, no turning
    extent = np.ptp(written.reshape(-1, 3), axis=0)
    assert extent[2] > 3 * extent[1]  # in the target file's own Z-up frame, like the file itself
