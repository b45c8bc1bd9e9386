"""MCAP logs: round trips, byte-identical rewrites, standard readers, schema checks, corruption."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from datlan.io.errors import CorruptArtifactError, MissingArtifactError, SchemaError
from datlan.io.mcap import (
    McapFormat,
    McapWriter,
    decode_message,
    encode_message,
    mcap_info,
    read_mcap,
    write_mcap,
)
from datlan.io.schemas import MESSAGE_SCHEMAS, message_schema


def _episode(seed, episode, n_steps, rng):
    return {
        "seed": seed,
        "episode": episode,
        "states": rng.integers(0, 20, size=(n_steps + 1, 2)).astype(float),  # (T+1, d)
        "actions": rng.integers(0, 4, size=n_steps),  # (T,)
        "rewards": -np.ones(n_steps),  # (T,)
        "terminated": bool(episode % 2),
    }


def _exploration(rng, n_seeds=2, n_episodes=3):
    return [(f"/explore/seed_{s}", "exploration_episode", _episode(s, e, 5 + e, rng))
            for s in range(n_seeds) for e in range(n_episodes)]


def _json_type_ok(value, schema):
    """A small independent JSON-schema check for the subset the registry emits."""
    types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
    checks = {
        "null": lambda v: v is None,
        "boolean": lambda v: isinstance(v, bool),
        "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
        "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
        "string": lambda v: isinstance(v, str),
        "array": lambda v: isinstance(v, list) and all(_json_type_ok(x, schema["items"]) for x in v),
    }
    return any(checks[t](value) for t in types)


def _example_message(schema, rng):
    values = {"int64": lambda: int(rng.integers(0, 9)), "float64": lambda: float(rng.normal()),
              "string": lambda: "gsl", "bool": lambda: True}
    message = {}
    for c in schema.columns:
        base = c.type.removesuffix("?")
        if base == "list<list<float64>>":
            message[c.name] = rng.normal(size=(4, 3))
        elif base == "list<float64>":
            message[c.name] = rng.normal(size=3)
        elif base == "list<int64>":
            message[c.name] = rng.integers(0, 4, size=3)
        else:
            message[c.name] = values[base]()
    return message


@pytest.mark.parametrize("name", sorted(MESSAGE_SCHEMAS))
def test_round_trip_every_message_schema(tmp_path, rng, name):
    schema = message_schema(name)
    sent = [_example_message(schema, rng) for _ in range(3)]
    path = write_mcap(tmp_path / "log.mcap", [("/t", name, m) for m in sent])
    got = list(read_mcap(path))
    assert [m.index for m in got] == [0, 1, 2]
    for message, back in zip(sent, got):
        assert back.schema == name and back.topic == "/t"
        assert set(back.data) == set(message)
        for key, value in message.items():
            np.testing.assert_array_equal(back.data[key], value)


def test_arrays_come_back_with_their_dtypes_and_shapes(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng))
    message = next(iter(read_mcap(path))).data
    assert message["states"].dtype == np.float64 and message["states"].shape == (6, 2)
    assert message["actions"].dtype == np.int64 and message["actions"].shape == (5,)
    assert isinstance(message["seed"], int) and isinstance(message["terminated"], bool)


def test_empty_episode_round_trips(tmp_path):
    message = {"seed": 0, "episode": 0, "states": np.zeros((1, 2)), "actions": np.zeros(0, int),
               "rewards": np.zeros(0), "terminated": True}
    back = next(iter(read_mcap(write_mcap(tmp_path / "e.mcap", [("/e", "exploration_episode", message)])))).data
    assert back["actions"].shape == (0,) and back["rewards"].shape == (0,)
    np.testing.assert_array_equal(back["states"], np.zeros((1, 2)))


def test_same_messages_same_bytes(tmp_path):
    a = write_mcap(tmp_path / "a.mcap", _exploration(np.random.default_rng(1)), metadata={"env": "env1", "seeds": [0, 1]})
    b = write_mcap(tmp_path / "b.mcap", _exploration(np.random.default_rng(1)), metadata={"seeds": [0, 1], "env": "env1"})
    assert a.read_bytes() == b.read_bytes()
    # and different messages give different bytes
    c = write_mcap(tmp_path / "c.mcap", _exploration(np.random.default_rng(2)), metadata={"env": "env1", "seeds": [0, 1]})
    assert c.read_bytes() != a.read_bytes()


def test_no_versions_or_clock_in_the_file(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng))
    raw = path.read_bytes()
    assert b"mcap-python" not in raw
    with open(path, "rb") as f:
        header = make_reader(f).get_header()
    assert (header.library, header.profile) == ("datlan", "")


def test_log_times_are_synthetic_indices(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng, n_seeds=2, n_episodes=3))
    tick = McapFormat().tick_ns
    by_topic = {}
    for m in read_mcap(path):
        by_topic.setdefault(m.topic, []).append((m.index, m.log_time, m.data["episode"]))
    for rows in by_topic.values():
        assert rows == [(e, e * tick, e) for e in range(3)]


def test_explicit_index(tmp_path, rng):
    with McapWriter(tmp_path / "d.mcap") as log:
        for epoch in (0, 5, 10):
            log.write("/dann/seed_0", "dann_epoch", _example_message(message_schema("dann_epoch"), rng) | {"epoch": epoch}, index=epoch)
    assert [m.index for m in read_mcap(tmp_path / "d.mcap")] == [0, 5, 10]
    info = mcap_info(tmp_path / "d.mcap")
    assert (info.start_time, info.end_time) == (0, 10 * McapFormat().tick_ns)


def test_standard_reader_decodes_and_schemas_validate(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng), metadata={"env": "env1"})
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        records = list(reader.iter_messages(log_time_order=False))
        metadata = list(reader.iter_metadata())
    assert len(records) == 6
    for schema, channel, message in records:
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        json_schema = json.loads(schema.data)
        doc = json.loads(message.data)
        assert set(doc) == set(json_schema["required"]) == set(json_schema["properties"])
        for key, value in doc.items():
            assert _json_type_ok(value, json_schema["properties"][key]), key
    assert [m.name for m in metadata] == ["datlan"]
    facts = dict(metadata[0].metadata)
    digest = facts.pop("datlan_sha256")  # the whole-file checksum (datlan.io.checksum)
    assert facts == {"env": '"env1"'} and len(digest) == 64 and set(digest) <= set("0123456789abcdef")


def test_topic_filter(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng))
    assert {m.topic for m in read_mcap(path, topics=["/explore/seed_1"])} == {"/explore/seed_1"}


def test_mcap_info(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng, n_seeds=2, n_episodes=3), metadata={"env": "env1", "n": 3})
    info = mcap_info(path)
    assert info.topics == {"/explore/seed_0": {"schema": "exploration_episode", "messages": 3},
                           "/explore/seed_1": {"schema": "exploration_episode", "messages": 3}}
    assert info.message_count == 6 and info.start_time == 0 and info.end_time == 2 * McapFormat().tick_ns
    assert info.metadata == {"env": "env1", "n": 3}
    assert info.compression == "zstd" and info.chunk_count >= 1


@pytest.mark.parametrize("change, match", [
    (lambda m: m.pop("rewards"), r"missing \['rewards'\]"),
    (lambda m: m.update(extra=1), r"unexpected \['extra'\]"),
    (lambda m: m.update(states=np.zeros(3)), "field 'states': should be list<list<float64>> \\(2-D\\), found a 1-D"),
    (lambda m: m.update(rewards=np.array([1.0, np.nan])), "field 'rewards': must be finite"),
    (lambda m: m.update(actions=np.array([0.5, 1.0])), "field 'actions': should be list<int64>, found dtype float64"),
    (lambda m: m.update(seed=1.0), "field 'seed': should be int64, found float"),
    (lambda m: m.update(terminated=None), "field 'terminated': is null"),
    (lambda m: m.update(states=[[0.0, 1.0], [1.0]]), "rectangular"),
])
def test_bad_message_is_refused_and_no_file_is_left(tmp_path, rng, change, match):
    message = _episode(0, 0, 3, rng)
    change(message)
    with pytest.raises(SchemaError, match=match):
        write_mcap(tmp_path / "e.mcap", [("/e", "exploration_episode", message)])
    assert list(tmp_path.iterdir()) == []


def test_error_names_file_topic_and_index(tmp_path, rng):
    good, bad = _episode(0, 0, 3, rng), _episode(0, 1, 3, rng) | {"seed": "0"}
    with pytest.raises(SchemaError, match=r"e\.mcap: topic '/e' message 1 field 'seed'"):
        write_mcap(tmp_path / "e.mcap", [("/e", "exploration_episode", good), ("/e", "exploration_episode", bad)])


def test_one_schema_per_topic(tmp_path, rng):
    with pytest.raises(SchemaError, match="carries schema 'exploration_episode'"):
        with McapWriter(tmp_path / "e.mcap") as log:
            log.write("/e", "exploration_episode", _episode(0, 0, 2, rng))
            log.write("/e", "dann_epoch", _example_message(message_schema("dann_epoch"), rng))
    assert not (tmp_path / "e.mcap").exists()


def test_write_outside_with_block_refused(tmp_path, rng):
    with pytest.raises(RuntimeError, match="outside its `with` block"):
        McapWriter(tmp_path / "e.mcap").write("/e", "exploration_episode", _episode(0, 0, 2, rng))


def test_nullable_field(rng):
    message = _example_message(message_schema("dann_epoch"), rng) | {"validation_accuracy": None}
    assert decode_message("dann_epoch", encode_message("dann_epoch", message))["validation_accuracy"] is None


def test_missing_file_names_the_stage(tmp_path):
    with pytest.raises(MissingArtifactError, match="dvc repro explore"):
        list(read_mcap(tmp_path / "nope.mcap", producer="explore"))


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty", "flip_chunk_byte", "parquet"])
def test_corrupt_file_is_refused(tmp_path, rng, damage):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng, n_episodes=5))
    raw = bytearray(path.read_bytes())
    if damage == "truncate":
        path.write_bytes(bytes(raw[: len(raw) * 2 // 3]))
    elif damage == "garbage":
        path.write_bytes(np.random.default_rng(0).bytes(len(raw)))
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "flip_chunk_byte":
        # inside the compressed chunk, well past the header and before the summary
        raw[len(raw) // 3] ^= 0xFF
        path.write_bytes(bytes(raw))
    else:
        path.write_bytes(b"PAR1" + bytes(raw[4:]))
    with pytest.raises(CorruptArtifactError, match=r"e\.mcap: .*dvc repro explore"):
        list(read_mcap(path, producer="explore"))


def test_truncation_is_detected_before_any_message(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng))
    path.write_bytes(path.read_bytes()[:-20])
    with pytest.raises(CorruptArtifactError):
        next(iter(read_mcap(path)))
    with pytest.raises(CorruptArtifactError):
        mcap_info(path)


def _raw_log(path, schema_name, schema_data, message=b"{}"):
    from mcap.writer import Writer
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start()
        schema_id = writer.register_schema(schema_name, "jsonschema", schema_data)
        channel = writer.register_channel("/e", "json", schema_id)
        writer.add_message(channel, log_time=0, data=message, publish_time=0)
        writer.finish()
    return path


def test_other_schema_version_is_refused(tmp_path):
    # a log written before a field was added to the schema
    old = json.loads(message_schema("exploration_episode").json_schema_bytes())
    old["version"] = 0
    del old["properties"]["terminated"]
    path = _raw_log(tmp_path / "e.mcap", "datlan.exploration_episode", json.dumps(old).encode())
    with pytest.raises(SchemaError, match="version 0.*differs from the registered one.*dvc repro explore"):
        list(read_mcap(path, producer="explore"))


def test_foreign_schema_is_refused(tmp_path):
    path = _raw_log(tmp_path / "e.mcap", "foxglove.Log", b"{}")
    with pytest.raises(CorruptArtifactError, match="not a datlan message schema"):
        list(read_mcap(path))
    path = _raw_log(tmp_path / "f.mcap", "datlan.no_such_kind", b"{}")
    with pytest.raises(SchemaError, match="unknown message schema 'no_such_kind'"):
        list(read_mcap(path))


def test_empty_log(tmp_path):
    with McapWriter(tmp_path / "e.mcap", metadata={"env": "env1"}):
        pass
    assert list(read_mcap(tmp_path / "e.mcap")) == []
    info = mcap_info(tmp_path / "e.mcap")
    assert (info.message_count, info.topics, info.metadata) == (0, {}, {"env": "env1"})


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=12),
       st.integers(-(2**63), 2**63 - 1), st.text(max_size=8))
def test_property_messages_round_trip_exactly(values, seed, agent):
    message = {"scenario": None, "env": "env2", "agent": agent, "seed": seed, "start": 0,
               "states": np.array(values).reshape(-1, 1), "actions": np.zeros(max(len(values) - 1, 0), int),
               "rewards": np.array(values[1:]), "return": float(len(values)), "steps": max(len(values) - 1, 0)}
    data = encode_message("evaluation_episode", message)
    back = decode_message("evaluation_episode", data)
    assert back["seed"] == seed and back["agent"] == agent and back["scenario"] is None
    np.testing.assert_array_equal(back["rewards"], np.array(values[1:]))
    assert back["states"].ravel().tolist() == [float(v) for v in values]
    assert encode_message("evaluation_episode", back) == data
