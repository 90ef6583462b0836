"""imos: intent-driven full-body motion synthesis for human-object interaction.

The documented Python API over the native core ``imos._core``::

    import imos
    body = imos.BodyModel.load()                 # default body; .load(path) for an SMPL-X file
    out = body.forward(poses, transl, betas)     # out.vertices (F,V,3), out.joints (F,55,3)
    m = imos.Motion.load("x.npz"); m.save("y.npz")
    imos.export_gltf(m, "x.glb")                 # skinned, animated binary glTF (docs/gltf.md)
    imos.intents(); imos.objects(); imos.objects_for("drink")
    m = imos.synthesize("drink", "cup", seed=0, fps=30)   # -> imos.Motion
"""
from . import _core
from ._core import IoError, rotation
from .body import JOINT_NAMES, NUM_BETAS, NUM_JOINTS, BodyModel, BodyOutput
from .gltf import export_gltf
from .motion import Motion
from .synth import synthesize, synthesizer
from .objects import (MeshQuery, ObjectInfo, add_object, find_object, intents, object_mesh, objects,
                      objects_for, supports, user_objects_dir)

__version__ = _core.__version__
__all__ = ["BodyModel", "BodyOutput", "IoError", "JOINT_NAMES", "MeshQuery", "Motion", "NUM_BETAS",
           "NUM_JOINTS", "ObjectInfo", "add_object", "export_gltf", "find_object", "intents", "object_mesh",
           "objects", "objects_for", "rotation", "supports", "synthesize", "synthesizer", "user_objects_dir"]
