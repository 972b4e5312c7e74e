import matplotlib

matplotlib.use("Agg")

import pytest

from seapilot import registry


@pytest.fixture(autouse=True)
def _registry_as_it_was():
    """Each test sees the registry as the suite started: what a test, a docs block or a
    plugin registers (``docs/architecture.md`` registers ``nomoto_pd``) is undone after it,
    so it never changes another test's names or spellings."""
    with registry.isolated():
        yield


def pytest_collection_modifyitems(config, items):
    """The groups of ``--dist loadgroup`` (``addopts`` in pyproject.toml): each test file is
    one group, as ``--dist loadfile`` would keep it (its module fixtures built once), except
    the docs test, where each page is a group of its own. The pages' blocks are a third of
    the suite's time, and in one group they kept one worker busy after the other was done;
    a page's blocks stay together, in order, because each follows the ones above it."""
    for item in items:
        callspec = getattr(item, "callspec", None)
        block = callspec.params.get("block") if callspec is not None else None
        page = getattr(block, "page", None)
        group = item.path.name if page is None else f"{item.path.name}::{page.name}"
        item.add_marker(pytest.mark.xdist_group(group))
