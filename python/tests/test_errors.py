"""Bad input raises passreg.InputError (a ValueError) with the command line's message;
never a panic, never a crash of the interpreter."""

import subprocess
import sys
import textwrap

import pytest

import passreg
from conftest import refused_alike

PAPER_SENSORS = "id,x,y,sigma_deg,bias_deg\nA,300,-200,0.5,-4\nB,80,75,1,7\nC,0,-200,1,-7\n"


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_input_error_is_a_value_error():
    assert issubclass(passreg.InputError, ValueError)
    assert passreg.InputError.__module__ == "passreg"


@pytest.mark.parametrize(
    "sensors, measurements",
    [
        (PAPER_SENSORS, "scan,sensor,azimuth_deg\n1,A,10\n1,B,abc\n"),
        (PAPER_SENSORS, "scan,sensor,azimuth_deg\n1,A,10\n1,Z,20\n"),
        (PAPER_SENSORS, "scan,sensor,azimuth_deg\n1,A,10\n1,A,11\n"),
        (PAPER_SENSORS, "scan,sensor,azimuth_deg\n1.5,A,10\n"),
        (PAPER_SENSORS, "scan,sensor\n1,A\n"),
        (PAPER_SENSORS, "scan,sensor,azimuth_deg\n"),
        (PAPER_SENSORS, "scan,sensor,azimuth_deg\n1,A,nan\n"),
        ("id,x,y,sigma_deg\nA,0,0,0\n", "scan,sensor,azimuth_deg\n1,A,1\n"),
        ("id,x,y,sigma_deg\nA,1e15,0,1\n", "scan,sensor,azimuth_deg\n1,A,1\n"),
        ("id,x,y,sigma_deg\nA,0,0,1\nA,1,1,1\n", "scan,sensor,azimuth_deg\n1,A,1\n"),
        ("", "scan,sensor,azimuth_deg\n1,A,1\n"),
        # Valid files the biases of which are not observable.
        ("id,x,y,sigma_deg\nA,0,0,1\nB,10,0,1\n", "scan,sensor,azimuth_deg\n1,A,1\n1,B,2\n"),
        (PAPER_SENSORS, "scan,sensor,azimuth_deg\n1,A,10\n1,B,20\n2,A,10\n2,C,30\n"),
    ],
)
@pytest.mark.parametrize("method", ["ml", "mmlr"])
def test_file_errors_carry_the_cli_message(cli, tmp_path, sensors, measurements, method):
    s = write(tmp_path, "sensors.csv", sensors)
    m = write(tmp_path, "measurements.csv", measurements)
    expected = cli.error("estimate", "--sensors", s, "--measurements", m, "--method", method)
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(s, m, method)
    assert str(e.value) == expected


def test_missing_file(cli, tmp_path):
    s = tmp_path / "nope.csv"
    m = write(tmp_path, "m.csv", "scan,sensor,azimuth_deg\n1,A,1\n")
    expected = cli.error("estimate", "--sensors", s, "--measurements", m)
    with pytest.raises(passreg.InputError) as e:
        passreg.estimate(s, m)
    assert str(e.value) == expected
    assert "nope.csv" in expected


@pytest.mark.parametrize(
    "options, flags, message",
    [
        ({"epsilon_deg": 0.0}, ["--epsilon-deg", "0"], "invalid parameter epsilon_deg: "),
        ({"epsilon_deg": float("nan")}, ["--epsilon-deg", "NaN"], "invalid parameter epsilon_deg: "),
        ({"min_crossing_deg": 95.0}, ["--min-crossing-deg", "95"], "invalid parameter min_crossing_deg: "),
        ({"max_iterations": 0}, ["--max-iterations", "0"], "invalid parameter max_iterations: "),
        ({"primary": "A,A"}, ["--primary", "A,A"], "invalid parameter primary: "),
        ({"primary": ["A", "Q"]}, ["--primary", "A,Q"], "invalid parameter primary: "),
        ({"primary": "A"}, ["--primary", "A"], "invalid parameter primary: "),
    ],
)
def test_bad_option_values_name_the_keyword(cli, data, options, flags, message):
    files = data["paper"]
    with pytest.raises(passreg.InputError, match="^" + message) as e:
        passreg.estimate(files["sensors"], files["measurements"], "mlr", **options)
    # The same complaint as the command line's, about the same option.
    expected = cli.error("estimate", "--sensors", files["sensors"], "--measurements",
                         files["measurements"], "--method", "mlr", *flags)
    refused_alike(e.value, expected, next(iter(options)))
    assert expected.startswith("invalid parameter " + flags[0] + ": ")
    assert expected.removeprefix("invalid parameter " + flags[0]) == str(e.value).removeprefix(message[:-2])


@pytest.mark.parametrize(
    "options",
    [{"epsilon_deg": "small"}, {"max_iterations": -1}, {"max_iterations": 2.5}, {"primary": 3},
     {"robust": "yes"}, {"strict": 1}],
)
def test_options_of_the_wrong_type_are_input_errors(data, options):
    files = data["paper"]
    (name,) = options
    with pytest.raises(passreg.InputError, match=f"^invalid parameter {name}: "):
        passreg.estimate(files["sensors"], files["measurements"], "mlr", **options)


def test_unknown_keyword_and_method(data):
    files = data["paper"]
    with pytest.raises(TypeError, match="unexpected keyword argument 'epsilon'"):
        passreg.estimate(files["sensors"], files["measurements"], epsilon=1.0)
    with pytest.raises(passreg.InputError, match='unknown method "newton"'):
        passreg.estimate(files["sensors"], files["measurements"], "newton")


@pytest.mark.parametrize("bad", [None, 3, 2.5, b"bytes", ["a", "b"], object()])
def test_tables_of_the_wrong_kind_are_type_errors(data, bad):
    with pytest.raises(TypeError):
        passreg.estimate(bad, data["paper"]["measurements"])
    with pytest.raises(TypeError):
        passreg.estimate(data["paper"]["sensors"], bad)


def test_scenario_errors(tmp_path):
    with pytest.raises(passreg.InputError, match="neither a built-in scenario"):
        passreg.simulate("no_such_scenario")
    bad = write(tmp_path, "bad.toml", "[[sensors]]\nid = 'A'\nx = 'east'\n")
    with pytest.raises(passreg.InputError, match="bad.toml"):
        passreg.simulate(bad)
    with pytest.raises(passreg.InputError, match="<scenario s>"):
        passreg.Scenario.from_toml("name = 3", "s")
    with pytest.raises(passreg.InputError, match="^runs must be at least 1$"):
        passreg.montecarlo("paper", runs=0)
    with pytest.raises(TypeError):
        passreg.simulate(42)


def test_no_input_crashes_the_interpreter(tmp_path):
    """Hostile inputs in a child interpreter: every call ends in an ordinary exception
    (never pyo3's PanicException, which is not an Exception, nor a dead process)."""
    code = textwrap.dedent(
        """
        import itertools, math, passreg, numpy as np
        s = "id,x,y,sigma_deg\\nA,0,0,1\\nB,100,0,1\\nC,0,100,1\\n"
        open("s.csv", "w").write(s)
        values = ["", "0", "-0", "1e308", "-1e308", "1e-320", "nan", "inf", "1e9", "9223372036854775808",
                  "-9223372036854775809", "\\"", "A", "\\u00e9", "1,2", " 1 "]
        n = 0
        for a, b in itertools.product(values, repeat=2):
            open("m.csv", "w").write(f"scan,sensor,azimuth_deg\\n{a},A,{b}\\n1,B,{b}\\n{a},C,1\\n")
            for method in ("ml", "mlr", "mmlr"):
                try:
                    passreg.estimate("s.csv", "m.csv", method)
                except Exception:
                    pass
                n += 1
        for bad in [dict(epsilon_deg=1e-300), dict(epsilon_deg=1e300), dict(max_iterations=2**63),
                    dict(min_crossing_deg=-1e308), dict(primary=["", ""])]:
            try:
                passreg.estimate("s.csv", "m.csv", "mmlr", **bad)
            except Exception:
                pass
        print("ok", n)
        """
    )
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("ok ")
    assert "PanicException" not in p.stderr and "panicked" not in p.stderr
