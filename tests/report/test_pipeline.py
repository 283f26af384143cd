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
