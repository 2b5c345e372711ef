"""Thrust profile tables and their catapult-profile/1 files (catapult/model/profiles.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from catapult.model.profiles import FORMAT, Axis, ProfileError, ProfileTable, Quantity, load_profile


def test_interpolation_is_linear_and_held_beyond_the_ends() -> None:
    table = ProfileTable("time_s", "thrust_N", [0.0, 1.0, 3.0], [100.0, 50.0, 50.0])
    # Expected values by hand: linear between knots (np.interp semantics), constant outside.
    assert table(0.5) == pytest.approx(75.0, abs=1e-12)
    assert table(-1.0) == pytest.approx(100.0, abs=1e-12)
    assert table(10.0) == pytest.approx(50.0, abs=1e-12)
    assert table.axis is Axis.TIME and table.quantity is Quantity.THRUST


def test_file_round_trip_is_exact(tmp_path) -> None:
    table = ProfileTable("position_m", "acceleration_mps2", np.linspace(0, 8, 5), [1.0, 2.0, 3.0, 2.0, 1.0],
                         uav_thrust_N=8.0, meta={"by": "test"})
    path = table.save(tmp_path / "p.json")
    back = load_profile(path)
    assert json.loads(path.read_text())["format"] == FORMAT
    np.testing.assert_array_equal(back.knots, table.knots)
    np.testing.assert_array_equal(back.values, table.values)
    assert back.uav_thrust_N == 8.0 and back.meta == {"by": "test"}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"format": "other"}, "format = 'other'"),
        ({"axis": "speed"}, "axis = 'speed'"),
        ({"knots": [0.0, 0.0]}, "strictly increasing"),
        ({"values": [1.0]}, "one per knot"),
        ({"values": [1.0, float("nan")]}, "values[1]"),
        ({"extra": 1}, "unknown key"),
        ({"knots": "abc"}, "expected a list of numbers"),
        ({"knots": [-0.1, 1.0]}, "knots[0] = -0.1 s: expected a time >= 0"),
        ({"axis": "position_m", "knots": [-2.0, 1.0]}, "knots[0] = -2 m: expected a position along the rails >= 0"),
        ({"values": ["80", 2.0]}, 'values[0] = "80": expected a number, not a string'),
        ({"knots": [0.0, True]}, "knots[1] = true: expected a number, not true/false"),
        ({"uav_thrust_N": "8"}, 'uav_thrust_N = "8": expected a number, not a string'),
    ],
)
def test_bad_files_name_the_field(tmp_path, change, message) -> None:
    data = {"format": FORMAT, "axis": "time_s", "quantity": "thrust_N", "knots": [0.0, 1.0], "values": [1.0, 2.0]}
    data.update(change)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ProfileError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_profile(path)


def test_missing_and_unparsable_files(tmp_path) -> None:
    with pytest.raises(ProfileError, match="does not exist"):
        load_profile(tmp_path / "none.json")
    bad = tmp_path / "broken.json"
    bad.write_text("{")
    with pytest.raises(ProfileError, match="not valid JSON"):
        load_profile(bad)


def test_save_does_not_leave_partial_files(tmp_path) -> None:
    path = tmp_path / "p.json"
    ProfileTable("time_s", "thrust_N", [0.0], [1.0]).save(path)
    ProfileTable("time_s", "thrust_N", [0.0], [2.0]).save(path)
    assert [p.name for p in tmp_path.iterdir()] == ["p.json"]
    assert load_profile(path).values[0] == 2.0


def test_a_file_that_is_not_utf8_is_refused(tmp_path) -> None:
    path = tmp_path / "latin1.json"
    text = json.dumps({"format": FORMAT, "axis": "time_s", "quantity": "thrust_N", "knots": [0.0], "values": [1.0],
                       "meta": {"by": "Müller"}}, ensure_ascii=False)
    path.write_bytes(text.encode("latin-1"))  # ü is the single byte 0xfc in Latin-1, invalid as UTF-8
    offset = text.encode("latin-1").index(b"\xfc")
    with pytest.raises(ProfileError, match=f"not UTF-8 text \\(byte 0xfc at offset {offset}\\)"):
        load_profile(path)


def test_a_bad_profile_exits_2_through_the_cli(tmp_path, capsys) -> None:
    from catapult.cli import main

    path = tmp_path / "binary.json"
    path.write_bytes(b"\xff\xfe{}")
    assert main(["simulate", "--profile", str(path), "--json"]) == 2
    err = capsys.readouterr().err
    assert err == (f"catapult simulate: profile file {path}: not UTF-8 text (byte 0xff at offset 0): expected a "
                   "catapult-profile/1 JSON file\n")


def test_a_key_given_twice_is_refused_naming_it(tmp_path) -> None:
    # Issue 21, item 7: json.loads keeps the last of two equal keys, so a profile whose "values" were pasted twice
    # ran with the second list silently; TOML refuses duplicates, and so does the profile reader.
    path = ProfileTable("time_s", "thrust_N", [0.0, 1.0], [100.0, 50.0]).save(tmp_path / "p.json")
    text = path.read_text()
    assert text.count('"values"') == 1
    path.write_text(text.replace('"values":', '"values": [1.0, 2.0], "values":'))
    assert json.loads(path.read_text())["values"] == [100.0, 50.0]  # what the plain reader made of it
    with pytest.raises(ProfileError, match=rf"^profile file {path}: the key 'values' is given twice") as info:
        load_profile(path)
    assert "expected each key once" in str(info.value)
    path.write_text('{"format": "catapult-profile/1", "meta": {"by": "a", "by": "b"}}')  # also in a nested object
    with pytest.raises(ProfileError, match="the key 'by' is given twice"):
        load_profile(path)
