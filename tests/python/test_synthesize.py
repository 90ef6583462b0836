"""Synthesis with the shipped default model: `imos.synthesize` and `imos synthesize`.

What a user relies on: a Motion with the documented shapes and labels, reproducible per seed,
K samples = K consecutive seeds, the object in the hand, a drink that brings the cup to the head,
clear errors (ValueError / imos.IoError from Python; one line, exit 1, no file from the CLI).
"""
import pathlib
import subprocess

import numpy as np
import pytest

import imos

ROOT = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_MODEL = ROOT / "assets" / "models" / "imos_default.npz"


def test_the_default_model_ships_and_knows_the_whole_vocabulary():
    assert DEFAULT_MODEL.exists(), "assets/models/imos_default.npz is part of the product"
    assert DEFAULT_MODEL.stat().st_size <= 25 * 2**20
    s = imos.synthesizer()
    assert set(imos.intents()) <= set(s.intents)
    assert {o.name for o in imos.objects()} >= {"cup", "camera", "hammer"}


def test_synthesize_returns_a_motion_with_labels_and_rate():
    m = imos.synthesize("drink", "cup", seed=0, fps=30)
    assert isinstance(m, imos.Motion)
    F = m.num_frames
    assert F > 30 and m.poses.shape == (F, 55, 3) and m.transl.shape == (F, 3)
    assert m.object_rotation.shape == (F, 3, 3) and m.contact.shape == (F, 2)
    assert (m.intent, m.object_name, m.seed, m.fps) == ("drink", "cup", 0, 30.0)
    assert m.contact.any(axis=1).all(), "the object is held throughout"
    R = m.object_rotation
    assert np.allclose(R @ R.transpose(0, 2, 1), np.eye(3), atol=1e-4)


def test_seeds_reproduce_and_samples_are_consecutive_seeds():
    a = imos.synthesize("pass", "mug", seed=4)
    b = imos.synthesize("pass", "mug", seed=4)
    assert np.array_equal(a.poses, b.poses)
    ms = imos.synthesize("pass", "mug", seed=4, samples=3)
    assert [m.seed for m in ms] == [4, 5, 6]
    assert np.allclose(ms[0].poses, a.poses, atol=1e-4)
    assert ms[1].poses.shape != ms[0].poses.shape or not np.allclose(ms[1].poses, ms[0].poses, atol=1e-3)


def test_betas_shape_the_body_and_seconds_retime():
    betas = np.zeros(10, np.float32)
    betas[0] = 1.5
    m = imos.synthesize("lift", "hammer", seed=1, fps=25, seconds=2.0, betas=betas)
    assert m.num_frames == 51
    assert np.allclose(m.betas, betas)


def test_drinking_brings_the_cup_to_the_head():
    body = imos.BodyModel.load()
    closest = []
    for seed in range(4):
        m = imos.synthesize("drink", "cup", seed=seed)
        J = body.forward(m.poses, m.transl, m.betas, vertices=False).joints
        head = J[:, imos.JOINT_NAMES.index("head")]
        closest.append(np.linalg.norm(m.object_translation - head, axis=1).min())
    # The cup starts on the table, ~0.7 m from the head; drinking brings it within reach of the mouth.
    assert np.median(closest) < 0.25, closest


def test_bad_requests_raise_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="dance"):
        imos.synthesize("dance", "cup")
    with pytest.raises(ValueError, match="saxophone"):
        imos.synthesize("drink", "saxophone")
    with pytest.raises(ValueError, match="does not support"):
        imos.synthesize("takepicture", "cup")
    with pytest.raises(ValueError, match="betas"):
        imos.synthesize("drink", "cup", betas=[0.0] * 3)
    with pytest.raises(imos.IoError, match="nope.npz"):
        imos.synthesize("drink", "cup", model=tmp_path / "nope.npz")


def test_cli_writes_npz_and_glb(tmp_path, imos_bin):
    out = tmp_path / "drink.npz"
    r = subprocess.run([imos_bin, "synthesize", "--intent", "drink", "--object", "cup", "--seed", "2",
                        "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    m = imos.Motion.load(out)
    assert (m.intent, m.object_name, m.seed) == ("drink", "cup", 2)
    assert np.array_equal(m.poses, imos.synthesize("drink", "cup", seed=2).poses)
    glb = tmp_path / "cam.glb"
    r = subprocess.run([imos_bin, "synthesize", "--intent", "takepicture", "--object", "camera", "--samples", "2",
                        "--out", str(glb)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for seed in (0, 1):
        data = (tmp_path / f"cam_s{seed}.glb").read_bytes()
        assert data[:4] == b"glTF"


@pytest.mark.parametrize("args, words", [
    (["--intent", "dance", "--object", "cup"], "dance"),
    (["--intent", "drink", "--object", "saxophone"], "saxophone"),
    (["--intent", "takepicture", "--object", "cup"], "does not support"),
    (["--intent", "drink", "--object", "cup", "--betas", "1,2,3"], "--betas"),
    (["--intent", "drink", "--object", "cup", "--model", "/nonexistent/m.npz"], "/nonexistent/m.npz"),
])
def test_cli_bad_input_is_one_line_and_no_file(tmp_path, imos_bin, args, words):
    out = tmp_path / "x.glb"
    r = subprocess.run([imos_bin, "synthesize", *args, "--out", str(out)], capture_output=True, text=True)
    assert r.returncode != 0
    assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_cli_corrupt_checkpoint(tmp_path, imos_bin):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(DEFAULT_MODEL.read_bytes()[:100000])
    out = tmp_path / "x.npz"
    r = subprocess.run([imos_bin, "synthesize", "--intent", "drink", "--object", "cup", "--model", str(bad),
                        "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 1 and str(bad) in r.stderr, r.stderr
    assert not out.exists()
