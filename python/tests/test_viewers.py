"""The Python module's recording (`mpao.record`) opened by path in every viewer the Rust viewer
test installed (tests/it/viewers.rs: 0.36.3, 0.41.0 and the newest rerun-sdk, as venvs under
target/tmp), with the same check (tests/oracles/viewer_check.py): shown, no warning, no view
problem, not blank. `.ci/run` runs the Rust tests first; without those viewers this test fails
and says so."""

import json
import os
import subprocess
from pathlib import Path

import mpao

ROOT = Path(__file__).resolve().parents[2]
VIEWERS = sorted((ROOT / "target" / "tmp").glob("rerun-sdk-*"))
ICD = sorted(Path("/usr/share/vulkan/icd.d").glob("lvp_icd*.json"))


def test_the_modules_recording_opens_in_every_viewer(tmp_path):
    assert len(VIEWERS) >= 3, "run tests/it/viewers.rs first (cargo test --release --test it viewers): it installs the viewers"
    assert ICD, "Mesa's software Vulkan driver is missing (Debian: mesa-vulkan-drivers)"
    _, mesh, path = mpao.Dataset(ROOT / "assets" / "dataset").objects("test")[1]
    rec = tmp_path / "module.rrd"
    mpao.record(mpao.Scene(mesh), mpao.Object(path), str(rec), scorer="onnx")
    for venv in VIEWERS:
        env = dict(os.environ, PATH=f"{venv / 'bin'}:{os.environ['PATH']}", VK_ICD_FILENAMES=str(ICD[0]),
                   XDG_RUNTIME_DIR=str(tmp_path), RUST_LOG="warn")
        p = subprocess.run([str(venv / "bin" / "python"), str(ROOT / "tests" / "oracles" / "viewer_check.py"),
                            str(tmp_path / venv.name), str(rec)], capture_output=True, text=True, env=env, timeout=600)
        reports = [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
        assert p.returncode == 0 and len(reports) == 1, p.stderr[-2000:]
        assert reports[0]["problems"] == [], (venv.name, reports[0])
