"""The run manifest: code, libraries and machine, as JSON and as text."""

import json
import os
import platform
import subprocess
from importlib.metadata import version
from pathlib import Path

import adagrasp_drake
from adagrasp_drake import manifest

ROOT = Path(__file__).resolve().parents[1]


def test_the_manifest_names_the_code_libraries_and_machine_as_plain_json():
    m = manifest.run_manifest({"digest": "abc", "scenario": "123"})
    assert json.loads(json.dumps(m)) == m
    assert m["package"] == {"name": "adagrasp-drake", "version": adagrasp_drake.__version__}
    assert m["python"] == platform.python_version()
    for name in ("drake", "numpy", "scipy"):
        assert m[name] == version(name)
    assert m["cpu"]["count"] == os.cpu_count() and m["cpu"]["model"]
    assert m["platform"] == platform.platform()
    assert isinstance(m["numpy_simd"], list)
    assert m["identity"] == {"digest": "abc", "scenario": "123"}
    assert "identity" not in manifest.run_manifest()


def test_a_manifest_from_a_checkout_names_its_commit_and_whether_it_is_dirty():
    git = manifest.run_manifest()["git"]
    package = Path(adagrasp_drake.__file__).resolve().parent
    if package.parent != ROOT or not (ROOT / ".git").exists():
        assert git is None  # an installed package belongs to no checkout
        return
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout.strip()
    status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.strip()
    assert git == {"commit": head, "dirty": bool(status)}


def test_describe_gives_the_version_libraries_machine_and_identity_in_four_lines():
    m = manifest.run_manifest({"digest": "d1", "campaign": "c1"})
    m["git"] = {"commit": "0123456789abcdef", "dirty": True}
    lines = manifest.describe(m)
    assert len(lines) == 4
    assert "commit 0123456789ab with uncommitted changes" in lines[0]
    assert f"drake {m['drake']}" in lines[1] and f"numpy {m['numpy']}" in lines[1]
    assert m["cpu"]["model"] in lines[2]
    assert lines[3] == "identity d1 (campaign c1)"


def test_describe_gives_how_a_campaign_run_was_started():
    m = manifest.run_manifest({"digest": "d1", "campaign": "c1"})
    m["execution"] = {"backend": "local", "workers": 2,
                      "command": "adagrasp campaign c.yaml --store s.sqlite --workers 2"}
    lines = manifest.describe(m)
    assert lines[3] == ("local backend, 2 workers: "
                        "`adagrasp campaign c.yaml --store s.sqlite --workers 2`")
    assert lines[4] == "identity d1 (campaign c1)"
