"""glTF export: ``imos.export_gltf(motion, "x.glb")`` writes a skinned, animated binary glTF.

The file (core/io/gltf_export.h, docs/gltf.md): the body mesh shaped by ``motion.betas``, skinned
to the 55 SMPL-X joints under a ``root`` node, one animation ``<intent>_<object>`` with a rotation
channel per joint and the pelvis translation, and the held object as its own animated node.
"""
from __future__ import annotations

import os
import threading

import numpy as np

from . import _core
from .body import BodyModel
from .motion import Motion

__all__ = ["export_gltf"]


_lock = threading.Lock()
_default_body = None


def _body(body) -> "_core.BodyModel":
    global _default_body
    if body is None:
        with _lock:
            if _default_body is None:
                _default_body = BodyModel.load()
            return _default_body._native
    if isinstance(body, BodyModel):
        return body._native
    return BodyModel.load(body)._native


def _object_mesh(motion: Motion, object_mesh):
    """(V, F) of the object to export, or (None, None)."""
    if object_mesh is None or object_mesh is False:
        return None, None
    if object_mesh is True:
        if not motion.object_name:
            return None, None  # a motion without an object
        return _core.object_mesh_for_export(motion.object_name)  # ValueError naming an unknown object
    V, F = object_mesh
    return (np.ascontiguousarray(V, dtype=np.float32).reshape(-1, 3),
            np.ascontiguousarray(F, dtype=np.int32).reshape(-1, 3))


def export_gltf(motion: Motion, path: str | os.PathLike, body=None, object_mesh=True) -> None:
    """Write ``motion`` as a binary glTF 2.0 file (``.glb``), atomically.

    Parameters
    ----------
    motion : imos.Motion
        poses (F, 55, 3) local axis-angle, transl (F, 3) metres, betas (10,), fps, intent,
        object_name, object_rotation (F, 3, 3), object_translation (F, 3).
    path : str or PathLike
        The ``.glb`` to write; written to a temporary file beside it, then renamed.
    body : imos.BodyModel, path of an SMPL-X ``.npz``, or None for the default body.
    object_mesh : True, False/None, or (V, F)
        True: the catalog mesh of ``motion.object_name`` (no object when the name is empty);
        (V, F): V (#V, 3) float32 metres in the object frame, F (#F, 3) int32; False/None: no
        object node.

    Raises
    ------
    ValueError
        ``motion.object_name`` is not in the catalog (with object_mesh=True).
    imos.IoError
        An invalid motion (naming the file and the key, e.g. ``x.glb: key 'poses': contains NaN
        or inf``), a body model that does not fit, a bad object mesh, or a path that cannot be
        written. No file is left behind.

    The GIL is released while the file is built and written.
    """
    path = os.fspath(path)
    native_body = _body(body)
    V, F = _object_mesh(motion, object_mesh)
    poses = np.ascontiguousarray(motion.poses, dtype=np.float32)
    frames = poses.shape[0] if poses.ndim >= 1 else 0
    _core.export_gltf(
        path, native_body,
        poses=poses.reshape(frames, -1) if poses.size else np.zeros((0, 165), np.float32),
        transl=np.ascontiguousarray(motion.transl, dtype=np.float32).reshape(-1, 3),
        betas=np.ascontiguousarray(motion.betas, dtype=np.float32).reshape(-1),
        fps=float(motion.fps), intent=str(motion.intent), object_name=str(motion.object_name),
        object_rotation=np.ascontiguousarray(motion.object_rotation, dtype=np.float32).reshape(-1, 9),
        object_translation=np.ascontiguousarray(motion.object_translation, dtype=np.float32).reshape(-1, 3),
        seed=int(motion.seed), object_V=V, object_F=F)
