"""pandas and python3-zstandard read msp's compressed run logs (issue 26, docs/report.md "The log").

A run's log.jsonl.zst is a concatenation of zstd frames (one per 32 KiB of
lines and per checkpoint); RFC 8878 says concatenated frames decode to the
concatenated text, and pandas' zstd support (python3-zstandard) reads it as
one JSON Lines file. These tests run the build's msp (MSP_BINARY) twice with
the same seed, once per log format, and hold every reader against the plain
text.
"""

import io
import os
import shutil
import subprocess

import pytest

pd = pytest.importorskip("pandas", reason="python3-pandas (bash scripts/install-deps.sh)")
zstandard = pytest.importorskip("zstandard", reason="python3-zstandard (bash scripts/install-deps.sh)")

MSP = os.environ.get("MSP_BINARY", "")
pytestmark = pytest.mark.skipif(not MSP or not os.path.exists(MSP), reason="MSP_BINARY names no built msp")

# Small enough for CI, long enough for several frames (a checkpoint every
# two updates ends a frame) and for exploration lines of self-play.
KEYS = [
    "env=mazebase-lightkey",
    "setting=selfplay",
    "target_episodes=480",
    "batch_size=16",
    "checkpoint_every=2",
    "network.features=8",
    "seed=3",
]


def train(out, log_format):
    cmd = [MSP, "train", "-q", "--out", str(out)]
    for kv in KEYS + [f"log.format={log_format}"]:
        cmd += ["--set", kv]
    subprocess.run(cmd, check=True, capture_output=True)
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("logs")
    return train(root / "zst", "jsonl.zst"), train(root / "plain", "jsonl")


def frame_count(data):
    """Frames of a file of concatenated zstd frames, walked by their headers."""
    n, pos = 0, 0
    while pos < len(data):
        params = zstandard.get_frame_parameters(data[pos:])
        size = zstandard.frame_content_size(data[pos:])
        assert size > 0 and params.has_checksum
        # the compressed size: decompress this frame alone and see what is left
        dobj = zstandard.ZstdDecompressor().decompressobj()
        dobj.decompress(data[pos:])
        pos = len(data) - len(dobj.unused_data)
        n += 1
    return n


@pytest.mark.parametrize("name", ["log.jsonl", "exploration.jsonl"])
def test_frames_decode_to_the_plain_text(runs, name):
    zst, plain = runs
    data = (zst / (name + ".zst")).read_bytes()
    assert not (zst / name).exists()
    assert frame_count(data) >= 2
    text = zstandard.ZstdDecompressor().stream_reader(io.BytesIO(data), read_across_frames=True).read()
    assert text == (plain / name).read_bytes()


@pytest.mark.parametrize("name", ["log.jsonl", "exploration.jsonl"])
def test_pandas_reads_the_compressed_log_as_the_plain_one(runs, name):
    zst, plain = runs
    a = pd.read_json(zst / (name + ".zst"), lines=True)
    b = pd.read_json(plain / name, lines=True)
    assert len(a) > 10
    pd.testing.assert_frame_equal(a, b)
    if name == "log.jsonl":
        target = a[a["kind"] == "target"]
        assert target["episode"].is_monotonic_increasing
        assert target["episode"].iloc[-1] == 480


def test_precise_float_reads_every_reward_exactly(runs):
    # docs/report.md: with precise_float=True pandas parses each number as
    # Python's json does (the shortest repr msp writes round-trips exactly).
    import json

    zst, plain = runs
    exact = [json.loads(l)["reward"] for l in (plain / "log.jsonl").read_text().splitlines()
             if l.startswith('{"kind":"target"')]
    log = pd.read_json(zst / "log.jsonl.zst", lines=True, precise_float=True)
    assert log[log["kind"] == "target"]["reward"].tolist() == exact


def test_pandas_reads_a_log_compressed_by_the_zstd_tool(runs, tmp_path):
    zstd = shutil.which("zstd")
    if zstd is None:
        pytest.skip("the zstd command line (bash scripts/install-deps.sh)")
    _, plain = runs
    out = tmp_path / "log.jsonl.zst"
    subprocess.run([zstd, "-q", "-19", str(plain / "log.jsonl"), "-o", str(out)], check=True)
    pd.testing.assert_frame_equal(pd.read_json(out, lines=True), pd.read_json(plain / "log.jsonl", lines=True))


def test_msp_log_cat_is_the_plain_text(runs):
    zst, plain = runs
    text = subprocess.run([MSP, "log", "cat", str(zst)], check=True, capture_output=True).stdout
    assert text == (plain / "log.jsonl").read_bytes()


def test_a_torn_final_frame_is_named_by_msp_log_check_and_left_out_by_msp_log_cat(runs, tmp_path):
    zst, plain = runs
    run = tmp_path / "torn"
    shutil.copytree(zst, run)
    log = run / "log.jsonl.zst"
    data = log.read_bytes()
    log.write_bytes(data[:-7])
    check = subprocess.run([MSP, "log", "check", str(run)], capture_output=True, text=True)
    assert check.returncode == 1, check.stdout + check.stderr
    assert "torn" in check.stdout
    # msp log cat gives the text of the complete frames: a prefix of the plain log, in whole lines
    text = subprocess.run([MSP, "log", "cat", str(run)], capture_output=True).stdout
    full = (plain / "log.jsonl").read_bytes()
    assert full.startswith(text) and len(text) < len(full) and text.endswith(b"\n")


def test_folder_keeps_its_format_on_resume_with_another_log_format(runs, tmp_path):
    # log.* is not part of a run's identity: resuming a finished compressed
    # run with log.format=jsonl is accepted and changes nothing, not even the
    # format its config.toml records (the folder keeps its format).
    zst, _ = runs
    run = tmp_path / "again"
    shutil.copytree(zst, run)
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file() and p.name != "timing.jsonl"}
    cmd = [MSP, "train", "-q", "--out", str(run)]
    for kv in KEYS + ["log.format=jsonl"]:
        cmd += ["--set", kv]
    subprocess.run(cmd, check=True, capture_output=True)
    after = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file() and p.name != "timing.jsonl"}
    assert after == before
    assert not (run / "log.jsonl").exists()

