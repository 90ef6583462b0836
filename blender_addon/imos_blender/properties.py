"""Scene settings of the add-on: ``bpy.types.Scene.imos`` (an IMOS_PG_settings).

The intent and object lists come from the core (``imos.intents()`` / ``imos.objects()``) the
first time a list is needed, and fall back to the IMoS / GRAB vocabulary when the core is not
importable or has no vocabulary yet. Enum identifiers are the core's strings, so the value can
be passed to ``imos.synthesize`` unchanged.
"""
import bpy
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty,
                       IntProperty, StringProperty)

# IMoS's intent list (reference/imos-method.md §1.12) without 'lift', which the dataset drops.
FALLBACK_INTENTS = (
    "drink", "pass", "takepicture", "offhand", "brush", "eat", "peel", "see", "wear", "play",
    "clean", "browse", "inspect", "pour", "use", "switchON", "cook", "toast", "staple",
    "squeeze", "set", "open", "chop", "screw", "call", "shake", "fly", "stamp",
)
# The 51 GRAB objects.
FALLBACK_OBJECTS = (
    "cup", "camera", "mug", "apple", "banana", "binoculars", "bowl", "alarmclock", "airplane",
    "cubelarge", "cubemedium", "cubesmall", "cylinderlarge", "cylindermedium", "cylindersmall",
    "doorknob", "duck", "elephant", "eyeglasses", "flashlight", "flute", "fryingpan",
    "gamecontroller", "hammer", "hand", "headphones", "knife", "lightbulb", "mouse", "phone",
    "piggybank", "pyramidlarge", "pyramidmedium", "pyramidsmall", "scissors", "spherelarge",
    "spheremedium", "spheresmall", "stamp", "stanfordbunny", "stapler", "teapot", "toothbrush",
    "toothpaste", "toruslarge", "torusmedium", "torussmall", "train", "waterbottle",
    "watch", "wineglass",
)

# Enum item lists must stay referenced while Blender uses them (dynamic-enum rule).
_ITEMS = {}
ADDON_PACKAGE = __package__


def add_imos_path():
    """Put the preferences' imos directory on sys.path (Debian's Blender ignores PYTHONPATH)."""
    import os
    import sys
    addon = bpy.context.preferences.addons.get(ADDON_PACKAGE)
    path = getattr(addon.preferences, "imos_path", "") if addon else ""
    path = os.path.abspath(bpy.path.abspath(path)) if path else ""
    if path and os.path.isdir(path) and path not in sys.path:
        sys.path.insert(0, path)


def _vocabulary(kind):
    """(names, from_core) for 'intents' or 'objects'."""
    try:
        add_imos_path()
        import imos  # noqa: deferred on purpose: only when a list is first needed
        fn = getattr(imos, kind, None)
        if fn is not None:
            # imos.objects() gives ObjectInfo records; imos.intents() gives names.
            names = [str(getattr(n, "name", n)) for n in fn()]
            if names:
                return names, True
    except Exception:  # the core is optional for drawing the UI
        pass
    return list(FALLBACK_INTENTS if kind == "intents" else FALLBACK_OBJECTS), False


def _items(kind):
    if kind not in _ITEMS:
        names, from_core = _vocabulary(kind)
        src = "" if from_core else " (built-in list; the core provides none)"
        _ITEMS[kind] = [(n, n, f"{kind[:-1].capitalize()} '{n}'{src}", i)
                        for i, n in enumerate(names)]
    return _ITEMS[kind]


def intent_items(self, context):
    return _items("intents")


def object_items(self, context):
    return _items("objects")


def reset_vocabulary():
    """Forget the cached lists (after the core was rebuilt or installed)."""
    _ITEMS.clear()


class IMOS_PG_settings(bpy.types.PropertyGroup):
    """What the IMoS panel edits; the operators read these when their own are not set."""

    intent: EnumProperty(name="Intent", items=intent_items,
                         description="What the character does with the object")
    object: EnumProperty(name="Object", items=object_items,
                         description="The object the character interacts with")
    seed: IntProperty(name="Seed", default=0, min=0,
                      description="Sampling seed: the same intent, object and seed give the "
                                  "same motion")
    samples: IntProperty(name="Samples", default=1, min=1, max=16,
                         description="Variations to generate (seeds seed, seed+1, ...), each "
                                     "its own Action")
    fps: FloatProperty(name="FPS", default=30.0, min=1.0, max=240.0,
                       description="Frames per second of the generated clip; the scene's "
                                   "frame rate is set to it")
    seconds: FloatProperty(name="Seconds", default=0.0, min=0.0, max=60.0, unit='TIME_ABSOLUTE',
                           description="Length of the generated clip (0: the model's own tempo, 3-6 s)")
    frame_start: IntProperty(name="Start Frame", default=0,
                             description="Frame of the first key (0 keeps glTF times at t = 0)")
    betas: FloatVectorProperty(name="Betas", size=10, default=(0.0,) * 10, soft_min=-3.0,
                               soft_max=3.0, min=-10.0, max=10.0,
                               description="SMPL-X body shape coefficients")
    body_path: StringProperty(name="Body Model", subtype='FILE_PATH', default="",
                              description="SMPL-X-format body .npz (empty: the default imos "
                                          "body)")
    use_object: BoolProperty(name="Animate Object", default=True,
                             description="Create and animate the held object beside the body")
    export_path: StringProperty(name="glTF File", subtype='FILE_PATH', default="//imos.glb",
                                description="Where Export glTF writes (.glb or .gltf)")


class IMOS_AP_preferences(bpy.types.AddonPreferences):
    """Edit > Preferences > Add-ons > IMoS Motion."""
    bl_idname = ADDON_PACKAGE

    imos_path: StringProperty(
        name="imos Python Directory", subtype='DIR_PATH', default="",
        description="Directory that contains the imos package (e.g. <build>/python). Leave "
                    "empty when imos is installed where Blender's Python finds it")

    def draw(self, context):
        self.layout.prop(self, "imos_path")
        self.layout.label(text="Blender must run Python 3.11 (Debian's Blender does) to load "
                               "imos._core.")


classes = (IMOS_AP_preferences, IMOS_PG_settings)
