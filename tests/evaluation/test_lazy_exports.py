"""The evaluation package resolves its public names on first use."""

import subprocess
import sys

import valvewatch.evaluation as evaluation


def test_every_public_name_has_a_home_and_resolves():
    assert set(evaluation.__all__) == set(evaluation._WHERE)
    for name in evaluation.__all__:
        assert getattr(evaluation, name) is not None, name


def test_an_unknown_name_is_an_attribute_error():
    try:
        evaluation.no_such_name  # noqa: B018
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("an unknown name resolved")


def test_importing_the_package_imports_none_of_its_heavy_modules():
    code = (
        "import sys, valvewatch.evaluation\nprint('scipy' in sys.modules, 'numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
