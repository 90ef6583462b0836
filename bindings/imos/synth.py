"""Synthesis: ``imos.synthesize(intent, object_name, seed=0, fps=30)`` -> imos.Motion.

The native Synthesizer (model + body, loaded once) is cached per (model, body) file pair, so
repeated calls pay the checkpoint load once. See core/synth/synthesize.h for the method.
"""
from __future__ import annotations

import os
import threading
from typing import Optional

import numpy as np

from . import _core
from .motion import Motion

_lock = threading.Lock()
_cache: dict = {}


def _path_of(x) -> str:
    if x is None:
        return ""
    if hasattr(x, "path"):  # an imos.BodyModel
        return str(x.path)
    return os.fspath(x)


def synthesizer(model=None, body=None) -> "_core.Synthesizer":
    """The cached native synthesizer for a model file and a body (BodyModel or path; None: defaults)."""
    key = (_path_of(model), _path_of(body))
    with _lock:
        s = _cache.get(key)
        if s is None:
            s = _cache[key] = _core.Synthesizer(key[0], key[1])
        return s


def synthesize(intent: str, object_name: str, seed: int = 0, fps: float = 30.0, seconds: float = 0.0,
               betas=None, body=None, model=None, samples: Optional[int] = None):
    """Synthesize a motion of ``intent`` with ``object_name``.

    seed : int, the sampling seed (also picks the initial state's style); sample k of a call
        with ``samples`` is the motion of seed + k
    fps : output frame rate; seconds : > 0 retimes the motion to that duration (0: the data's tempo)
    betas : (10,) body shape (None: zeros); body : imos.BodyModel or path (None: the default body)
    model : model file path (None: assets/models/imos_default.npz)
    samples : None returns one imos.Motion; an int K returns a list of K motions

    Raises ValueError for an unknown intent or object, an object that does not support the
    intent, or betas of the wrong length; imos.IoError for a missing or corrupt model or body file.
    """
    if betas is not None:
        betas = np.asarray(betas, np.float32).reshape(-1)
        if betas.shape != (10,):
            raise ValueError(f"betas: expected 10 values, got {betas.shape[0]}")
    s = synthesizer(model, body)
    out = s.run(intent, object_name, seed=int(seed), samples=1 if samples is None else int(samples),
                fps=float(fps), seconds=float(seconds), betas=betas)
    motions = [Motion(**d) for d in out]
    return motions[0] if samples is None else motions
