"""Project rules that a grep can check: libtorch stays in the learning stages, and out of the
`imos` executable and the Python module (its start-up alone costs ~0.65 s: docs/model.md)."""
import os
import pathlib
import re
import subprocess

import imos

ROOT = pathlib.Path(__file__).resolve().parents[2]
TORCH_FREE = ["math", "io", "body", "objects", "data", "text", "fit", "net", "synth", "cli"]


def test_torch_stays_in_learning_stages():
    offenders = []
    for stage in TORCH_FREE:
        for f in (ROOT / "core" / stage).rglob("*"):
            if f.suffix in (".h", ".cpp") and re.search(r"#include\s*[<\"](torch|ATen|c10)/", f.read_text()):
                offenders.append(str(f.relative_to(ROOT)))
    assert not offenders, f"libtorch included outside model/train/eval/baselines: {offenders}"


def test_the_cli_and_the_python_module_start_without_libtorch():
    for binary in (os.environ.get("IMOS_BIN", str(ROOT / "build" / "bin" / "imos")), imos._core.__file__):
        libs = subprocess.run(["ldd", binary], capture_output=True, text=True, check=True).stdout
        assert "libtorch" not in libs and "libc10" not in libs, f"{binary} links libtorch:\n{libs}"
