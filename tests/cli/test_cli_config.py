"""TOML run configs: the writer round-trips through tomllib, the reader names what is wrong."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cummins.config import (
    coupling_key,
    dumps_toml,
    fit_options_from_config,
    parse_coupling_key,
    read_config,
    write_config,
)
from cummins.errors import FileFormatError

keys = st.text(min_size=1, max_size=12)
scalars = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=False),  # inf and -inf included; nan != nan has its own test
    st.booleans(),
    st.text(max_size=20),
)
values = st.one_of(scalars, st.lists(scalars, max_size=5))
tables = st.dictionaries(keys, values, max_size=6)


@settings(max_examples=60, deadline=None)
@given(st.dictionaries(keys, st.one_of(tables, st.dictionaries(keys, tables, max_size=2)),
                       max_size=4))
def test_writer_round_trips(data):
    # nested tables and any key or string text (quotes, backslashes, control characters)
    assert tomllib.loads(dumps_toml(data)) == data


def test_numbers_are_exact_and_special_floats_survive():
    data = {"fit": {"a": 0.1 + 0.2, "b": 1e-300, "c": math.inf, "d": -math.inf,
                    "e": math.nan, "f": np.float64(2.5), "g": np.int64(7),
                    "band": (0.05, np.float64(1.4)), "arr": np.array([1.0, 2.0])}}
    got = tomllib.loads(dumps_toml(data))["fit"]
    assert got["a"] == 0.1 + 0.2 and got["b"] == 1e-300  # repr round-trips every float64
    assert got["c"] == math.inf and got["d"] == -math.inf and math.isnan(got["e"])
    assert got["f"] == 2.5 and got["g"] == 7 and got["band"] == [0.05, 1.4]
    assert got["arr"] == [1.0, 2.0]


def test_none_is_left_out_and_tuple_keys_become_coupling_keys():
    text = dumps_toml({"fit": {"band": None, "order": {("Heave", "Heave"): 8,
                                                       ("body1__Surge", "body2__Pitch"): 4}}})
    assert "band" not in text
    got = tomllib.loads(text)
    assert got == {"fit": {"order": {"Heave,Heave": 8, "body1__Surge,body2__Pitch": 4}}}
    opts = fit_options_from_config(got)
    assert opts["order"] == {("Heave", "Heave"): 8, ("body1__Surge", "body2__Pitch"): 4}


def test_band_array_becomes_tuple():
    assert fit_options_from_config({"fit": {"band": [0.1, 1.2]}}) == {"band": (0.1, 1.2)}


def test_coupling_keys():
    assert parse_coupling_key(coupling_key("Heave", "Pitch")) == ("Heave", "Pitch")
    with pytest.raises(FileFormatError, match="is not 'influenced,radiating'"):
        parse_coupling_key("Heave")


def test_write_config_atomic_and_no_overwrite(tmp_path):
    p = tmp_path / "run.toml"
    write_config({"fit": {"max_order": 12}}, p)
    assert read_config(p) == {"fit": {"max_order": 12}}
    assert p.read_text().startswith("# cummins run configuration, written by cummins ")
    with pytest.raises(FileExistsError):
        write_config({"fit": {"max_order": 10}}, p)
    write_config({"fit": {"max_order": 10}}, p, overwrite=True)
    assert read_config(p)["fit"]["max_order"] == 10
    with pytest.raises(TypeError, match="fit.x: cannot write a object"):
        write_config({"fit": {"x": object()}}, tmp_path / "bad.toml")
    assert not (tmp_path / "bad.toml").exists()


def test_read_config_errors(tmp_path):
    p = tmp_path / "c.toml"
    with pytest.raises(FileFormatError, match="no such config file"):
        read_config(p)
    p.write_text("[fit]\nmax_order = 12\nband = [0.1 0.2]\n")
    with pytest.raises(FileFormatError, match=r"c.toml, line 3: is not valid TOML"):
        read_config(p)
    p.write_text("[fitting]\nmax_order = 12\n")
    with pytest.raises(FileFormatError, match=r"unknown table\(s\) \['fitting'\]"):
        read_config(p)
    p.write_text("fit = 3\n")
    with pytest.raises(FileFormatError, match="'fit' must be a table"):
        read_config(p)
    p.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(FileFormatError, match="UTF-8"):
        read_config(p)
