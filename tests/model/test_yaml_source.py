"""carve's one YAML reader: located nodes for contracts and properties, plain located data for configurations."""

from __future__ import annotations

from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.model.yaml_source import Located, YMap, load_data, load_yaml


def test_plain_data_keeps_the_line_of_every_key_and_nested_mappings_too(tmp_path: Path) -> None:
    path = tmp_path / "config.yaml"
    path.write_text("host: 127.0.0.1\nservers:\n  - {name: /go, port: 0}\n  - name: /walk\n    args: {n: 3}\n")
    data = load_data(path)
    assert isinstance(data, Located) and data == {"host": "127.0.0.1", "servers": [
        {"name": "/go", "port": 0}, {"name": "/walk", "args": {"n": 3}}]}
    assert data.lines == {"host": 1, "servers": 2} and str(data.where("servers")) == f"{path}:2"
    walk = data["servers"][1]
    assert isinstance(walk, Located) and walk.line == 4 and str(walk.where("args")) == f"{path}:5"


def test_plain_data_merges_keys_shares_aliases_and_reads_an_empty_file_as_nothing(tmp_path: Path) -> None:
    path = tmp_path / "config.yaml"
    path.write_text("base: &b {x: 1, y: 2}\nmine:\n  <<: *b\n  z: 3\nsame: *b\n")
    data = load_data(path)
    assert data["mine"] == {"x": 1, "y": 2, "z": 3} and data["same"] is data["base"]
    path.write_text("# nothing yet\n")
    assert load_data(path) is None


@pytest.mark.parametrize("text, where, message", [
    ("/go: a\n/go: b\n", ":2", "duplicate key '/go' (first at line 1)"),
    ("9001: a\n", ":1", "keys must be text"),
    ("a: [1\n", ":2:1", "not valid YAML"),
    ("a: !custom 1\n", ":1:4", "not valid YAML: could not determine a constructor for the tag '!custom'"),
    ("r: &r [*r]\n", ":1:4", "not valid YAML: found unconstructable recursive node"),
])
def test_plain_data_errors_are_located(tmp_path: Path, text: str, where: str, message: str) -> None:
    path = tmp_path / "config.yaml"
    path.write_text(text)
    with pytest.raises(CarveError) as error:
        load_data(path)
    assert str(error.value.location) == f"{path}{where}" and message in error.value.message


def test_both_readings_of_one_file_report_a_file_that_cannot_be_read(tmp_path: Path) -> None:
    missing = tmp_path / "missing.yaml"
    with pytest.raises(CarveError, match="cannot read the file: No such file"):
        load_data(missing)
    with pytest.raises(CarveError, match=f"cannot read {missing}: No such file"):
        load_yaml(missing)
    missing.write_text("")
    assert isinstance(load_yaml(missing), YMap)


def test_a_located_text_keeps_its_location_through_pickle_as_worker_processes_receive_it() -> None:
    import pickle

    from carve.errors import SourceLocation
    from carve.model.yaml_source import LocatedText

    text = LocatedText("battery > 20", SourceLocation("c.yaml", 4, 11), "    requires: battery > 20")
    again = pickle.loads(pickle.dumps(text))
    assert again == "battery > 20" and isinstance(again, LocatedText)
    assert (again.location, again.source_line) == (text.location, text.source_line)
