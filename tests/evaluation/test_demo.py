"""The demo's job as a library function: a typed result with what the demo prints and writes."""

from __future__ import annotations

import pytest

from valvewatch._errors import ParameterError
from valvewatch.evaluation import DEMO_STEPS, DemoResult, run_demo


@pytest.fixture(scope="module")
def result() -> tuple[DemoResult, list[str]]:
    lines: list[str] = []
    return run_demo(seed=0, trials=2, progress=lines.append), lines


@pytest.mark.slow
def test_the_result_holds_the_three_records_and_their_verdicts(result):
    res, lines = result
    assert [d.name for d in res.detections] == ["healthy", "friction", "offset"]
    for d in res.detections:
        # the fault starts at a window boundary: every window is before or after it
        assert d.windows_before + d.windows_after == d.result.n_windows == 20
        assert d.faulty_before + d.faulty_after == int(d.result.faulty.sum())
        assert d.u.shape == d.y.shape == (3200,)
    friction = res.detections[1]
    assert friction.faulty_after >= 8 and friction.faulty_before <= 1
    assert res.detections[0].faulty_before + res.detections[0].faulty_after <= 2
    assert sum(line.startswith(f"[{i}/{DEMO_STEPS}]") for i in range(1, 7) for line in lines) == 6


@pytest.mark.slow
def test_the_summary_and_the_printed_table_agree(result):
    res, _ = result
    s = res.summary({"model": "model.json"}, 1.5)
    assert s["seed"] == 0 and s["elapsed_s"] == 1.5 and s["files"] == {"model": "model.json"}
    assert s["detector"]["rule"] == "one-class"
    assert s["detector"]["threshold"] == pytest.approx(res.rule.threshold_)
    text = res.detection_text()
    for d in res.detections:
        row = s["detection"][d.name]
        assert (
            f"{row['faulty_windows_after_160_s']}/10 after"
            in text.splitlines()[1 + [x.name for x in res.detections].index(d.name)]
        )
    assert s["table1"]["seed"] == 0 and len(s["table1"]["rows"]) == 3


@pytest.mark.parametrize(("kw", "name"), [({"trials": 3}, "trials"), ({"seed": -1}, "seed")])
def test_bad_arguments_name_the_parameter(kw, name):
    with pytest.raises(ParameterError, match=f"'{name}' parameter of run_demo") as exc:
        run_demo(**kw)
    assert exc.value.params == (name,)
