"""tools/run_tests.py, the README's test command: every test file runs once, in order, in a
few pytest processes; given its own selection it is one plain pytest run."""
from __future__ import annotations

import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def runner():
    spec = importlib.util.spec_from_file_location("run_tests", ROOT / "tools" / "run_tests.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("count, runs", [(1, 3), (7, 3), (9, 3), (100, 3), (5, 1), (3, 8)])
def test_the_groups_hold_every_file_once_in_order_and_none_is_empty(runner, count, runs):
    files = [f"tests/test_{i:03}.py" for i in range(count)]
    parts = runner.groups(files, runs)
    assert [f for part in parts for f in part] == files
    assert all(parts) and len(parts) == min(runs, count)
    assert max(map(len, parts)) - min(map(len, parts)) <= 1


def test_the_suites_own_files_are_all_found(runner):
    files = runner.test_files()
    assert "tests/test_run_tests.py" in [f.replace("\\", "/") for f in files]
    assert files == sorted(files) and len(files) > 50


@pytest.mark.parametrize("args, own", [
    ([], False), (["-q", "-x"], False), (["-p", "no:cacheprovider"], False),
    (["tests/test_run_tests.py"], True), (["tests/test_run_tests.py::test_x"], True),
    (["-k", "decode"], True), (["-kdecode"], True), (["-m", "slow"], True),
])
def test_a_selection_of_its_own_is_one_plain_run(runner, args, own):
    assert runner.selects_its_own(args) is own
