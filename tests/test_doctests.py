"""Run the examples in the docstrings of the listed modules as tests.

Only the modules in ``MODULES`` are collected (not ``--doctest-modules`` on the whole tree), so
each package's owner adds its modules once their examples run. Every listed module must hold at
least one example, so an emptied docstring cannot pass unnoticed.
"""

from __future__ import annotations

import doctest
import importlib

import numpy as np
import pytest

MODULES = [
    "piezostage._json",
    "piezostage.control._discrete",
    "piezostage.control._shaper",
    "piezostage.control._zpetc",
    "piezostage.data._records",
    "piezostage.design",
    "piezostage.design._bridge",
    "piezostage.design._decision",
    "piezostage.design._hinges",
    "piezostage.design._matching",
    "piezostage.design._optimize",
    "piezostage.experiments._demo",
    "piezostage.experiments._ranking",
    "piezostage.experiments._reproduce",
    "piezostage.fem._static",
    "piezostage.fem._verify",
    "piezostage.hysteresis._bouc_wen",
    "piezostage.hysteresis._prandtl_ishlinskii",
    "piezostage.identification._bouc_wen_id",
    "piezostage.identification._frf",
    "piezostage.identification._frf_file",
    "piezostage.identification._prandtl_ishlinskii_id",
    "piezostage.identification._tf_fit",
    "piezostage.identification._validation",
    "piezostage.metrics._metrics",
    "piezostage.plotting",
    "piezostage.report._html",
    "piezostage.runtime._export",
    "piezostage.runtime._params",
    "piezostage.runtime._runner",
    "piezostage.signals._signals",
    "piezostage.stage._parameters",
    "piezostage.stage._twin",
]


def _examples():
    finder = doctest.DocTestFinder(exclude_empty=True)
    for name in MODULES:
        mod = importlib.import_module(name)
        tests = [t for t in finder.find(mod, name) if t.examples]
        if not tests:
            yield pytest.param(name, None, id=f"{name}:no-examples")
        for t in tests:
            yield pytest.param(name, t, id=t.name)


@pytest.mark.parametrize(("module", "test"), list(_examples()))
def test_docstring_example(module, test, tmp_path, monkeypatch):
    assert test is not None, f"{module} lists no docstring example"
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    with np.printoptions(legacy="1.25"):  # numpy scalars print as plain numbers
        runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
        report: list[str] = []
        runner.run(test, out=report.append)  # doctest swaps sys.stdout while it runs
    assert runner.failures == 0, "".join(report)
