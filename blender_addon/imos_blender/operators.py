"""Operators: imos.synthesize, imos.import_motion, imos.export_gltf.

Each is {'REGISTER', 'UNDO'} and deterministic from its own properties: a property the caller
did not set is taken from the scene settings (``scene.imos``) at the first run and stored on
the operator, so Adjust Last Operation (F9) re-runs with exactly those values (e.g. a new seed
gives an undoable variation). ``imos`` is imported inside execute() only. Every failure is
reported once with ``self.report({'ERROR'}, message)`` and returns {'CANCELLED'}.
"""
import inspect
import os

import bpy
import numpy as np
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty,
                       IntProperty, StringProperty)
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import bake, export, rig
from .properties import add_imos_path, intent_items, object_items

NO_SYNTHESIS = "synthesis is not available in this build"


# --- helpers (no UI) ---------------------------------------------------------------------------

def _import_imos():
    add_imos_path()
    try:
        import imos
    except ImportError as e:
        raise RuntimeError(f"the imos Python package is not importable ({e}); build it and set "
                           "the add-on preference 'imos Python Directory' to <build>/python "
                           "(see docs/blender.md)") from None
    return imos


def _resolve_path(path):
    return os.path.abspath(bpy.path.abspath(path)) if path else ""


def _load_body(imos, body_path):
    path = _resolve_path(body_path)
    if path and not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: body model file not found")
    return (imos.BodyModel.load(path) if path else imos.BodyModel.load()), path


def _fill_from_scene(op, context, fields):
    settings = context.scene.imos
    for name in fields:
        if not op.properties.is_property_set(name):
            value = getattr(settings, name)
            setattr(op, name, tuple(value) if name == "betas" else value)


def _call_supported(fn, *args, **kwargs):
    """Call fn with the keyword arguments its signature accepts (all, if it has **kwargs or
    no introspectable signature, as for pybind11 functions)."""
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return fn(*args, **kwargs)
    if any(p.kind == p.VAR_KEYWORD for p in params.values()):
        return fn(*args, **kwargs)
    return fn(*args, **{k: v for k, v in kwargs.items() if k in params})


def _rig_for(context, body, body_path, betas):
    """The active imos rig if it was built from the same body and betas, else a new rig."""
    betas = np.asarray(betas, dtype=np.float64).ravel()[:10]
    arm = rig.find_rig(context.view_layer.objects.active)
    if arm is not None and arm.get("imos_body", "") == body_path:
        old = np.asarray(arm.get("imos_betas", []), dtype=np.float64)
        if old.shape == betas.shape and np.allclose(old, betas, atol=1e-6):
            return arm
    arm, _mesh = rig.build_rig(body, betas=betas, name="IMoS")
    arm["imos_body"] = body_path
    return arm


def _prop_for(context, imos, name):
    """The scene object standing for catalog object ``name``, created on first use.

    With ``imos.object_mesh(name)`` (vertices (V,3) Y-up metres, faces (F,3)) it is that mesh
    converted to Z-up; otherwise a 6 cm placeholder cube, flagged ``imos_placeholder``.
    """
    if not name:
        return None
    for obj in context.scene.objects:
        if obj.get("imos_object") == name:
            return obj
    from . import coords
    mesh_fn = getattr(imos, "object_mesh", None)
    if mesh_fn is not None:
        m = mesh_fn(name)
        verts, faces = (m if isinstance(m, tuple) else (m.vertices, m.faces))
        verts = coords.yup_to_zup(np.asarray(verts, dtype=np.float64))
        faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        placeholder = False
    else:
        h = 0.03
        verts = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)])
        faces = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6],
                          [0, 2, 6, 4], [1, 5, 7, 3]])
        placeholder = True
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts.tolist(), [], faces.tolist())
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    context.collection.objects.link(obj)
    obj["imos_object"] = name
    obj["imos_placeholder"] = placeholder
    return obj


def _set_labels(motion, intent=None, object_name=None, seed=None):
    """Fill empty labels of a Motion (plain attributes) so the Action gets a useful name."""
    for attr, value in (("intent", intent), ("object_name", object_name), ("seed", seed)):
        if value is not None and not getattr(motion, attr, None):
            try:
                setattr(motion, attr, value)
            except (AttributeError, TypeError):
                pass


def _load_motion(imos, path):
    path = _resolve_path(path)
    if not path:
        raise ValueError("no motion file given")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: motion file not found")
    load = getattr(imos.Motion, "load", None)
    if load is not None:
        return load(path)
    # The contract's plain-array .npz, read directly when the package has no Motion.load.
    with np.load(path, allow_pickle=False) as z:
        d = {k: z[k] for k in z.files}
    for key in ("poses", "transl", "fps"):
        if key not in d:
            raise KeyError(f"{path}: missing key '{key}'")
    kw = {k: d[k] for k in ("poses", "transl", "betas", "object_rotation",
                            "object_translation", "contact") if k in d}
    kw["fps"] = float(d["fps"])
    for k in ("intent", "object_name"):
        if k in d:
            kw[k] = str(d[k])
    if "seed" in d:
        kw["seed"] = int(d["seed"])
    return imos.Motion(**kw)


def _message(e):
    text = str(e) or type(e).__name__
    return text.strip("'\"") if isinstance(e, KeyError) else text


# --- operators ---------------------------------------------------------------------------------

class IMOS_OT_synthesize(bpy.types.Operator):
    """Synthesize a motion for the intent and object, bake it into a new Action"""
    bl_idname = "imos.synthesize"
    bl_label = "Synthesize Motion"
    bl_options = {'REGISTER', 'UNDO'}

    intent: EnumProperty(name="Intent", items=intent_items)
    object: EnumProperty(name="Object", items=object_items)
    seed: IntProperty(name="Seed", default=0, min=0)
    samples: IntProperty(name="Samples", default=1, min=1, max=16)
    fps: FloatProperty(name="FPS", default=30.0, min=1.0, max=240.0)
    seconds: FloatProperty(name="Seconds", default=0.0, min=0.0, max=60.0)
    frame_start: IntProperty(name="Start Frame", default=0)
    betas: FloatVectorProperty(name="Betas", size=10, default=(0.0,) * 10, min=-10.0, max=10.0)
    body_path: StringProperty(name="Body Model", subtype='FILE_PATH', default="")
    use_object: BoolProperty(name="Animate Object", default=True)

    FIELDS = ("intent", "object", "seed", "samples", "fps", "seconds", "frame_start", "betas",
              "body_path", "use_object")

    def execute(self, context):
        _fill_from_scene(self, context, self.FIELDS)
        try:
            imos = _import_imos()
            if not hasattr(imos, "synthesize"):
                self.report({'ERROR'}, NO_SYNTHESIS)
                return {'CANCELLED'}
            body, body_path = _load_body(imos, self.body_path)
            betas = np.asarray(self.betas, dtype=np.float32)
            arm = None
            names = []
            for k in range(self.samples):
                seed = self.seed + k
                motion = _call_supported(imos.synthesize, self.intent, self.object, seed=seed,
                                         fps=float(self.fps), seconds=float(self.seconds),
                                         betas=betas, body=body)
                _set_labels(motion, self.intent, self.object, seed)
                if arm is None:
                    arm = _rig_for(context, body, body_path, getattr(motion, "betas", betas))
                prop = (_prop_for(context, imos, getattr(motion, "object_name", self.object))
                        if self.use_object else None)
                action = bake.bake_motion(arm, motion, prop, frame_start=self.frame_start)
                names.append(action.name)
        except Exception as e:  # report once, no traceback in the UI
            self.report({'ERROR'}, _message(e))
            return {'CANCELLED'}
        _activate(context, arm)
        self.report({'INFO'}, "IMoS: baked " + ", ".join(names))
        return {'FINISHED'}


class IMOS_OT_import_motion(bpy.types.Operator, ImportHelper):
    """Load an imos motion .npz onto an IMoS rig as a new Action"""
    bl_idname = "imos.import_motion"
    bl_label = "Import Motion"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".npz"
    filter_glob: StringProperty(default="*.npz", options={'HIDDEN'})
    body_path: StringProperty(name="Body Model", subtype='FILE_PATH', default="")
    frame_start: IntProperty(name="Start Frame", default=0)
    use_object: BoolProperty(name="Animate Object", default=True)

    FIELDS = ("body_path", "frame_start", "use_object")

    def execute(self, context):
        _fill_from_scene(self, context, self.FIELDS)
        try:
            imos = _import_imos()
            motion = _load_motion(imos, self.filepath)
            body, body_path = _load_body(imos, self.body_path)
            arm = _rig_for(context, body, body_path, getattr(motion, "betas", np.zeros(10)))
            prop = (_prop_for(context, imos, getattr(motion, "object_name", ""))
                    if self.use_object else None)
            action = bake.bake_motion(arm, motion, prop, frame_start=self.frame_start)
        except Exception as e:
            self.report({'ERROR'}, _message(e))
            return {'CANCELLED'}
        _activate(context, arm)
        self.report({'INFO'}, f"IMoS: imported {os.path.basename(self.filepath)} as "
                              f"{action.name}")
        return {'FINISHED'}


class IMOS_OT_export_gltf(bpy.types.Operator, ExportHelper):
    """Export the IMoS rig, its animation and the held object to glTF (.glb or .gltf)"""
    bl_idname = "imos.export_gltf"
    bl_label = "Export glTF"
    bl_options = {'REGISTER', 'UNDO'}

    filename_ext = ".glb"
    check_extension = None          # accept .gltf too
    filter_glob: StringProperty(default="*.glb;*.gltf", options={'HIDDEN'})
    include_object: BoolProperty(name="Include Object", default=True,
                                 description="Export the animated held object too")

    def invoke(self, context, event):
        if not self.filepath:
            self.filepath = _resolve_path(context.scene.imos.export_path) or "imos.glb"
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        try:
            if not self.filepath:
                self.filepath = _resolve_path(context.scene.imos.export_path)
            arm = rig.find_rig(context.view_layer.objects.active)
            if arm is None:
                arm = next((o for o in context.scene.objects
                            if o.type == 'ARMATURE' and o.get("imos_rig")), None)
            if arm is None:
                raise RuntimeError("no IMoS rig in the scene: synthesize or import a motion "
                                   "first")
            extra = []
            prop_name = arm.get("imos_prop")
            if self.include_object and prop_name and prop_name in bpy.data.objects:
                extra.append(bpy.data.objects[prop_name])
            path = export.export_gltf(self.filepath, arm, extra)
        except Exception as e:
            self.report({'ERROR'}, _message(e))
            return {'CANCELLED'}
        self.report({'INFO'}, f"IMoS: wrote {path}")
        return {'FINISHED'}


def _activate(context, obj):
    if obj is None:
        return
    for o in context.view_layer.objects:
        o.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj


classes = (IMOS_OT_synthesize, IMOS_OT_import_motion, IMOS_OT_export_gltf)
