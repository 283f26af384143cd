"""Shared fixtures: the default virtual stage (built once per session), and a session cache
directory for the identified design models (so that no test reads or writes the user's
cache, and the identification runs once per seed per session)."""

import os

import pytest

from piezostage.stage import VirtualStage


@pytest.fixture(scope="session", autouse=True)
def design_model_cache(tmp_path_factory):
    from piezostage.control import CACHE_ENV

    path = tmp_path_factory.mktemp("piezostage-cache")
    old = os.environ.get(CACHE_ENV)
    os.environ[CACHE_ENV] = str(path)
    yield path
    if old is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = old


@pytest.fixture(scope="session")
def stage() -> VirtualStage:
    return VirtualStage()
