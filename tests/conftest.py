"""Fixtures: the session's generator (each robot generated and compiled once per run) and
the binding's build cache kept out of the user's home. Shared helpers live in helpers.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from helpers import Generator


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``--dist loadgroup``) a test that uses a fixture built once per
    module runs where that fixture was built: each module's such tests are one group,
    named after the module; the other tests spread one by one."""
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info and any(d.scope == "module" for defs in info.name2fixturedefs.values() for d in defs):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))


@pytest.fixture(scope="session")
def generator(tmp_path_factory) -> Generator:
    """One per run: under pytest-xdist every worker's generator works in one shared folder
    beside the workers' own temporary folders (Generator locks what it makes there)."""
    import os

    if os.environ.get("PYTEST_XDIST_WORKER"):
        return Generator(tmp_path_factory.getbasetemp().parent / "generated")
    return Generator(tmp_path_factory.mktemp("generated"))


@pytest.fixture(scope="session", autouse=True)
def binding_cache(tmp_path_factory) -> Path:
    """The binding's build cache, kept out of the user's ~/.cache during the tests."""
    import os

    cache = tmp_path_factory.mktemp("binding_cache")
    previous = os.environ.get("OSC_CODEGEN_CACHE")
    os.environ["OSC_CODEGEN_CACHE"] = str(cache)
    yield cache
    if previous is None:
        del os.environ["OSC_CODEGEN_CACHE"]
    else:
        os.environ["OSC_CODEGEN_CACHE"] = previous
