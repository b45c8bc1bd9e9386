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
    episodes,
    mcap_info,
    read_mcap,
    topic,
    trajectory_columns,
    trajectory_steps,
    write_mcap,
)
from datlan.io.schemas import MESSAGE_SCHEMAS, message_schema


def _steps(seed, episode, n_steps, rng):
    """The exploration_step messages of one random episode of ``n_steps`` steps."""
    states = rng.integers(0, 20, size=(n_steps + 1, 2)).astype(float)  # (T+1, d)
    return [{"seed": seed, "episode": episode, "t": t, "state": states[t], "action": int(rng.integers(0, 4)),
             "reward": -1.0, "next_state": states[t + 1], "done": bool(episode % 2) and t == n_steps - 1}
            for t in range(n_steps)]


def _exploration(rng, n_seeds=2, n_episodes=3):
    """Two seeds' topics; episode ``e`` has ``2 + e`` steps."""
    return [(f"/explore/env1/seed_{s}", "exploration_step", m)
            for s in range(n_seeds) for e in range(n_episodes) for m in _steps(s, e, 2 + e, rng)]


def _json_type_ok(value, schema):
    """A small independent JSON-schema check for the subset the registry emits."""
    checks = {
        "boolean": lambda v: isinstance(v, bool),
        "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
        "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
        "string": lambda v: isinstance(v, str),
        "array": lambda v: isinstance(v, list) and all(_json_type_ok(x, schema["items"]) for x in v),
    }
    return checks[schema["type"]](value)


def _example_message(schema, rng):
    values = {"int64": lambda: int(rng.integers(0, 9)), "float64": lambda: float(rng.normal()),
              "string": lambda: "gsl", "bool": lambda: True}
    message = {}
    for c in schema.columns:
        base = c.type.removesuffix("?")
        if base == "list<float64>":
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
    assert message["state"].dtype == np.float64 and message["state"].shape == (2,)
    assert message["next_state"].dtype == np.float64 and message["next_state"].shape == (2,)
    assert isinstance(message["seed"], int) and isinstance(message["action"], int)
    assert isinstance(message["done"], bool) and isinstance(message["reward"], float)


def test_trajectory_steps_known_answer():
    states = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [2.0, 1.0]])
    steps = trajectory_steps(states, np.array([3, 1, 1]), np.array([-1.0, -1.0, 0.5]), terminated=True)
    assert [s["t"] for s in steps] == [0, 1, 2]
    assert [s["action"] for s in steps] == [3, 1, 1]
    assert [s["return_so_far"] for s in steps] == [-1.0, -2.0, -1.5]
    assert [s["done"] for s in steps] == [False, False, True]
    np.testing.assert_array_equal(steps[1]["state"], [0.0, 1.0])
    np.testing.assert_array_equal(steps[2]["next_state"], [2.0, 1.0])
    # an episode cut by the step cap is not done at its last step; one of no step gives no message
    assert not trajectory_steps(states, np.array([3, 1, 1]), np.zeros(3), terminated=False)[-1]["done"]
    assert trajectory_steps(states[:1], np.zeros(0, int), np.zeros(0), terminated=True) == []
    with pytest.raises(ValueError, match=r"states \(T\+1, d\)"):
        trajectory_steps(states, np.array([3, 1]), np.zeros(2), terminated=True)


def test_trajectory_columns_are_the_steps_as_columns(rng):
    for n, terminated in ((5, True), (3, False), (0, True)):
        states, actions, rewards = rng.normal(size=(n + 1, 2)), rng.integers(0, 4, size=n), rng.normal(size=n)
        steps = trajectory_steps(states, actions, rewards, terminated)
        columns = trajectory_columns(states, actions, rewards, terminated)
        assert set(columns) == {"t", "state", "action", "reward", "next_state", "return_so_far", "done"}
        assert all(set(step) == set(columns) for step in steps)
        for key, column in columns.items():
            assert len(column) == n
            for t, step in enumerate(steps):
                np.testing.assert_array_equal(column[t], step[key])
    with pytest.raises(ValueError, match=r"states \(T\+1, d\)"):
        trajectory_columns(np.zeros((3, 2)), np.array([3, 1]), np.zeros(1), terminated=True)


@pytest.mark.parametrize("scenario", ["S1", None])
def test_write_rows_gives_the_bytes_of_one_write_per_message(tmp_path, rng, scenario):
    """The column writer is the per-message writer, faster: same file bytes, same indices."""
    trajectories = [(rng.normal(size=(n + 1, 3)) * 10.0 ** rng.integers(-8, 9), rng.integers(0, 5, size=n),
                     rng.normal(size=n), bool(n % 2)) for n in (4, 1, 0, 7)]
    run = {"scenario": scenario, "env": "env2", "agent": "gsl", "seed": 3}
    channels = [topic("evaluation", "S1", "gsl", "seed_3"), topic("evaluation", "S1", "gsl", "seed_4")]
    with McapWriter(tmp_path / "one.mcap", metadata={"env": "env2"}) as log:
        for channel in channels:
            for start, (states, actions, rewards, done) in enumerate(trajectories):
                for step in trajectory_steps(states, actions, rewards, done):
                    log.write(channel, "evaluation_step", run | {"start": start} | step)
    with McapWriter(tmp_path / "rows.mcap", metadata={"env": "env2"}) as log:
        for channel in channels:
            for start, (states, actions, rewards, done) in enumerate(trajectories):
                log.write_rows(channel, "evaluation_step", trajectory_columns(states, actions, rewards, done),
                               constant=run | {"start": start})
    assert (tmp_path / "rows.mcap").read_bytes() == (tmp_path / "one.mcap").read_bytes()
    assert len(list(read_mcap(tmp_path / "rows.mcap"))) == 2 * (4 + 1 + 7)


def test_write_rows_names_the_bad_column(tmp_path):
    columns = trajectory_columns(np.zeros((3, 2)), np.array([1, 2]), np.array([-1.0, np.nan]), True)
    run = {"env": "env2", "agent": "gsl", "seed": 0, "start": 0}
    with pytest.raises(SchemaError, match="'reward"), McapWriter(tmp_path / "e.mcap") as log:
        log.write_rows("/e", "evaluation_step", columns, constant=run)
    with pytest.raises(SchemaError, match="missing \\['seed'\\]"), McapWriter(tmp_path / "e.mcap") as log:
        log.write_rows("/e", "evaluation_step", columns, constant={"env": "env2", "agent": "gsl", "start": 0})
    with pytest.raises(SchemaError, match="differ in length"), McapWriter(tmp_path / "e.mcap") as log:
        log.write_rows("/e", "evaluation_step", columns | {"t": np.arange(3)}, constant=run)
    with pytest.raises(ValueError, match="both as columns and as constants"), McapWriter(tmp_path / "e.mcap") as log:
        log.write_rows("/e", "evaluation_step", columns, constant=run | {"t": 0})
    assert not (tmp_path / "e.mcap").exists()  # a failed write leaves no file


def _evaluation_log(path, trajectories):
    run = {"scenario": "S1", "env": "env2", "agent": "gsl", "seed": 0}
    with McapWriter(path) as log:
        for start, (states, actions, rewards, done) in enumerate(trajectories):
            for step in trajectory_steps(states, actions, rewards, done):
                log.write(topic("evaluation", "S1", "gsl", "seed_0"), "evaluation_step", run | {"start": start} | step)
    return path


def test_per_step_episodes_round_trip_through_a_file(tmp_path, rng):
    trajectories = [(rng.normal(size=(n + 1, 3)), rng.integers(0, 5, size=n), rng.normal(size=n), bool(n % 2))
                    for n in (4, 1, 7)]
    path = _evaluation_log(tmp_path / "e.mcap", trajectories)
    messages = list(read_mcap(path))
    # one step per tick, the episodes one after the other on the topic
    assert [m.index for m in messages] == list(range(4 + 1 + 7))
    assert [m.data["start"] for m in messages] == [0] * 4 + [1] + [2] * 7
    back = episodes(messages, key="start")
    assert [e["start"] for e in back] == [0, 1, 2]
    for (states, actions, rewards, done), episode in zip(trajectories, back):
        np.testing.assert_array_equal(episode["states"], states)
        np.testing.assert_array_equal(episode["actions"], actions)
        np.testing.assert_array_equal(episode["rewards"], rewards)
        assert episode["terminated"] is done
        assert episode["fields"] == {"scenario": "S1", "env": "env2", "agent": "gsl", "seed": 0, "start": episode["start"]}
        assert episode["topic"] == "/evaluation/S1/gsl/seed_0"


def test_episodes_split_consecutive_episodes_with_the_same_key(tmp_path, rng):
    # exploration: the episode field changes; a second episode with the same key still starts at t = 0
    path = write_mcap(tmp_path / "e.mcap", [("/x", "exploration_step", m)
                                            for m in _steps(0, 0, 3, rng) + _steps(0, 0, 2, rng)])
    assert [len(e["actions"]) for e in episodes(read_mcap(path), key="episode")] == [3, 2]


def test_episodes_of_interleaved_topics(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng, n_seeds=2, n_episodes=3))
    messages = list(read_mcap(path))
    assert [m.topic for m in messages[:2]] == ["/explore/env1/seed_0"] * 2  # file order: as written
    by_time = sorted(messages, key=lambda m: m.log_time)  # log-time order interleaves the seeds
    assert by_time[1].topic == "/explore/env1/seed_1"
    for order in (messages, by_time):
        back = episodes(order, key="episode")
        assert [(e["topic"][-6:], e["episode"], len(e["actions"])) for e in back] == [
            (f"seed_{s}", e, 2 + e) for s in range(2) for e in range(3)]


def test_episodes_refuse_a_log_that_does_not_start_at_step_0(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", [("/x", "exploration_step", m) for m in _steps(0, 0, 3, rng)[1:]])
    with pytest.raises(ValueError, match="episode 0 does not start at t = 0"):
        episodes(read_mcap(path), key="episode")


def test_topic_names():
    assert topic("dann", "S1", "seed_3") == "/dann/S1/seed_3"
    assert topic("evaluation", "env1", "sarsa", "seed_0") == "/evaluation/env1/sarsa/seed_0"
    for bad in (("dann", ""), ("dann", "S1/x"), ()):
        with pytest.raises(ValueError, match="non-empty names without '/'"):
            topic(*bad)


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


def test_log_times_count_the_steps_of_a_topic(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng, n_seeds=2, n_episodes=3))
    tick = McapFormat().tick_ns
    assert tick == 1_000_000_000  # one second per step (docs/artifacts.md)
    by_topic = {}
    for m in read_mcap(path):
        by_topic.setdefault(m.topic, []).append((m.index, m.log_time, m.data["episode"], m.data["t"]))
    # episodes of 2, 3 and 4 steps follow each other: episode 1 starts at 2 s, episode 2 at 5 s
    expected = [(i, i * tick, e, t) for i, (e, t) in enumerate((e, t) for e in range(3) for t in range(2 + e))]
    assert by_topic == {"/explore/env1/seed_0": expected, "/explore/env1/seed_1": expected}


def test_explicit_index(tmp_path, rng):
    with McapWriter(tmp_path / "d.mcap") as log:
        for epoch in (0, 5, 10):
            log.write("/dann/S1/seed_0", "dann_epoch", _example_message(message_schema("dann_epoch"), rng) | {"epoch": epoch}, index=epoch)
    assert [m.index for m in read_mcap(tmp_path / "d.mcap")] == [0, 5, 10]
    info = mcap_info(tmp_path / "d.mcap")
    assert (info.start_time, info.end_time) == (0, 10 * McapFormat().tick_ns)


def test_standard_reader_decodes_and_schemas_validate(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng), metadata={"env": "env1"})
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        records = list(reader.iter_messages(log_time_order=False))
        metadata = list(reader.iter_metadata())
    assert len(records) == 2 * (2 + 3 + 4)
    for schema, channel, message in records:
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        json_schema = json.loads(schema.data)
        doc = json.loads(message.data)
        assert set(json_schema["required"]) <= set(doc) <= set(json_schema["properties"])
        for key, value in doc.items():
            assert _json_type_ok(value, json_schema["properties"][key]), key
    assert [m.name for m in metadata] == ["datlan"]
    facts = dict(metadata[0].metadata)
    digest = facts.pop("datlan_sha256")  # the whole-file checksum (datlan.io.checksum)
    assert facts == {"env": '"env1"'} and len(digest) == 64 and set(digest) <= set("0123456789abcdef")


def test_topic_filter(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng))
    assert {m.topic for m in read_mcap(path, topics=["/explore/env1/seed_1"])} == {"/explore/env1/seed_1"}


def test_mcap_info(tmp_path, rng):
    path = write_mcap(tmp_path / "e.mcap", _exploration(rng, n_seeds=2, n_episodes=3), metadata={"env": "env1", "n": 3})
    info = mcap_info(path)
    assert info.topics == {"/explore/env1/seed_0": {"schema": "exploration_step", "messages": 9},
                           "/explore/env1/seed_1": {"schema": "exploration_step", "messages": 9}}
    assert info.message_count == 18 and info.start_time == 0 and info.end_time == 8 * McapFormat().tick_ns
    assert info.metadata == {"env": "env1", "n": 3}
    assert info.compression == "zstd" and info.chunk_count >= 1


@pytest.mark.parametrize("change, match", [
    (lambda m: m.pop("reward"), r"missing \['reward'\]"),
    (lambda m: m.update(extra=1), r"unexpected \['extra'\]"),
    (lambda m: m.update(state=np.zeros((2, 2))), "field 'state': should be list<float64> \\(1-D\\), found a 2-D"),
    (lambda m: m.update(reward=np.nan), "field 'reward': must be finite"),
    (lambda m: m.update(next_state=np.array([0.0, np.inf])), "field 'next_state': must be finite"),
    (lambda m: m.update(action=0.5), "field 'action': should be int64, found float"),
    (lambda m: m.update(state=np.array([1, 2], dtype=object)), "field 'state': should be list<float64>, found dtype object"),
    (lambda m: m.update(seed=1.0), "field 'seed': should be int64, found float"),
    (lambda m: m.update(done=None), "field 'done': is null"),
    (lambda m: m.update(state=[[0.0, 1.0], [1.0]]), "rectangular"),
])
def test_bad_message_is_refused_and_no_file_is_left(tmp_path, rng, change, match):
    message = _steps(0, 0, 3, rng)[0]
    change(message)
    with pytest.raises(SchemaError, match=match):
        write_mcap(tmp_path / "e.mcap", [("/e", "exploration_step", message)])
    assert list(tmp_path.iterdir()) == []


def test_error_names_file_topic_and_index(tmp_path, rng):
    good, bad = _steps(0, 0, 2, rng)
    with pytest.raises(SchemaError, match=r"e\.mcap: topic '/e' message 1 field 'seed'"):
        write_mcap(tmp_path / "e.mcap", [("/e", "exploration_step", good), ("/e", "exploration_step", bad | {"seed": "0"})])


def test_one_schema_per_topic(tmp_path, rng):
    with pytest.raises(SchemaError, match="carries schema 'exploration_step'"):
        with McapWriter(tmp_path / "e.mcap") as log:
            log.write("/e", "exploration_step", _steps(0, 0, 2, rng)[0])
            log.write("/e", "dann_epoch", _example_message(message_schema("dann_epoch"), rng))
    assert not (tmp_path / "e.mcap").exists()


def test_write_outside_with_block_refused(tmp_path, rng):
    with pytest.raises(RuntimeError, match="outside its `with` block"):
        McapWriter(tmp_path / "e.mcap").write("/e", "exploration_step", _steps(0, 0, 2, rng)[0])


def test_a_null_field_is_left_out_of_the_message(rng):
    message = _example_message(message_schema("dann_epoch"), rng)
    kept = json.loads(encode_message("dann_epoch", message))
    assert kept["validation_accuracy"] == message["validation_accuracy"]
    data = encode_message("dann_epoch", message | {"validation_accuracy": None})
    assert "validation_accuracy" not in json.loads(data)  # no JSON null (Foxglove reads no null union)
    assert decode_message("dann_epoch", data)["validation_accuracy"] is None
    # leaving the key out is the same message
    without = {k: v for k, v in message.items() if k != "validation_accuracy"}
    assert encode_message("dann_epoch", without) == data
    # a required field cannot be left out, in a message or in a file's JSON
    with pytest.raises(SchemaError, match=r"missing \['domain_accuracy'\]"):
        encode_message("dann_epoch", {k: v for k, v in message.items() if k != "domain_accuracy"})
    doc = json.loads(data)
    with pytest.raises(ValueError, match=r"fields \['nope'\] are not in message schema 'dann_epoch'"):
        decode_message("dann_epoch", json.dumps(doc | {"nope": 1}).encode())
    with pytest.raises(KeyError, match="domain_accuracy"):
        decode_message("dann_epoch", json.dumps({k: v for k, v in doc.items() if k != "domain_accuracy"}).encode())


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
    old = json.loads(message_schema("dann_epoch").json_schema_bytes())
    old["version"] = 1  # version 1 had a null union for validation_accuracy
    old["properties"]["validation_accuracy"]["type"] = ["number", "null"]
    path = _raw_log(tmp_path / "e.mcap", "datlan.dann_epoch", json.dumps(old).encode())
    with pytest.raises(SchemaError, match="version 1.*differs from the registered one \\(version 2\\).*dvc repro train_dann"):
        list(read_mcap(path, producer="train_dann"))


def test_a_log_of_a_retired_kind_is_refused(tmp_path):
    # logs of one message per episode (states as an array of arrays) are no longer read
    path = _raw_log(tmp_path / "e.mcap", "datlan.exploration_episode", b"{}")
    with pytest.raises(SchemaError, match="unknown message schema 'exploration_episode'.*dvc repro explore"):
        list(read_mcap(path, producer="explore"))


def test_a_message_without_a_required_field_is_corrupt(tmp_path):
    path = _raw_log(tmp_path / "e.mcap", "datlan.dann_epoch", message_schema("dann_epoch").json_schema_bytes(),
                    message=b'{"seed": 0}')
    with pytest.raises(CorruptArtifactError, match="message does not decode"):
        list(read_mcap(path))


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
# Rewards within +-1e300, so that the running return of up to 11 of them stays finite.
@given(st.lists(st.floats(min_value=-1e300, max_value=1e300), min_size=1, max_size=12),
       st.integers(-(2**63), 2**63 - 1), st.text(max_size=8), st.booleans())
def test_property_steps_round_trip_exactly(values, seed, agent, terminated):
    states = np.array(values).reshape(-1, 1)
    rewards = np.array(values[1:])
    run = {"env": "env2", "agent": agent, "seed": seed, "start": 0}
    for step in trajectory_steps(states, np.zeros(len(rewards), int), rewards, terminated):
        data = encode_message("evaluation_step", run | step)
        back = decode_message("evaluation_step", data)
        assert back["seed"] == seed and back["agent"] == agent and back["scenario"] is None
        assert back["reward"] == step["reward"] and back["return_so_far"] == step["return_so_far"]
        np.testing.assert_array_equal(back["state"], step["state"])
        assert encode_message("evaluation_step", back) == data
