"""Property: whatever arguments the command line gets, it ends with valid output (exit 0) or
refuses them (exit 2) with exactly one line on stderr, never a traceback, within seconds.

Argument lists are drawn from every flag of the fast commands (``regions``, ``fixed-points``,
``simulate``, and the refusals of the long ones) with values that are numbers in every notation,
non-finite numbers, huge and tiny magnitudes, empty and non-numeric strings and bad paths. The runs
that would start legitimately long work are capped by flags appended last: ``simulate`` runs at
most ``N = 16`` to ``t_end = 0.05``, and a list that gives one of those flags before is refused
(a flag given twice is an error), which the property accepts like any refusal. The default run tries a few dozen lists (under 15 s); ``pytest -m
slow`` tries many more.
"""

import contextlib
import io
import json
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.cli import main

#: every timed call runs on compiled kernels, not on their first compilation
pytestmark = pytest.mark.usefixtures("compiled_kernels")

NUMBER_TOKENS = ["nan", "-nan", "inf", "-inf", "1e300", "-1e300", "1e-300", "-1e-3", "-0", "0",
                 "1", "-1", "0.5", "-.5", "1e6", "1e7", "-1e6", "8", "16", "7", "20001",
                 "99999999999999999999", "abc", "", "1,5", "0x10", "--", "-"]
PATH_TOKENS = ["/proc/x.png", "/nonexistent/x.png", ".", "x.xyz", "/proc/x", "/dev/null",
               "/tmp"]


def _number_text():
    finite = st.floats(min_value=-1e9, max_value=1e9, allow_nan=False, allow_infinity=False)
    plausible = st.sampled_from(["0.1", "0.5", "1", "2", "-0.5", "1e-3", "12", "0"])
    return st.one_of(plausible, plausible, plausible, st.sampled_from(NUMBER_TOKENS),
                     finite.map(repr),
                     finite.map(lambda x: f"{x:e}"), st.integers(-10**7, 10**7).map(str))


#: command -> (flags with a numeric value, flags with a path value, switch flags, capping flags)
COMMANDS = {
    "regions": (["--kappa", "--load", "--chi"], [], ["--json"], ["--chi"]),
    "fixed-points": (["--kappa", "--load", "--chi", "--mu"], [], ["--json"], []),
    "simulate": (["--mu", "--chi", "--sigma", "--kappa", "--load", "--n", "--g0", "--noise",
                  "--seed", "--rtol", "--atol", "--core-radius", "--t-end"],
                 ["--plot"], ["--json"], []),
    # long commands: only refusals are tried (a bad value is appended last, so every list fails)
    "boundary": (["--sigma", "--chi", "--kappa", "--load", "--n", "--tol", "--jobs"], ["--plot"],
                 ["--json", "--survival"], []),
    "diagrams": ([], ["--out"], ["--json"], []),
    "bench": (["--repeat"], [], ["--json"], []),
}
#: flags that end every list of a long command: a value that is always refused
REFUSE_LAST = {"boundary": ["--sigma", "0", "--chi", "1", "--n", "3"],
               "diagrams": ["--out", "/proc/x"],
               "bench": ["reduced", "--repeat", "0"]}
CAP = {"simulate": ["--n", "16", "--t-end", "0.05", "--accuracy", "fast"],
       "fixed-points": [], "regions": []}
REQUIRED = {"regions": ["--chi", "1"], "fixed-points": ["--chi", "1", "--mu", "0.1"]}


@st.composite
def argument_lists(draw):
    command = draw(st.sampled_from(sorted(COMMANDS)))
    numeric, paths, switches, _ = COMMANDS[command]
    argv = [command]
    if command in REQUIRED and draw(st.booleans()):
        argv += REQUIRED[command]
    for _ in range(draw(st.integers(0, 4))):
        kind = draw(st.sampled_from(["number", "path", "switch", "bogus"]))
        if kind == "number" and numeric:
            argv += [draw(st.sampled_from(numeric)), draw(_number_text())]
        elif kind == "path" and paths:
            argv += [draw(st.sampled_from(paths)), draw(st.sampled_from(PATH_TOKENS))]
        elif kind == "switch":
            argv.append(draw(st.sampled_from(switches)))
        elif kind == "bogus":
            argv.append(draw(st.sampled_from(["--bogus", "-x", "extra", "--mu=-1e-3"])))
    argv += REFUSE_LAST.get(command, CAP.get(command, []))
    return argv


def check_one(argv):
    out, err = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    seconds = time.perf_counter() - start
    out, err = out.getvalue(), err.getvalue()
    assert "Traceback" not in err and "internal error" not in err, (argv, err)
    assert "Warning" not in err, (argv, err)
    assert seconds < 10.0, (argv, seconds)
    if status == 0:
        assert argv[0] not in REFUSE_LAST, argv
        assert out.strip(), argv
        if "--json" in argv:
            json.loads(out)  # one object, strict JSON (no NaN)
            assert out.count("\n") == 1
        assert "error" not in err, (argv, err)
    else:
        assert status == 2, (argv, status, err)
        assert err.count("\n") == 1 and err.startswith("error: "), (argv, err)
        if "--json" in argv:
            payload = json.loads(out)
            assert set(payload) == {"error", "argument"}
        else:
            assert out == ""


@settings(max_examples=40)
@given(argument_lists())
def test_the_command_line_refuses_or_answers(argv):
    check_one(argv)


@pytest.mark.slow
@settings(max_examples=1500)
@given(argument_lists())
def test_the_command_line_refuses_or_answers_long(argv):
    check_one(argv)
