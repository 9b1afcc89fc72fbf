"""Shared fixtures: scenes composed from the shipped env configs, the way the CLI composes them."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


def load_env_config(name: str, overrides: list[str] | None = None):
    from leaper.config import scene_config

    return scene_config(name, overrides or ())


def load_scene(name: str, overrides: list[str] | None = None):
    from leaper.scene import Scene

    return Scene.from_config(load_env_config(name, overrides))


@pytest.fixture(scope="session")
def scene1():
    return load_scene("env1")


@pytest.fixture(scope="session")
def scene2():
    return load_scene("env2")


@pytest.fixture(scope="session")
def scene3():
    return load_scene("env3")
