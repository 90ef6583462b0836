"""Shared helpers for the add-on tests (imported by the test modules)."""
import os
import sys

import numpy as np

from imos_blender import coords

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tests", "gltf"))
from gltf_files import VALIDATOR, accessor, read_glb, run_three_smoke, run_validator  # noqa: E402,F401


def random_motion(imos, frames=5, seed=0, rot_scale=0.5, transl=True, betas=None,
                  intent="drink", object_name="cup"):
    """An imos.Motion with random local rotations (|angle| up to ~rot_scale*sqrt(3) rad),
    a random walk of the pelvis and a moving object."""
    rng = np.random.default_rng(seed)
    poses = rng.uniform(-rot_scale, rot_scale, size=(frames, 55, 3)).astype(np.float32)
    tr = (np.cumsum(rng.normal(scale=0.05, size=(frames, 3)), axis=0)
          + np.array([0.3, 0.9, -0.2])) if transl else np.zeros((frames, 3))
    ang = rng.uniform(-np.pi, np.pi, size=(frames, 3))
    obj_R = np.stack([rodrigues(a) for a in ang]).astype(np.float32)
    obj_t = rng.normal(scale=0.3, size=(frames, 3)).astype(np.float32)
    b = np.zeros(10, np.float32) if betas is None else np.asarray(betas, np.float32)
    return imos.Motion(poses=poses, transl=tr.astype(np.float32), betas=b, fps=30.0,
                       intent=intent, object_name=object_name, object_rotation=obj_R,
                       object_translation=obj_t,
                       contact=np.zeros((frames, 2), np.uint8), seed=seed)


def rodrigues(r):
    r = np.asarray(r, dtype=np.float64)
    t = np.linalg.norm(r)
    if t < 1e-12:
        return np.eye(3)
    k = r / t
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


def posed_joints_yup(arm_obj, names=coords.SMPLX_JOINT_NAMES):
    """World positions of the pose-bone heads, converted back to SMPL-X Y-up, (55,3)."""
    mw = np.array(arm_obj.matrix_world)
    heads = np.array([tuple(arm_obj.pose.bones[n].head) for n in names])
    world = heads @ mw[:3, :3].T + mw[:3, 3]
    return coords.zup_to_yup(world)


def evaluated_vertices_yup(context, mesh_obj):
    """The deformed (Armature modifier + shape keys) vertices, world space, Y-up, (V,3)."""
    dg = context.evaluated_depsgraph_get()
    ev = mesh_obj.evaluated_get(dg)
    me = ev.to_mesh()
    try:
        co = np.empty(3 * len(me.vertices), dtype=np.float32)
        me.vertices.foreach_get("co", co)
    finally:
        ev.to_mesh_clear()
    co = co.reshape(-1, 3).astype(np.float64)
    mw = np.array(mesh_obj.matrix_world)
    return coords.zup_to_yup(co @ mw[:3, :3].T + mw[:3, 3])
