"""Conda env specs agree with the pins in pyproject.toml (rules and envs: workflow/test_rules)."""

from __future__ import annotations

import re
import tomllib

import yaml

from e2h_testing import REPO


def _pins() -> dict[str, str]:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    deps = project["dependencies"] + project["optional-dependencies"]["dev"]
    pins = {}
    for dep in deps:
        name, _, version = re.split(r"(==)", dep)
        assert version, f"{dep} is not pinned with =="
        pins[re.sub(r"\[.*\]", "", name).lower()] = version
    return pins


def test_torch_pin():
    assert _pins()["torch"] == "2.13.0"


def test_env_pins_match_pyproject():
    pins = _pins()
    env_files = sorted((REPO / "envs").glob("*.yaml"))
    assert env_files, "no conda env specs"
    for env_file in env_files:
        spec = yaml.safe_load(env_file.read_text())
        pip_section = next(d["pip"] for d in spec["dependencies"] if isinstance(d, dict))
        assert "-e .." in pip_section, f"{env_file.name}: does not install e2h"
        for requirement in pip_section:
            if requirement.startswith("-e"):
                continue
            name, version = requirement.split("==")
            name = re.sub(r"\[.*\]", "", name).lower()
            assert name in pins, f"{env_file.name}: {name} is not a pyproject dependency"
            assert pins[name] == version, (
                f"{env_file.name}: {name}=={version}, pyproject has {pins[name]}")
        assert "python=3.11" in spec["dependencies"]
