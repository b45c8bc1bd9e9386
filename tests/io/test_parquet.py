"""Parquet artifacts: round trips, byte-identical rewrites, schema checks, corrupt files."""

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from io_examples import example_columns
from hypothesis import given, settings
from hypothesis import strategies as st

from datlan.io.errors import CorruptArtifactError, MissingArtifactError, SchemaError
from datlan.io.parquet import (
    file_schema_name,
    read_frame,
    read_metadata,
    read_table,
    to_arrow,
    write_table,
)
from datlan.io.schemas import TABLE_SCHEMAS, table_schema


def _curves(n=4):
    return {
        "scenario": ["S1"] * n,
        "env": ["env2"] * n,
        "agent": ["gsl"] * n,
        "seed": np.zeros(n, dtype=np.int64),
        "episode": np.arange(n),
        "return": 1000.0 - np.arange(n) * 10,
        "steps": np.arange(n) * 10,
        "interactions": np.cumsum(np.arange(n) * 10),
    }


@pytest.mark.parametrize("name", sorted(TABLE_SCHEMAS))
def test_round_trip_every_registered_schema(tmp_path, name):
    schema = table_schema(name)
    data = example_columns(schema, n_rows=7)
    path = write_table(tmp_path / f"{name}.parquet", data, name)
    table = read_table(path, name)
    assert table.column_names == list(schema.names)
    assert table.to_pydict() == data
    assert file_schema_name(path) == (name, schema.version)


@pytest.mark.parametrize("name", sorted(TABLE_SCHEMAS))
def test_same_data_same_bytes_whatever_the_input_form(tmp_path, name):
    data = example_columns(table_schema(name), n_rows=9, seed=3)
    a = write_table(tmp_path / "a.parquet", data, name, metadata={"b": 1, "a": [1, 2]})
    frame = read_frame(a, name)
    b = write_table(tmp_path / "b.parquet", frame, name, metadata={"a": [1, 2], "b": 1})
    chunked = pa.concat_tables([read_table(a, name).slice(0, 4), read_table(a, name).slice(4)])
    c = write_table(tmp_path / "c.parquet", chunked.select(list(reversed(chunked.column_names))), name,
                    metadata={"a": [1, 2], "b": 1})
    assert a.read_bytes() == b.read_bytes() == c.read_bytes()


def test_metadata_round_trip_and_schema_keys(tmp_path):
    path = write_table(tmp_path / "c.parquet", _curves(), "learning_curves", metadata={"profile": "smoke", "seeds": 3})
    assert read_metadata(path) == {"profile": "smoke", "seeds": 3}
    meta = pq.ParquetFile(path).schema_arrow.metadata
    assert meta[b"datlan.schema"] == b"learning_curves" and meta[b"datlan.schema_version"] == b"1"
    # nothing from pandas or the clock in the file's key-value metadata
    assert set(pq.ParquetFile(path).metadata.metadata) == {b"datlan.schema", b"datlan.schema_version", b"datlan.metadata",
                                                           b"datlan_sha256", b"ARROW:schema"}


def test_two_dimensional_array_fills_a_list_column(tmp_path):
    states = np.arange(12.0).reshape(6, 2)  # (N, d)
    data = {"seed": np.zeros(6, int), "episode": np.zeros(6, int), "t": np.arange(6),
            "state": states, "action": np.ones(6, np.int32), "reward": -np.ones(6, np.float32),
            "next_state": states + 1, "done": np.arange(6) == 5}
    table = read_table(write_table(tmp_path / "t.parquet", data, "exploration_transitions"),
                       "exploration_transitions")
    np.testing.assert_array_equal(np.stack(table.column("state").to_numpy(zero_copy_only=False)), states)
    assert table.schema.field("action").type == pa.int64()  # int32 widened
    assert table.schema.field("reward").type == pa.float64()  # float32 widened


def test_integers_widen_to_floats():
    data = _curves()
    data["return"] = np.array([1, 2, 3, 4])
    assert to_arrow(data, "learning_curves").column("return").to_pylist() == [1.0, 2.0, 3.0, 4.0]


def test_missing_column_is_named_with_its_type(tmp_path):
    data = _curves()
    del data["interactions"]
    with pytest.raises(SchemaError, match=r"c\.parquet: .*missing 'interactions' \(int64\)"):
        write_table(tmp_path / "c.parquet", data, "learning_curves")
    assert not (tmp_path / "c.parquet").exists()


def test_extra_column_is_named(tmp_path):
    data = _curves() | {"note": ["x"] * 4}
    with pytest.raises(SchemaError, match="unexpected 'note'"):
        write_table(tmp_path / "c.parquet", data, "learning_curves")


@pytest.mark.parametrize("column, values, found", [
    ("steps", [1.5, 2.0, 3.0, 4.0], "double"),
    ("seed", ["0", "1", "2", "3"], "string"),
    ("return", [[1.0]] * 4, "list<item: double>"),
    ("agent", [1, 2, 3, 4], "int64"),
])
def test_wrong_type_names_column_expected_and_found(tmp_path, column, values, found):
    data = _curves() | {column: values}
    with pytest.raises(SchemaError, match=rf"column '{column}' .*should be .*, found {found}"):
        write_table(tmp_path / "c.parquet", data, "learning_curves")


def test_overflowing_integer_is_refused():
    data = _curves() | {"seed": np.array([0, 1, 2, 2**63], dtype=np.uint64)}
    with pytest.raises(SchemaError, match="column 'seed' does not fit int64"):
        to_arrow(data, "learning_curves")


def test_nulls_only_where_allowed():
    data = _curves() | {"scenario": [None] * 4}  # nullable: source learning is shared
    assert to_arrow(data, "learning_curves").column("scenario").null_count == 4
    with pytest.raises(SchemaError, match="column 'agent' .*holds 1 null or NaN values but is not nullable"):
        to_arrow(_curves() | {"agent": ["gsl", None, "gsl", "gsl"]}, "learning_curves")


def test_different_lengths_refused():
    with pytest.raises(SchemaError, match="different lengths"):
        to_arrow(_curves() | {"seed": [0, 0]}, "learning_curves")


def test_read_with_another_schema_is_refused(tmp_path):
    path = write_table(tmp_path / "c.parquet", _curves(), "learning_curves")
    with pytest.raises(SchemaError, match="holds schema 'learning_curves', expected 'metrics'.*dvc repro learn_target"):
        read_table(path, "metrics", producer="learn_target")


def _write_sealed(table, path, version: bytes) -> None:
    """A parquet file written by hand with a valid datlan checksum (as a writer of another version would)."""
    import io

    from datlan.io.checksum import PLACEHOLDER, seal

    buffer = io.BytesIO()
    pq.write_table(table.replace_schema_metadata({b"datlan.schema": b"learning_curves", b"datlan.schema_version": version,
                                                  b"datlan_sha256": PLACEHOLDER.encode()}), buffer)
    path.write_bytes(seal(buffer.getvalue(), last=True))


def test_read_checks_version_and_columns(tmp_path):
    path = tmp_path / "c.parquet"
    table = to_arrow(_curves(), "learning_curves")
    _write_sealed(table, path, b"0")
    with pytest.raises(SchemaError, match="version 0, expected version 1"):
        read_table(path, "learning_curves")
    _write_sealed(table.drop_columns(["steps"]), path, b"1")
    with pytest.raises(SchemaError, match="missing 'steps'"):
        read_table(path, "learning_curves")
    _write_sealed(table.set_column(6, "steps", pa.array([1.0] * 4)), path, b"1")
    with pytest.raises(SchemaError, match="column 'steps' should be int64, found double"):
        read_table(path, "learning_curves")


def test_a_datlan_file_without_its_checksum_is_corrupt(tmp_path):
    path = tmp_path / "c.parquet"
    pq.write_table(to_arrow(_curves(), "learning_curves").replace_schema_metadata(
        {b"datlan.schema": b"learning_curves", b"datlan.schema_version": b"1"}), path)
    with pytest.raises(CorruptArtifactError, match="no datlan_sha256 checksum field"):
        read_table(path, "learning_curves", producer="learn_target")


def test_foreign_parquet_without_schema_is_refused(tmp_path):
    path = tmp_path / "foreign.parquet"
    pq.write_table(pa.table({"a": [1]}), path)
    with pytest.raises(SchemaError, match="holds schema None"):
        read_table(path, "metrics")


def test_column_selection(tmp_path):
    path = write_table(tmp_path / "c.parquet", _curves(), "learning_curves")
    assert read_table(path, "learning_curves", columns=["return", "episode"]).column_names == ["return", "episode"]
    with pytest.raises(KeyError, match="no columns"):
        read_table(path, "learning_curves", columns=["nope"])


def test_missing_file_names_the_stage(tmp_path):
    with pytest.raises(MissingArtifactError, match=r"nope\.parquet: file not found; it is made by stage 'explore': run `dvc repro explore`"):
        read_table(tmp_path / "nope.parquet", "metrics", producer="explore")


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty", "flip_footer"])
def test_corrupt_file_is_refused(tmp_path, damage):
    path = write_table(tmp_path / "c.parquet", _curves(50), "learning_curves")
    raw = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(raw[: len(raw) // 2])
    elif damage == "garbage":
        path.write_bytes(np.random.default_rng(0).bytes(len(raw)))
    elif damage == "empty":
        path.write_bytes(b"")
    else:  # footer length points outside the file
        path.write_bytes(raw[:-8] + b"\xff\xff\xff\x7f" + raw[-4:])
    with pytest.raises(CorruptArtifactError, match=r"c\.parquet: .*dvc repro learn_source"):
        read_table(path, "learning_curves", producer="learn_source")


def test_error_survives_pickling():
    # Hydra's joblib launcher sends exceptions between processes
    import pickle
    err = SchemaError("a.parquet", "bad", "explore")
    again = pickle.loads(pickle.dumps(err))
    assert str(again) == str(err) and again.producer == "explore"


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.integers(-2**62, 2**62), st.floats(allow_nan=False),
                          st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=4),
                          st.one_of(st.none(), st.integers(0, 9))), max_size=20))
def test_property_samples_round_trip_exactly(tmp_path_factory, rows):
    data = {"domain": ["target"] * len(rows), "env": ["env2"] * len(rows),
            "seed": [r[0] for r in rows], "index": list(range(len(rows))),
            "state": [r[2] for r in rows], "x": [r[2] + [r[1]] for r in rows], "label": [r[3] for r in rows]}
    path = write_table(tmp_path_factory.mktemp("p") / "s.parquet", data, "samples")
    assert read_table(path, "samples").to_pydict() == data




def test_nan_is_stored_as_null_whatever_the_input_form(tmp_path):
    long = {"scenario": ["S1", "S1"], "agent": ["datlan_mf"] * 2, "seed": [0, 1],
            "metric": ["time_to_threshold"] * 2, "value": np.array([12.0, np.nan])}
    a = write_table(tmp_path / "a.parquet", long, "metrics")
    b = write_table(tmp_path / "b.parquet", pd.DataFrame(long), "metrics")
    assert a.read_bytes() == b.read_bytes()
    assert read_table(a, "metrics").column("value").to_pylist() == [12.0, None]
    assert np.isnan(read_frame(a, "metrics")["value"].iloc[1])


def test_nan_in_a_non_nullable_float_column_is_refused():
    data = _curves() | {"return": np.array([1.0, np.nan, 2.0, 3.0])}
    with pytest.raises(SchemaError, match="column 'return' .*holds 1 null or NaN values"):
        to_arrow(data, "learning_curves")


def test_metadata_may_hold_numpy_values(tmp_path):
    path = write_table(tmp_path / "m.parquet", _curves(), "learning_curves",
                       metadata={"seeds": np.arange(3), "alpha": np.float64(0.5)})
    assert read_metadata(path) == {"seeds": [0, 1, 2], "alpha": 0.5}


def test_empty_table_round_trips(tmp_path):
    empty = {c: [] for c in table_schema("samples").names} | {"state": np.zeros((0, 2))}
    table = read_table(write_table(tmp_path / "e.parquet", empty, "samples"), "samples")
    assert table.num_rows == 0 and table.schema.field("state").type == pa.list_(pa.float64())
