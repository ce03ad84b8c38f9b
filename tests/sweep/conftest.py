"""Fixtures of the sweep tests: small sweep files next to a copy-free scenario path."""

import textwrap
from pathlib import Path

import pytest
from sweep_data import SCENARIOS, TINY


@pytest.fixture
def write_sweep(tmp_path):
    """``write_sweep(body, name="sweep.toml")``: a sweep file in ``tmp_path`` whose
    ``scenario`` is the braking scenario of §5.3.2 (``scenario = ...`` is prepended
    unless the body sets it)."""

    def write(body: str, name: str = "sweep.toml") -> Path:
        body = textwrap.dedent(body)
        if "scenario =" not in body:
            body = f'scenario = "{SCENARIOS / "braking_section_5_3_2.toml"}"\n' + body
        path = tmp_path / name
        path.write_text(body, encoding="utf-8")
        return path

    return write





@pytest.fixture
def tiny(write_sweep):
    """The path of the :data:`TINY` sweep file."""
    return write_sweep(TINY)
