"""The disk cache of the report's experiments: keyed by everything, recomputed when unreadable."""

from __future__ import annotations

import pytest

from piezostage.experiments._cache import cached, reusing, source_digest


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("PIEZOSTAGE_CACHE_DIR", str(tmp_path))
    with reusing(True):  # as inside reproduce(reuse=True)
        yield tmp_path / "reproduce"


def test_without_reuse_every_call_computes_and_nothing_is_written(tmp_path, monkeypatch):
    # the default reproduction computes what it reports (reuse is opt-in: --reuse)
    monkeypatch.setenv("PIEZOSTAGE_CACHE_DIR", str(tmp_path))
    assert cached("demo", {"seed": 0}, lambda: 1) == 1
    assert cached("demo", {"seed": 0}, lambda: 2) == 2
    assert not (tmp_path / "reproduce").exists() or not any((tmp_path / "reproduce").rglob("*.pickle"))
    with reusing(True):
        assert cached("demo", {"seed": 0}, lambda: 3) == 3
        assert cached("demo", {"seed": 0}, lambda: 4) == 3  # read back
        with reusing(False):
            assert cached("demo", {"seed": 0}, lambda: 5) == 5  # nested off: computed
    assert cached("demo", {"seed": 0}, lambda: 6) == 6  # the switch is reset on leaving


def test_an_entry_is_read_back_and_keyed_by_its_inputs(cache_dir):
    calls = []

    def compute(v):
        def run():
            calls.append(v)
            return {"value": v}
        return run

    assert cached("demo", {"seed": 0}, compute(1)) == {"value": 1}
    assert cached("demo", {"seed": 0}, compute(2)) == {"value": 1}  # read, not recomputed
    assert cached("demo", {"seed": 1}, compute(3)) == {"value": 3}  # another seed: computed
    assert cached("other", {"seed": 0}, compute(4)) == {"value": 4}  # another kind
    assert calls == [1, 3, 4]
    assert len(list(cache_dir.glob("*/demo-*.pickle"))) == 2


def test_a_corrupt_entry_is_recomputed(cache_dir):
    cached("demo", {"seed": 0}, lambda: 1)
    (entry,) = cache_dir.glob("*/demo-*.pickle")
    entry.write_bytes(b"not a pickle")
    assert cached("demo", {"seed": 0}, lambda: 2) == 2
    assert cached("demo", {"seed": 0}, lambda: 3) == 2  # the rewritten entry


def test_the_cache_can_be_off(monkeypatch, tmp_path):
    monkeypatch.setenv("PIEZOSTAGE_CACHE_DIR", "off")
    assert cached("demo", {}, lambda: 1) == 1
    assert cached("demo", {}, lambda: 2) == 2
    assert not list(tmp_path.iterdir())


def test_the_key_holds_the_package_sources(cache_dir, monkeypatch):
    import piezostage.experiments._cache as mod

    d = source_digest()  # a 64-hex digest of the installed files, the same within a process
    assert len(d) == 64 and d == source_digest()
    cached("demo", {}, lambda: 1)
    monkeypatch.setattr(mod, "source_digest", lambda: "0" * 64)  # an edited source file
    assert cached("demo", {}, lambda: 2) == 2


def test_the_entries_of_old_code_versions_are_removed(cache_dir, monkeypatch):
    import os

    import piezostage.experiments._cache as mod

    for i in range(5):  # five versions of the code, one after the other
        monkeypatch.setattr(mod, "source_digest", lambda i=i: str(i) * 64)
        cached("demo", {}, lambda: 1)
        folder = mod.cache_folder()
        os.utime(folder, (1000.0 + i, 1000.0 + i))  # used in this order
    kept = sorted(p.name for p in cache_dir.iterdir())
    assert kept == [str(i) * 16 for i in (2, 3, 4)]  # the last three used


def test_a_digest_does_not_depend_on_shared_objects():
    import numpy as np

    from piezostage.experiments._cache import digest_of

    def key():
        return "".join(["rise", "_time"])  # a new string object each call

    k = key()
    shared = [{k: 1.0}, {k: 2.0}, np.arange(3.0)]  # one key object, as a fresh result has
    apart = [{key(): 1.0}, {key(): 2.0}, np.arange(3.0)]  # equal keys apart, as read back
    assert digest_of(shared) == digest_of(apart)
    assert digest_of(shared) != digest_of([{k: 1.0}, {k: 2.5}, np.arange(3.0)])
