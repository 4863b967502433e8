"""What the tests of the Python package share: the source tree, the build
that made the imported twip (its build/twip tool beside it)."""
import os
import pathlib
import sys

import pytest

import twip

SOURCE = pathlib.Path(__file__).resolve().parents[2]
# twip/_twip*.so lives in <build>/python/twip/
BUILD = pathlib.Path(twip._twip.__file__).resolve().parents[2]
sys.path.insert(0, str(SOURCE / "examples"))


@pytest.fixture(autouse=True)
def _in_source_tree(monkeypatch):
    """Scenario names relative to the source tree, as the tool's tests use them."""
    monkeypatch.chdir(SOURCE)


@pytest.fixture(scope="session")
def twip_tool():
    tool = BUILD / "twip"
    if not os.access(tool, os.X_OK):
        pytest.fail(f"{tool} is missing: build the tool (scripts/build.sh)")
    return tool
