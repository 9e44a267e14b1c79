"""A compressed checkpoint is one zstd frame holding a standard safetensors file (docs/checkpoints.md).

`zstd -d ckpt-N.safetensors.zst` gives a file that any safetensors reader
(PyTorch's `safetensors.torch.load_file` among them) loads. PyTorch is not a
dependency, so this test reads the file by the format's own rules
(https://github.com/huggingface/safetensors, "Format"): an 8-byte
little-endian header size, a JSON header of {name: {dtype, shape,
data_offsets}} plus an optional "__metadata__" of strings, then the tensors'
bytes, each tensor's [begin, end) inside them, in order, with no gap.
"""

import json
import os
import struct
import subprocess

import numpy as np
import pytest

zstandard = pytest.importorskip("zstandard", reason="python3-zstandard (bash scripts/install-deps.sh)")

MSP = os.environ.get("MSP_BINARY", "")
pytestmark = pytest.mark.skipif(not MSP or not os.path.exists(MSP), reason="MSP_BINARY names no built msp")

DTYPES = {"F64": np.float64, "F32": np.float32, "I64": np.int64, "I32": np.int32, "U8": np.uint8,
          "U32": np.uint32, "U64": np.uint64, "I8": np.int8, "BOOL": np.bool_}


def read_safetensors(raw):
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n].decode("utf-8"))
    data = raw[8 + n:]
    meta = header.pop("__metadata__", {})
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in meta.items())
    tensors, end = {}, 0
    for name, t in sorted(header.items(), key=lambda kv: kv[1]["data_offsets"][0]):
        begin, stop = t["data_offsets"]
        assert begin == end, f"{name}: a gap or an overlap before it"
        dtype = DTYPES[t["dtype"]]
        count = int(np.prod(t["shape"])) if t["shape"] else 1
        assert stop - begin == count * np.dtype(dtype).itemsize, name
        tensors[name] = np.frombuffer(data[begin:stop], dtype=dtype).reshape(t["shape"])
        end = stop
    assert end == len(data), "bytes after the last tensor"
    return tensors, meta


@pytest.mark.parametrize("setting", ["memory", "no-selfplay"])
def test_a_decompressed_checkpoint_is_a_standard_safetensors_file(tmp_path, setting):
    run = tmp_path / setting
    subprocess.run([MSP, "train", "-q", "--out", str(run), "--set", "env=mazebase-lightkey", "--set",
                    f"setting={setting}", "--set", "target_episodes=400", "--set", "batch_size=16", "--set",
                    "checkpoint_every=5", "--set", "network.features=8"], check=True, capture_output=True)
    ckpts = sorted((run / "checkpoints").glob("ckpt-*.safetensors.zst"))
    assert ckpts, "no compressed checkpoint written"
    data = ckpts[-1].read_bytes()
    assert data[:4] == b"\x28\xb5\x2f\xfd"  # one zstd frame
    raw = zstandard.ZstdDecompressor().decompress(data)
    tensors, _ = read_safetensors(raw)
    floats = [a for a in tensors.values() if a.dtype.kind == "f"]
    assert floats and all(np.isfinite(a).all() for a in floats)
    names = " ".join(tensors)
    assert "bob" in names
    # a no-self-play run keeps no Alice and no memory (what a resume needs only)
    assert ("alice" in names) == (setting == "memory")
