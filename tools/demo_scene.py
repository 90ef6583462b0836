"""Demo scene: one click of the IMoS sidebar button, headless: synthesize, bake, export, preview.

    blender -b --factory-startup --python-exit-code 1 --python tools/demo_scene.py -- \
        --out DIR [--intent drink] [--object cup] [--seed 0] [--body FILE] [--fps 30] [--seconds S]

Enables the add-on and runs its `imos.synthesize` operator (the shipped default model, the
default body or --body, any SMPL-X-format .npz): the rig, a new Action with the synthesized
motion and the animated object. Adds a table and a floor, and writes

    DIR/demo.glb          the rig, its animation and the object (Blender's glTF exporter)
    DIR/demo.blend        the scene (with a floor, a table, a camera)
    DIR/demo_preview.png  a Workbench contact sheet of 6 frames side by side

then prints the three paths. `import imos` works as in tools/blender_pytest: every
$IMOS_PYTHONPATH and $PYTHONPATH entry is put on sys.path (Debian's Blender ignores
PYTHONPATH), else <repo>/build/python.
"""
import argparse
import os
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def _setup_paths():
    env = os.environ.get("IMOS_PYTHONPATH", "") + os.pathsep + os.environ.get("PYTHONPATH", "")
    paths = [p for p in env.split(os.pathsep) if p]
    if not paths:
        paths = [os.path.join(ROOT, "build", "python")]
    for p in reversed(paths + [os.path.join(ROOT, "blender_addon")]):
        p = os.path.abspath(p)
        if p not in sys.path:
            sys.path.insert(0, p)


_setup_paths()
sys.dont_write_bytecode = True

import addon_utils  # noqa: E402
import bpy  # noqa: E402
import numpy as np  # noqa: E402
from mathutils import Vector  # noqa: E402

def _mesh_object(name, verts, faces, color):
    me = bpy.data.meshes.new(name)
    me.from_pydata([tuple(v) for v in verts], [], [tuple(f) for f in faces])
    me.update()
    obj = bpy.data.objects.new(name, me)
    bpy.context.collection.objects.link(obj)
    obj.color = color
    return obj


def _box(name, lo, hi, color):
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    verts = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return _mesh_object(name, verts, faces, color)


def _camera(scene, target, distance, direction, lens=50.0):
    cam_data = bpy.data.cameras.new("camera")
    cam_data.lens = lens
    cam_data.sensor_fit = 'VERTICAL'
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    d = Vector(direction).normalized()
    cam.location = Vector(target) + distance * d
    cam.rotation_euler = (-d).to_track_quat('-Z', 'Y').to_euler()
    scene.camera = cam
    return cam


def build_scene(args):
    """Synthesize through the add-on's operator (what the sidebar button runs), then add a
    table under the object's starting place and a floor. Returns (rig, prop, action)."""
    from imos_blender import rig
    s = bpy.context.scene.imos
    if args.body:
        s.body_path = args.body
    res = bpy.ops.imos.synthesize(intent=args.intent, object=args.object, seed=args.seed,
                                  fps=args.fps, seconds=args.seconds)
    if res != {"FINISHED"}:
        raise RuntimeError(f"imos.synthesize returned {res}")
    arm_obj = rig.find_rig(bpy.context.view_layer.objects.active)
    action = arm_obj.animation_data.action
    prop = next(o for o in bpy.context.scene.objects if o.get("imos_object") == args.object)
    prop.color = (0.85, 0.2, 0.15, 1.0)
    for child in arm_obj.children:
        child.color = (0.80, 0.66, 0.56, 1.0)
    bpy.context.scene.frame_set(bpy.context.scene.frame_start)
    # A table top just under the object's lowest point at the first frame, reaching away from
    # the subject (who faces -Y in Blender), on four legs; floor at z = 0.
    bpy.context.view_layer.update()
    corners = [prop.matrix_world @ Vector(c) for c in prop.bound_box]
    lo = min(c.z for c in corners)
    cx = sum(c.x for c in corners) / 8
    cy = sum(c.y for c in corners) / 8
    x0, x1, y0, y1 = cx - 0.45, cx + 0.45, cy - 0.45, cy + 0.08
    wood = (0.45, 0.33, 0.22, 1.0)
    _box("table", (x0, y0, lo - 0.04), (x1, y1, lo), wood)
    for x in (x0 + 0.03, x1 - 0.03):
        for y in (y0 + 0.03, y1 - 0.03):
            _box("table_leg", (x - 0.02, y - 0.02, 0.0), (x + 0.02, y + 0.02, lo - 0.04), wood)
    _box("floor", (-2.5, -2.5, -0.02), (2.5, 2.5, 0.0), (0.6, 0.6, 0.62, 1.0))
    return arm_obj, prop, action


def render_contact_sheet(scene, frames, out_png, tile=(360, 540)):
    """Render ``frames`` with Workbench and tile them left to right into one PNG."""
    r = scene.render
    r.engine = 'BLENDER_WORKBENCH'
    r.resolution_x, r.resolution_y = tile
    r.resolution_percentage = 100
    r.image_settings.file_format = 'PNG'
    r.image_settings.color_mode = 'RGB'
    r.film_transparent = False
    r.use_stamp = True
    for k in ("date", "time", "render_time", "camera", "lens", "scene", "filename",
              "memory", "hostname", "marker", "sequencer_strip", "frame_range"):
        setattr(r, f"use_stamp_{k}", False)
    r.use_stamp_frame = True
    r.stamp_font_size = 16
    shading = scene.display.shading
    shading.light = 'STUDIO'
    shading.color_type = 'OBJECT'
    shading.show_shadows = True
    shading.show_cavity = True
    scene.display.shadow_focus = 0.8
    world = bpy.data.worlds.new("world")
    world.color = (0.9, 0.9, 0.92)
    scene.world = world

    tmp = tempfile.mkdtemp(prefix="imos-demo-")
    tiles = []
    for i, f in enumerate(frames):
        scene.frame_set(f)
        r.filepath = os.path.join(tmp, f"frame_{i}.png")
        bpy.ops.render.render(write_still=True)
        img = bpy.data.images.load(r.filepath)
        px = np.empty(img.size[0] * img.size[1] * img.channels, dtype=np.float32)
        img.pixels.foreach_get(px)
        tiles.append(px.reshape(img.size[1], img.size[0], img.channels)[:, :, :4])
        bpy.data.images.remove(img)
        os.unlink(r.filepath)
    os.rmdir(tmp)
    gap = np.ones((tiles[0].shape[0], 6, 4), np.float32)
    sheet = np.concatenate(sum(([t, gap] for t in tiles), [])[:-1], axis=1)
    h, w = sheet.shape[:2]
    img = bpy.data.images.new("demo_preview", w, h, alpha=False)
    img.pixels.foreach_set(sheet.ravel())
    img.filepath_raw = out_png
    img.file_format = 'PNG'
    img.save()
    bpy.data.images.remove(img)
    return out_png


def main(argv):
    ap = argparse.ArgumentParser(prog="demo_scene.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--body", default=None, help="SMPL-X-format body .npz (default: imos's)")
    ap.add_argument("--intent", default="drink")
    ap.add_argument("--object", default="cup")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--seconds", type=float, default=0.0, help="0: the model's own tempo")
    args = ap.parse_args(argv)

    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    if addon_utils.enable("imos_blender", default_set=True) is None:
        raise RuntimeError("could not enable the imos_blender add-on")
    from imos_blender import export

    arm_obj, prop, action = build_scene(args)
    scene = bpy.context.scene
    arm_obj.hide_render = True

    glb = export.export_gltf(os.path.join(out, "demo.glb"), arm_obj, [prop])

    F = scene.frame_end - scene.frame_start + 1
    frames = [scene.frame_start + int(round(x * (F - 1))) for x in np.linspace(0, 1, 6)]
    _camera(scene, target=(0.0, -0.15, 0.92), distance=5.0, direction=(-1.0, -0.8, 0.18))
    png = render_contact_sheet(scene, frames, os.path.join(out, "demo_preview.png"))

    scene.frame_set(scene.frame_start)
    blend = os.path.join(out, "demo.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False, compress=True)
    print(f"action: {action.name} ({F} frames at {scene.render.fps} fps)")
    for p in (glb, blend, png):
        print(p)


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
