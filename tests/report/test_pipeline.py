"""The report pipeline checks its step order when it is built: a step that needs an output no
earlier step produces is an error before anything runs (the steps pass typed outputs, not a
string-keyed store)."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from piezostage.experiments import STEPS, Context, Pipeline, PipelineError, Section, Step
from piezostage.stage import VirtualStage


@dataclass(frozen=True)
class _A:
    a: float


@dataclass(frozen=True)
class _B:
    b: int


def _make_a(ctx):
    return Section(key="make_a", title="", thesis_ref=""), _A(a=2.5)


def _make_b(ctx, *, a: float):
    return Section(key="make_b", title="", thesis_ref="", values={"a": a}), _B(b=int(2 * a))


def _use_ab(ctx, *, a: float, b: int):
    return Section(key="use_ab", title="", thesis_ref="", values={"sum": a + b})


MAKE_A = Step("make_a", "A", _make_a, _A)
MAKE_B = Step("make_b", "B", _make_b, _B)
USE_AB = Step("use_ab", "A+B", _use_ab)


def test_outputs_flow_to_the_steps_that_name_them():
    ctx = Context(seed=0, quick=True, stage=VirtualStage())
    sections = [s for _, s in Pipeline([MAKE_A, MAKE_B, USE_AB]).sections(ctx)]
    assert sections[1].values == {"a": 2.5}
    assert sections[2].values == {"sum": 2.5 + 5}


def test_an_input_produced_later_is_an_error_at_build_time():
    with pytest.raises(PipelineError, match=r"'use_ab' needs 'b'.*later step 'make_b'"):
        Pipeline([MAKE_A, USE_AB, MAKE_B])


def test_an_input_nobody_produces_is_an_error():
    with pytest.raises(PipelineError, match=r"'make_b' needs 'a'.*no step produces it"):
        Pipeline([MAKE_B])


def test_an_output_produced_twice_is_an_error():
    with pytest.raises(PipelineError, match="both produce 'a'"):
        Pipeline([MAKE_A, Step("again", "A again", _make_a, _A)])


def test_a_type_mismatch_between_producer_and_consumer_is_an_error():
    def wants_str(ctx, *, a: str):
        raise AssertionError("never run")

    with pytest.raises(PipelineError, match="takes 'a' as str, but step 'make_a' produces float"):
        Pipeline([MAKE_A, Step("w", "w", wants_str)])


def test_inputs_must_be_keyword_only():
    def positional(ctx, a: float):
        raise AssertionError("never run")

    with pytest.raises(PipelineError, match="keyword-only"):
        Pipeline([MAKE_A, Step("p", "p", positional)])


def test_a_step_must_return_its_declared_outputs():
    def wrong(ctx):
        return Section(key="w", title="", thesis_ref=""), _B(b=1)

    ctx = Context(seed=0, quick=True, stage=VirtualStage())
    with pytest.raises(PipelineError, match="returned _B, not its declared outputs _A"):
        list(Pipeline([Step("w", "w", wrong, _A)]).sections(ctx))


def test_the_thesis_pipeline_is_ordered_and_its_subsets_are_checked():
    # every input of the thesis's steps is produced by an earlier step (checked at import);
    # moving the verification before the FEM, or running it alone, is refused before any work
    keys = STEPS.keys
    assert keys.index("fem") < keys.index("design_verification")
    verify = next(s for s in STEPS if s.key == "design_verification")
    assert set(verify.inputs) == {"bridge", "fem_static", "stage_stroke"}
    moved = [s for s in STEPS if s is not verify]
    moved.insert(keys.index("fem"), verify)
    with pytest.raises(PipelineError, match="'design_verification' needs 'fem_static'"):
        Pipeline(moved)
    with pytest.raises(PipelineError, match="'design_verification' needs"):
        Pipeline([verify])
    tracking = next(s for s in STEPS if s.key == "tracking")
    with pytest.raises(PipelineError, match="'tracking' needs 'tracking_design'"):
        Pipeline([s for s in STEPS if s.key != "pi_zpetc"])
    assert "tracking_design" in tracking.inputs


def _fail(ctx, *, a: float):
    from piezostage import ParameterError

    raise ParameterError("a", a, "a value the step takes")


def _with_figure(ctx):
    from piezostage.plotting import plot_hinge_models

    fig = plot_hinge_models([0.1, 0.2], {"a": [0.01, 0.02]})
    return Section(key="figure", title="", thesis_ref="", figures=(("hinges", "", fig),))


def test_steps_apart_run_in_the_order_the_main_process_needs_them():
    from piezostage.experiments._beside import beside_steps
    from piezostage.experiments._steps import BESIDE

    # make_b takes make_a's output: apart only with it; use_ab (main) needs both first
    fig = Step("figure", "F", _with_figure)
    steps = [fig, MAKE_A, MAKE_B, USE_AB]
    assert [s.key for s in beside_steps(steps, {"figure", "make_a", "make_b"})] == \
        ["make_a", "make_b", "figure"]
    assert [s.key for s in beside_steps(steps, {"figure", "make_b"})] == ["figure"]  # no a
    # the thesis: the hysteresis model first (the control design waits for it), then what
    # the design verification takes, then the rest
    apart = [s.key for s in beside_steps(STEPS.steps, BESIDE)]
    assert apart == ["hysteresis", "bridge_model", "fem", "mechanism_choice", "optimisation",
                     "tracking_ranking"]


def test_steps_computed_beside_send_their_sections_outputs_and_figures():
    import os
    import sys

    from piezostage.experiments._beside import BesideProcess

    # can_fork() may be False in a test session that ran the GA's OpenMP loops: these steps
    # run none, their child may be forked anyway
    if not sys.platform.startswith("linux"):
        pytest.skip("forked children on Linux only")
    ctx = Context(seed=0, quick=True, stage=VirtualStage())
    got = []
    with BesideProcess([MAKE_A, MAKE_B, Step("figure", "F", _with_figure)], ctx,
                       got.extend) as child:
        assert child.wait_for(["b"]) in (["make_a", "make_b"], ["make_a", "make_b", "figure"])
        assert child.outputs["a"] == 2.5 and child.outputs["b"] == 5
        child.finish()
        assert child.sections["make_b"].values == {"a": 2.5}
        assert [name for name, _ in got] == ["hinges"]
        assert got[0][1].axes  # the figure itself, to be drawn here
        tmp = child._tmp
    assert not os.path.exists(tmp)  # the files it was sent through are removed


def test_an_error_in_a_step_computed_beside_is_raised_here():
    import sys

    from piezostage import ParameterError
    from piezostage.experiments._beside import BesideProcess

    if not sys.platform.startswith("linux"):
        pytest.skip("forked children on Linux only")
    ctx = Context(seed=0, quick=True, stage=VirtualStage())
    with BesideProcess([MAKE_A, Step("fail", "F", _fail)], ctx, lambda figs: None) as child:
        with pytest.raises(ParameterError, match="a value the step takes") as err:
            child.finish()
        assert "_fail" in str(err.value.__cause__)  # the child's traceback
        assert child._pid is None  # ended and reaped


def _write_file(ctx, *, a: float):
    from piezostage._atomic import atomic_write_text

    atomic_write_text(ctx.out_file, f"{a}\n")
    return Section(key="write", title="", thesis_ref="")


def test_a_file_written_beside_inside_a_staged_command_is_renamed_with_it(tmp_path):
    # a forked child inherits the command's held-back renames as a copy the parent never
    # sees: its writes (the design-model cache, a --reuse entry) were lost and their temporary
    # files left behind. Now the parent takes them over: renamed when the command succeeds,
    # removed when it fails
    import dataclasses
    import sys

    from piezostage._atomic import staged
    from piezostage.experiments._beside import BesideProcess

    if not sys.platform.startswith("linux"):
        pytest.skip("forked children on Linux only")

    @dataclasses.dataclass(frozen=True)
    class _Ctx(Context):
        out_file: object = None

    for fail in (False, True):
        target = tmp_path / f"entry-{fail}.txt"
        ctx = _Ctx(seed=0, quick=True, stage=VirtualStage(), out_file=target)
        try:
            with staged():
                with BesideProcess([MAKE_A, Step("write", "W", _write_file)], ctx,
                                   lambda figs: None) as child:
                    child.finish()
                assert not target.exists()  # held back until the command ends
                if fail:
                    raise RuntimeError("the command fails after the child's step")
        except RuntimeError:
            assert fail
        assert target.exists() == (not fail)
        if not fail:
            assert target.read_text() == "2.5\n"
        assert [p.name for p in tmp_path.iterdir() if p.name != target.name
                and not p.name.startswith("entry-")] == []  # no temporary file left
        assert not any(".tmp" in p.name for p in tmp_path.iterdir())


def test_no_process_to_be_had_leaves_nothing_behind(monkeypatch, tmp_path):
    # os.fork refused (memory, process limits): BesideProcess raises OSError with its pipe
    # closed and its folder removed; reproduce then computes everything in one process
    import os
    import tempfile

    from piezostage.experiments import _beside

    def refuse():
        raise OSError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.setattr(_beside.os, "fork", refuse)
    fds = len(os.listdir("/proc/self/fd")) if os.path.isdir("/proc/self/fd") else None
    ctx = Context(seed=0, quick=True, stage=VirtualStage())
    with pytest.raises(OSError, match="Resource temporarily"):
        _beside.BesideProcess([MAKE_A], ctx, lambda figs: None)
    assert list(tmp_path.iterdir()) == []
    if fds is not None:
        assert len(os.listdir("/proc/self/fd")) == fds
