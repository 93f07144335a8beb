"""Meta-tests that keep the public API honest, and the docstring examples running."""

import doctest
import importlib
import inspect
import pkgutil

import pytest

import rrarm

MODULES = [importlib.import_module(m.name) for m in pkgutil.walk_packages(rrarm.__path__, prefix="rrarm.")
           if m.name != "rrarm.__main__"]  # fmt: skip


def test_public_names_exist_and_are_documented():
    for name in rrarm.__all__:
        obj = getattr(rrarm, name)
        if callable(obj):
            assert inspect.getdoc(obj), f"rrarm.{name} has no docstring"


def test_public_functions_document_their_parameters():
    for name in rrarm.__all__:
        obj = getattr(rrarm, name)
        if inspect.isfunction(obj) and inspect.signature(obj).parameters:
            assert "Parameters" in inspect.getdoc(obj), f"rrarm.{name} lacks a Parameters section"


def test_public_methods_of_the_arm_are_documented():
    for name, member in inspect.getmembers(rrarm.RRArm):
        if not name.startswith("_") and (inspect.isfunction(member) or isinstance(member, property)):
            assert inspect.getdoc(member), f"RRArm.{name} has no docstring"


def test_every_module_declares_all_and_has_a_docstring():
    for module in MODULES:
        assert module.__doc__, module.__name__
        if module.__name__ != "rrarm.cli":
            assert hasattr(module, "__all__"), module.__name__


def test_numerics_do_not_import_plotting():
    import subprocess
    import sys

    code = "import sys, rrarm; rrarm.run_scenario; print('matplotlib' in sys.modules, 'sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False False"


def test_unknown_keywords_are_rejected():
    arm = rrarm.RRArm()
    with pytest.raises(TypeError):
        rrarm.RRArm(mass=1.0)
    with pytest.raises(TypeError):
        rrarm.Circle(centre=(1.0, 1.0))
    with pytest.raises(TypeError):
        rrarm.OperationalSpaceController(arm, rrarm.Circle(), gain=1.0)


# rrarm.model.symbolic's examples derive the model with SymPy (7 s): slow tier, as the other SymPy cross-checks;
# rrarm.analysis.batch's compile the vectorized kernel (13 to 20 s on a new machine, which the fast tier's exercise
# sweep in test_batch_verdicts.py compiles too).
_SLOW_EXAMPLES = ("rrarm.model.symbolic", "rrarm.analysis.batch")


@pytest.mark.parametrize("module", [pytest.param(m, marks=pytest.mark.slow) if m.__name__ in _SLOW_EXAMPLES
                                    else m for m in MODULES], ids=lambda m: m.__name__)  # fmt: skip
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


def test_docstring_examples_exist():
    total = sum(len(doctest.DocTestFinder().find(m)) for m in MODULES)
    examples = sum(len(t.examples) for m in MODULES for t in doctest.DocTestFinder().find(m))
    assert total > 0 and examples >= 10


def test_import_rrarm_and_help_load_no_heavy_package():
    # scipy.optimize (via scipy.integrate), matplotlib, numba and sympy are loaded by what needs them.
    import subprocess
    import sys

    heavy = ("scipy.optimize", "scipy.integrate", "matplotlib", "numba", "sympy")
    probe = ("import sys, contextlib, io\nimport rrarm\nfrom rrarm.cli import build_parser\n"
             "with contextlib.redirect_stdout(io.StringIO()):\n    build_parser().format_help()\n"
             f"print([m for m in {heavy!r} if m in sys.modules])")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out
