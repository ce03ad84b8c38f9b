"""Fixtures of the tablet tests: the lab page with its simulated walker, a map with a
place the walker cannot reach, and Starlette's TestClient (imported without its
deprecation warning about httpx, which pyproject turns into an error)."""

from __future__ import annotations

import warnings

import pytest

#: A 6 m x 4 m room whose "vault" is walled in: no path reaches it (thesis §3.3 must fail).
WALLED_MAP = """
name = "walled"
description = "a room with a walled-in corner"

[boundary]
polygon = [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]]

[[obstacles]]
name = "vault_west"
polygon = [[3.8, 1.8], [4.0, 1.8], [4.0, 4.0], [3.8, 4.0]]

[[obstacles]]
name = "vault_south"
polygon = [[3.8, 1.8], [6.0, 1.8], [6.0, 2.0], [3.8, 2.0]]

[places]
door = [1.0, 1.0]
window = [3.0, 3.0]
vault = [5.0, 3.0]
"""


@pytest.fixture
def walled_map(tmp_path):
    path = tmp_path / "walled.toml"
    path.write_text(WALLED_MAP, encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def test_client_class():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "Using httpx with starlette.testclient is deprecated"
        from starlette.testclient import TestClient
    return TestClient
