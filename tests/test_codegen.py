"""The committed generated module matches a fresh generation from the sympy derivations, and
importing the numeric layer does not import sympy."""

import subprocess
import sys

from symbolic import codegen


def test_generated_module_is_up_to_date():
    fresh = codegen.build_source()
    committed = codegen.GENERATED_PATH.read_text()
    assert committed == fresh, "run `python -m symbolic.codegen` and commit the result"


def test_numeric_layer_does_not_import_sympy():
    code = ("import sys, analysis.reduced.regions, analysis.reduced.fixed_points, symbolic._generated; "
            "print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_generated_scalar_module_is_up_to_date():
    fresh = codegen.build_scalar_source()
    committed = codegen.SCALAR_PATH.read_text()
    assert committed == fresh, "run `python -m symbolic.codegen` and commit the result"
