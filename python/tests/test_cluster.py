"""Sharded sweeps on a scheduler: the manifests parse, the script parses, the example merges."""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLUSTER = ROOT / "examples" / "cluster"


def binary():
    for p in [ROOT / "target" / "debug" / "surge", ROOT / "target" / "release" / "surge", shutil.which("surge")]:
        if p and os.path.exists(p):
            return str(p)
    pytest.skip("the surge binary is not built")


def test_kubernetes_manifests_are_an_indexed_job_and_a_merge():
    yaml = pytest.importorskip("yaml")
    docs = list(yaml.safe_load_all((CLUSTER / "k8s_sweep_job.yaml").read_text()))
    assert [d["kind"] for d in docs] == ["Job", "Job"]
    sweep, merge = docs
    spec = sweep["spec"]
    assert spec["completionMode"] == "Indexed"
    n = spec["completions"]
    args = " ".join(spec["template"]["spec"]["containers"][0]["args"])
    assert f"/{n}" in args and "JOB_COMPLETION_INDEX" in args and "--shard" in args
    assert "surge sweep merge" in " ".join(merge["spec"]["template"]["spec"]["containers"][0]["command"])


def test_slurm_script_parses_and_shards_by_array_index():
    subprocess.run(["bash", "-n", str(CLUSTER / "slurm_sweep.sh")], check=True)
    text = (CLUSTER / "slurm_sweep.sh").read_text()
    assert '--shard "$k/$n"' in text and "SLURM_ARRAY_TASK_ID" in text and "afterok" in text


def test_concurrent_futures_example_merges_to_the_single_run(tmp_path):
    exe = binary()
    sweep = str(ROOT / "examples" / "scenarios" / "sweep_gamma.toml")
    single = tmp_path / "single.csv"
    subprocess.run([exe, "sweep", sweep, "--csv", str(single)], check=True, capture_output=True)
    merged = tmp_path / "merged.csv"
    subprocess.run([sys.executable, str(CLUSTER / "shards.py"), sweep, "4", str(merged), exe], check=True, capture_output=True)
    assert merged.read_bytes() == single.read_bytes()
