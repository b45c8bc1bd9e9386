"""safetensors models: round trips, stable bytes, pickle refused, corrupt files."""

import pickle

import numpy as np
import pytest
import torch

from datlan.io.errors import CorruptArtifactError, MissingArtifactError
from datlan.io.models import load_model, model_info, save_model


def _state_dict(seed=0):
    generator = torch.Generator().manual_seed(seed)
    return {
        "extractor.0.weight": torch.randn(8, 5, generator=generator),
        "extractor.0.bias": torch.randn(8, generator=generator),
        "skill.weight": torch.randn(4, 8, generator=generator, dtype=torch.float64),
        "steps": torch.tensor(7),
    }


def test_round_trip_with_metadata(tmp_path):
    tensors = _state_dict()
    meta = {"input_dims": {"source": 5, "target": 7}, "skills": [0, 1, 2, 3]}
    back, back_meta = load_model(save_model(tmp_path / "m.safetensors", tensors, metadata=meta))
    assert back_meta == meta
    assert list(back) == sorted(tensors)
    for name, tensor in tensors.items():
        assert back[name].dtype == tensor.dtype
        torch.testing.assert_close(back[name], tensor, rtol=0, atol=0)


def test_loads_into_a_module(tmp_path):
    module = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.ReLU(), torch.nn.Linear(2, 1))
    path = save_model(tmp_path / "m.safetensors", module.state_dict())
    other = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.ReLU(), torch.nn.Linear(2, 1))
    other.load_state_dict(load_model(path)[0])
    x = torch.ones(1, 3)
    assert torch.equal(module(x), other(x))


def test_tied_and_numpy_tensors(tmp_path):
    shared = torch.ones(3)
    back, _ = load_model(save_model(tmp_path / "m.safetensors", {"a": shared, "b": shared, "c": np.arange(3)}))
    assert torch.equal(back["a"], back["b"]) and back["c"].dtype == torch.int64


def test_same_tensors_same_bytes_whatever_the_order(tmp_path):
    meta_a = {"z": 1, "a": {"y": 2, "b": 3}}
    meta_b = {"a": {"b": 3, "y": 2}, "z": 1}
    a = save_model(tmp_path / "a.safetensors", _state_dict(), metadata=meta_a)
    b = save_model(tmp_path / "b.safetensors", dict(reversed(list(_state_dict().items()))), metadata=meta_b)
    assert a.read_bytes() == b.read_bytes()


def test_model_info_from_header(tmp_path):
    info = model_info(save_model(tmp_path / "m.safetensors", _state_dict(), metadata={"k": 1}))
    assert info["tensors"]["skill.weight"] == {"dtype": "F64", "shape": [4, 8]}
    assert info["n_parameters"] == 8 * 5 + 8 + 4 * 8 + 1
    assert info["metadata"] == {"k": 1}


def test_pickle_and_torch_save_refused(tmp_path):
    (tmp_path / "p.pkl").write_bytes(pickle.dumps({"w": np.ones(2)}))
    with pytest.raises(CorruptArtifactError, match="pickle file, which can run code.*datlan.io.save_model"):
        load_model(tmp_path / "p.pkl")
    torch.save(_state_dict(), tmp_path / "m.pt")
    with pytest.raises(CorruptArtifactError, match=r"torch.save \(zip of pickles\).*dvc repro train_dann"):
        load_model(tmp_path / "m.pt", producer="train_dann")


@pytest.mark.parametrize("damage, match", [
    ("truncate_data", "truncated: the tensors need"),
    ("truncate_header", "truncated"),
    ("garbage", "not a safetensors|truncated|too short"),
    ("empty", "too short"),
])
def test_corrupt_model_refused(tmp_path, damage, match):
    path = save_model(tmp_path / "m.safetensors", _state_dict())
    raw = path.read_bytes()
    damaged = {"truncate_data": raw[:-10], "truncate_header": raw[:40],
               "garbage": np.random.default_rng(0).bytes(len(raw)), "empty": b""}[damage]
    path.write_bytes(damaged)
    with pytest.raises(CorruptArtifactError, match=match):
        load_model(path, producer="train_dann")


def test_missing_model(tmp_path):
    with pytest.raises(MissingArtifactError, match="dvc repro train_dann"):
        load_model(tmp_path / "m.safetensors", producer="train_dann")


def test_header_length_whose_low_byte_is_the_pickle_opcode_loads(tmp_path):
    # A safetensors file starts with its header length (8 bytes, little endian); when that
    # length is 128 + 256 k its first byte is 0x80, pickle's PROTO opcode (1 in 32 of the
    # 8-aligned lengths). Such a file is a safetensors file, not a pickle.
    tensors = {"w": torch.ones(3)}
    for n in range(300):
        path = save_model(tmp_path / "m.safetensors", tensors, metadata={"pad": "x" * n})
        if path.read_bytes()[:1] == b"\x80":
            break
    else:
        pytest.fail("no metadata length gave a header length with low byte 0x80")
    back, meta = load_model(path)
    assert meta == {"pad": "x" * n} and torch.equal(back["w"], tensors["w"])
