"""Every bad invocation of every subcommand: one line on stderr, exit status 2.

The line is argparse's: ``ddmr SUB: error: MESSAGE``, where MESSAGE is the
API's own ValueError (the argument's name and its allowed range) or
argparse's. Each case names the text the message must hold, so that a
message that stops naming its argument fails here.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from ddmr import cli
from ddmr.commands.sweep import MAX_GRID, MAX_RANGE
from ddmr.experiments import compare, extras
from ddmr.experiments.montecarlo import MAX_RUNS

#: Both CAN commands on python-can's in-process bus: what is tested is the
#: arguments, which are checked before any bus would be opened.
VIRTUAL = ("--interface", "virtual", "--channel", "cli-errors")
MISSING = "/nonexistent-folder/out"
MC = ("--monte-carlo",)

CASES = [
    # ddmr (no subcommand)
    ([], "", "a command is required"),
    (["frob"], "", "invalid choice: 'frob'"),
    # ddmr demo
    (["demo", "--fast"], "demo", "unrecognized arguments: --fast"),
    # ddmr check, ddmr plan
    (["check"], "check", "the following arguments are required: ROBOT"),
    (["check", "nope.toml"], "check", "robot file 'nope.toml'"),
    (["plan", "w.csv"], "plan", "the following arguments are required: -o/--output"),
    (["plan", "nope.csv", "-o", "p.csv"], "plan", "trajectory file 'nope.csv': cannot read it"),
    (["compare", "--robot", "nope.toml"], "compare", "robot file 'nope.toml'"),
    (["sweep", "--robot", "nope.toml"], "sweep", "robot file 'nope.toml'"),
    (["sweep", "--limits", "burger"], "sweep", "argument --limits: invalid choice"),
    # ddmr sweep
    (["sweep", "--zeta", "2"], "sweep", "zeta must be in (0, 1], got 2"),
    (["sweep", "--zeta", "0"], "sweep", "zeta must be in (0, 1], got 0"),
    (["sweep", "--zeta", "nan"], "sweep", "zeta must be in (0, 1]"),
    (["sweep", "--zeta", "abc"], "sweep", "argument --zeta: expected a:b:n"),
    (["sweep", "--zeta", "0.1:0.9:0"], "sweep", "argument --zeta: expected a:b:n"),
    (["sweep", "--zeta", f"0.1:0.9:{MAX_RANGE + 1}"], "sweep", "argument --zeta"),
    (["sweep", "--omega-n", "-1"], "sweep", "omega_n must be finite and > 0, got -1"),
    (["sweep", "--omega-n", "0,1"], "sweep", "omega_n must be finite and > 0, got 0"),
    (["sweep", "--law", "scheduled", "--g", "0"], "sweep", "g must be finite and > 0, got 0"),
    (["sweep", "--law", "pole placement"], "sweep", "argument --law: invalid choice"),
    (["sweep", "--law", "ramsete"], "sweep", "argument --law: invalid choice"),
    (["sweep", "--trajectory", "eight"], "sweep", "argument --trajectory: invalid choice: 'eight'"),
    (["sweep", "--reference", "circle"], "sweep", "unrecognized arguments: --reference"),
    (["sweep", "--gains", "scheduled"], "sweep", "unrecognized arguments: --gains"),
    (["sweep", "--limits", "turtle"], "sweep", "argument --limits: invalid choice"),
    (["sweep", "--duration", "-1"], "sweep", "duration must be finite and > 0, got -1.0"),
    (["sweep", "--duration", "0"], "sweep", "duration must be finite and > 0, got 0.0"),
    (["sweep", "--duration", "inf"], "sweep", "duration must be finite and > 0, got inf"),
    (["sweep", "--duration", "x"], "sweep", "argument --duration: invalid float value"),
    (["sweep", "--dt", "0"], "sweep", "dt must be finite and > 0, got 0.0"),
    (["sweep", "--dt", "-0.01"], "sweep", "dt must be finite and > 0, got -0.01"),
    (["sweep", "--dt", "50"], "sweep", "duration/dt must give between 1 and"),
    (["sweep", "--dt", "1e-9"], "sweep", "duration/dt must give between 1 and"),
    (["sweep", "--top", "0"], "sweep", "argument --top: must be an integer >= 1, got '0'"),
    (["sweep", "--top", "2.5"], "sweep", "argument --top: must be an integer >= 1"),
    (["sweep", "--csv", f"{MISSING}/a.csv"], "sweep", "argument --csv: no folder"),
    (["sweep", "--json", "."], "sweep", "argument --json: '.' is a folder"),
    (
        ["sweep", "--zeta", f"0.1:1:{MAX_RANGE}", "--omega-n", f"1:2:{MAX_GRID // MAX_RANGE + 1}"],
        "sweep",
        f"must hold at most {MAX_GRID} runs",
    ),
    (["sweep", "--paper", "--duration", "-1"], "sweep", "duration must be finite and > 0"),
    (["sweep", "--paper", "--dt", "0"], "sweep", "dt must be finite and > 0, got 0.0"),
    (["sweep", "--paper", "--csv", f"{MISSING}/p.csv"], "sweep", "argument --csv: no folder"),
    # ddmr sweep --monte-carlo
    (["sweep", *MC, "0"], "sweep", "argument --monte-carlo: must be an integer >= 1, got '0'"),
    (["sweep", *MC, "ten"], "sweep", "argument --monte-carlo: must be an integer >= 1"),
    (["sweep", *MC, "9", "--seed", "-1"], "sweep", "argument --seed: must be an integer >= 0"),
    (["sweep", *MC, "9", "--radius-error", "-0.1"], "sweep", "radius_error must be in [0, 0.1]"),
    (["sweep", *MC, "9", "--radius-error", "nan"], "sweep", "radius_error must be in [0, 0.1]"),
    (["sweep", *MC, "9", "--separation-error", "0.2"], "sweep", "separation_error must be in"),
    (["sweep", *MC, "9", "--offset-position", "-1"], "sweep", "offset_position must be finite"),
    (["sweep", *MC, "9", "--offset-heading", "inf"], "sweep", "offset_heading must be finite"),
    (["sweep", *MC, "9", "--encoder-cpr", "0"], "sweep", "encoder_cpr must be finite and >= 1"),
    (["sweep", *MC, "9", "--encoder-noise", "2"], "sweep", "encoder_noise needs encoder_cpr"),
    (
        ["sweep", *MC, "9", "--encoder-cpr", "8192", "--encoder-noise", "-2"],
        "sweep",
        "encoder_noise must be finite and >= 0 counts, got -2.0",
    ),
    (["sweep", *MC, "9", "--fail-above", "0"], "sweep", "fail_above must be finite and > 0 m"),
    (["sweep", *MC, "9", "--chunk", "0"], "sweep", "argument --chunk: must be an integer >= 1"),
    (["sweep", *MC, "9", "--zeta", "2"], "sweep", "zeta must be in (0, 1], got 2"),
    (["sweep", *MC, "9", "--duration", "-1"], "sweep", "duration must be finite and > 0"),
    (["sweep", *MC, "9", "--dt", "50"], "sweep", "duration/dt must give between 1 and"),
    (["sweep", *MC, "9", "--paper"], "sweep", "--monte-carlo sweeps a gain grid, not --paper"),
    (["sweep", *MC, "9", "--csv", "a.csv"], "sweep", "--csv does not apply to --monte-carlo"),
    (["sweep", *MC, "9", "--plots", "img"], "sweep", "--plots does not apply to --monte-carlo"),
    (["sweep", *MC, "9", "--output", "runs.txt"], "sweep", "output must end in .csv or .npz"),
    (["sweep", *MC, "9", "--output", f"{MISSING}/r.npz"], "sweep", "argument --output: no folder"),
    (["sweep", *MC, "9", "--cluster", "ssh"], "sweep", "argument --cluster: invalid choice"),
    (["sweep", *MC, "9", "--workers", "2"], "sweep", "--workers applies to --cluster local"),
    (["sweep", *MC, "9", "--workers", "0"], "sweep", "argument --workers: must be an integer"),
    (
        ["sweep", *MC, "9", "--cluster", "local", "--scheduler", "tcp://127.0.0.1:8786"],
        "sweep",
        "--cluster local and --scheduler exclude each other",
    ),
    (["sweep", *MC, "9", "--scheduler", "no:::where"], "sweep", "invalid address 'no:::where'"),
    (
        ["sweep", *MC, str(MAX_RUNS), "--zeta", "0.5,0.6"],
        "sweep",
        f"must hold at most {MAX_RUNS} runs (draws × gain points), got {MAX_RUNS} × 2",
    ),
    (["sweep", "--seed", "3"], "sweep", "--seed applies to --monte-carlo"),
    (["sweep", "--cluster", "local"], "sweep", "--cluster applies to --monte-carlo"),
    (["sweep", "--output", "r.csv"], "sweep", "--output applies to --monte-carlo"),
    # ddmr compare
    (["compare", "--dt", "0"], "compare", "dt must be finite and > 0, got 0.0"),
    (["compare", "--dt", "inf"], "compare", "dt must be finite and > 0, got inf"),
    (["compare", "--duration", "-5"], "compare", "duration must be finite and > 0, got -5.0"),
    (["compare", "--duration", "nan"], "compare", "duration must be finite and > 0, got nan"),
    (["compare", "--dt", "1e-12"], "compare", "duration/dt must give between 1 and"),
    (["compare", "--json", f"{MISSING}/c.json"], "compare", "argument --json: no folder"),
    (["compare", "--law", "ramsete"], "compare", "unrecognized arguments: --law ramsete"),
    # ddmr parity
    (["parity", "--duration", "-1"], "parity", "duration must be finite and > 0, got -1.0"),
    (["parity", "--duration", "0.001"], "parity", "duration/dt must give between 1 and"),
    (["parity", "--dt", "0"], "parity", "dt must be finite and > 0, got 0.0"),
    (["parity", "--rows", "-1"], "parity", "argument --rows: must be an integer >= 0"),
    (["parity", "--rows", "many"], "parity", "argument --rows: must be an integer >= 0"),
    (["parity", "--seed", "-3"], "parity", "argument --seed: must be an integer >= 0"),
    (["parity", "--dtype", "float16"], "parity", "argument --dtype: invalid choice"),
    (["parity", "--math", "fast"], "parity", "argument --math: invalid choice"),
    (["parity", "--tolerance", "1e-9"], "parity", "--tolerance applies to --math platform"),
    (
        ["parity", "--math", "platform", "--tolerance", "-1"],
        "parity",
        "tolerance must be finite and >= 0 m, got -1.0",
    ),
    (["parity", "--only", "figure-nine"], "parity", "--only 'figure-nine' matches no run"),
    # ddmr run
    (["run", *VIRTUAL, "--period", "0"], "run", "period must be finite and > 0 s, got 0.0"),
    (["run", *VIRTUAL, "--period", "nan"], "run", "period must be finite and > 0 s, got nan"),
    (["run", *VIRTUAL, "--trajectory", "line", "--period", "5"], "run", "period applies"),
    (["run", *VIRTUAL, "--duration", "-1"], "run", "duration must be finite and > 0 s"),
    (["run", *VIRTUAL, "--duration", "inf"], "run", "duration must be finite and > 0 s"),
    (["run", *VIRTUAL, "--rate", "0"], "run", "rate must be in [1, 1000] Hz, got 0.0"),
    (["run", *VIRTUAL, "--rate", "1e9"], "run", "rate must be in [1, 1000] Hz"),
    (["run", *VIRTUAL, "--zeta", "2"], "run", "zeta must be in (0, 1], got 2"),
    (["run", *VIRTUAL, "--zeta", "0"], "run", "zeta must be in (0, 1], got 0"),
    (["run", *VIRTUAL, "--g", "-1"], "run", "g must be finite and > 0, got -1"),
    (["run", *VIRTUAL, "--vel-limit", "0"], "run", "vel_limit must be finite and > 0 rev/s"),
    (["run", *VIRTUAL, "--startup-timeout", "0"], "run", "startup_timeout must be > 0 s"),
    (["run", *VIRTUAL, "--heartbeat-timeout", "-1"], "run", "heartbeat_timeout must be > 0 s"),
    (["run", *VIRTUAL, "--left-node", "64"], "run", "left_node must be an integer in 0..=63"),
    (["run", *VIRTUAL, "--right-node", "-1"], "run", "right_node must be an integer in 0..=63"),
    (["run", *VIRTUAL, "--right-node", "0"], "run", "right_node must be different"),
    (["run", *VIRTUAL, "--left-node", "x"], "run", "argument --left-node: invalid int value"),
    (["run", *VIRTUAL, "--start", "1", "2", "nan"], "run", "start must be a sequence of 3"),
    (["run", *VIRTUAL, "--start", "1", "2"], "run", "argument --start: expected 3 arguments"),
    (["run", *VIRTUAL, "--trajectory", "eight"], "run", "trajectory must be one of figure-eight,"),
    (["run", *VIRTUAL, "--input-mode", "torque"], "run", "argument --input-mode: invalid"),
    (["run", *VIRTUAL, "--dtype", "float16"], "run", "argument --dtype: invalid choice"),
    (["run", *VIRTUAL, "--log", f"{MISSING}/run.csv"], "run", "argument --log: no folder"),
    (["run", *VIRTUAL, "--log", "run.txt"], "run", "log file must end in one of .csv"),
    (["run", *VIRTUAL, "--log", "run.csv", "--log-format", "xml"], "run", "--log-format"),
    (["run", "--interface", "pcann"], "run", "argument --interface: invalid choice"),
    (["run", "--emulate"], "run", "--emulate needs --interface virtual"),
    # ddmr run and ddmr emulate: the robot, from a file or a preset, and the flags over it
    (["run", *VIRTUAL, "--robot", "nope.toml"], "run", "cannot read robot file 'nope.toml'"),
    (["run", *VIRTUAL, "--robot", "roomba"], "run", "robot preset must be one of turtlebot3"),
    (["run", *VIRTUAL, "--wheel-radius", "0"], "run", "wheel_radius must be finite and > 0 m"),
    (["run", *VIRTUAL, "--wheel-radius", "nan"], "run", "wheel_radius must be finite and > 0 m"),
    (["run", *VIRTUAL, "--wheel-separation", "0.01"], "run", "wheel_separation is the full"),
    (["run", *VIRTUAL, "--max-wheel-speed", "-1"], "run", "max_wheel_speed must be finite"),
    (["run", *VIRTUAL, "--gear-ratio", "-2"], "run", "gear_ratio must be finite and > 0, got -2.0"),
    (["run", *VIRTUAL, "--left-direction", "2"], "run", "argument --left-direction: must be 1"),
    (["run", *VIRTUAL, "--right-direction", "x"], "run", "argument --right-direction: must be"),
    (["run", *VIRTUAL, "--vel-limit", "2"], "run", "vel_limit needs current_limit too"),
    (["run", *VIRTUAL, "--current-limit", "5"], "run", "current_limit needs vel_limit too"),
    (
        ["run", *VIRTUAL, "--vel-limit", "2", "--current-limit", "0"],
        "run",
        "current_limit must be finite and > 0 A, got 0.0",
    ),
    (["run", *VIRTUAL, "--law", "ltv", "--zeta", "0.5"], "run", "zeta and g are the scheduled"),
    (["run", *VIRTUAL, "--no-drive-dynamics"], "run", "--drive-dynamics applies to the emulator"),
    (
        ["run", *VIRTUAL, "--law", "ramsete:b=-1"],
        "run",
        "b must be",
    ),
    (["emulate", *VIRTUAL, "--robot", "nope.toml"], "emulate", "cannot read robot file"),
    (["emulate", *VIRTUAL, "--gear-ratio", "0"], "emulate", "gear_ratio must be finite and > 0"),
    (["emulate", *VIRTUAL, "--wheel-radius", "inf"], "emulate", "wheel_radius must be finite"),
    (["emulate", *VIRTUAL, "--left-direction", "0"], "emulate", "argument --left-direction"),
    # ddmr emulate
    (["emulate", *VIRTUAL, "--encoder-cpr", "0"], "emulate", "cpr must be an integer >= 1, got 0"),
    (["emulate", *VIRTUAL, "--watchdog-timeout", "-1"], "emulate", "watchdog_timeout must be"),
    (["emulate", *VIRTUAL, "--vel-limit", "0"], "emulate", "vel_limit must be finite and > 0"),
    (["emulate", *VIRTUAL, "--vel-ramp-rate", "-2"], "emulate", "vel_ramp_rate must be finite"),
    (["emulate", *VIRTUAL, "--dt", "0"], "emulate", "dt must be in (0, 0.01] s, got 0.0"),
    (["emulate", *VIRTUAL, "--dt", "0.1"], "emulate", "dt must be in (0, 0.01] s"),
    (["emulate", *VIRTUAL, "--heartbeat-period", "-1"], "emulate", "heartbeat_period must be"),
    (["emulate", *VIRTUAL, "--encoder-period", "1e-4"], "emulate", "encoder_period must be"),
    (["emulate", *VIRTUAL, "--radius-scale", "0", "1"], "emulate", "radius_scale must be two"),
    (["emulate", *VIRTUAL, "--radius-scale", "1", "inf"], "emulate", "radius_scale must be"),
    (["emulate", *VIRTUAL, "--encoder-noise", "-1"], "emulate", "encoder_noise must be finite"),
    (["emulate", *VIRTUAL, "--drop", "1.5"], "emulate", "drop must be in [0, 1), got 1.5"),
    (["emulate", *VIRTUAL, "--delay", "2"], "emulate", "delay must be in [0, 1] s, got 2.0"),
    (["emulate", *VIRTUAL, "--seed", "-1"], "emulate", "argument --seed: must be an integer"),
    (["emulate", *VIRTUAL, "--duration", "0"], "emulate", "duration must be > 0 s, got 0.0"),
    (["emulate", *VIRTUAL, "--duration", "nan"], "emulate", "duration must be > 0 s, got nan"),
    (["emulate", *VIRTUAL, "--left-node", "99"], "emulate", "left_node must be an integer"),
    (["emulate", *VIRTUAL, "--right-node", "0"], "emulate", "right_node must be different"),
    (["emulate", *VIRTUAL, "--log", f"{MISSING}/t.csv"], "emulate", "argument --log: no folder"),
]


def _check_line(err: str, sub: str, text: str) -> None:
    prog = f"ddmr {sub}" if sub else "ddmr"
    assert "Traceback" not in err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert re.fullmatch(rf"{re.escape(prog)}: error: \S.*\n", err), err
    assert text in err, err


@pytest.mark.parametrize(
    ("argv", "sub", "text"), CASES, ids=[" ".join(a) or "(none)" for a, _, _ in CASES]
)
def test_bad_invocation_is_one_line_and_exit_2(argv, sub, text, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative log files, if any got through, land here
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    out = capsys.readouterr()
    _check_line(out.err, sub, text)
    assert not list(tmp_path.iterdir()), "a rejected command left a file behind"


@pytest.mark.parametrize(
    ("argv", "sub", "text"),
    [
        (["sweep", "--zeta", "2"], "sweep", "zeta must be in (0, 1], got 2"),
        (["compare", "--dt", "0"], "compare", "dt must be finite and > 0, got 0.0"),
        (["parity", "--only", "nothing"], "parity", "--only 'nothing' matches no run"),
        (["run", *VIRTUAL, "--rate", "0"], "run", "rate must be in [1, 1000] Hz"),
        (["emulate", *VIRTUAL, "--radius-scale", "0", "1"], "emulate", "radius_scale"),
        (["run", "--interface", "socketcan", "--channel", "nosuch0"], "run", "nosuch0"),
    ],
)
def test_bad_invocation_from_a_shell(argv, sub, text, tmp_path):
    """As a user's shell sees it: the installed ``ddmr``, its exit status, its stderr."""
    r = subprocess.run(
        [sys.executable, "-m", "ddmr", *argv],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2, r.stderr
    _check_line(r.stderr, sub, text)
    assert "not properly shut down" not in r.stderr  # python-can's complaint at exit


def test_python_m_firmware_sim_reports_the_same_way(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "firmware_sim", *VIRTUAL, "--encoder-cpr", "0"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert r.stderr == "python -m firmware_sim: error: cpr must be an integer >= 1, got 0\n"


def test_a_bug_keeps_its_traceback():
    """Only what a user can cause becomes one line; anything else is ddmr's to fix."""
    parser = cli.ArgumentParser(prog="ddmr x")

    def broken(_args):
        return {}["missing"]

    with pytest.raises(KeyError):
        cli.run_command(parser, broken, parser.parse_args([]))


# --- names: hyphens, underscores accepted ------------------------------------------------


def _tables(out: str) -> list[str]:
    # The first line carries the wall-clock time of the run; the tables do not.
    return out.splitlines()[1:]


@pytest.mark.parametrize(
    ("option", "hyphen"),
    [("--trajectory", "figure-eight"), ("--law", "pole-placement")],
)
def test_sweep_takes_either_spelling(option, hyphen, capsys):
    base = ["sweep", "--zeta", "0.5,0.7", "--duration", "2", "--no-progress"]
    assert cli.main([*base, option, hyphen]) == 0
    with_hyphen = capsys.readouterr().out
    assert cli.main([*base, option, hyphen.replace("-", "_")]) == 0
    assert _tables(capsys.readouterr().out) == _tables(with_hyphen)
    assert hyphen in with_hyphen.splitlines()[0]  # the summary line spells it with hyphens


def test_run_takes_either_spelling():
    parser = cli.build_parser()
    for spelling in ("figure-eight", "figure_eight"):
        args = parser.parse_args(["run", "--trajectory", spelling])
        assert args.trajectory == "figure-eight"


def test_parity_names_runs_with_hyphens_and_takes_either_spelling(capsys):
    for only in ("figure-eight/pole-placement", "figure_eight/pole_placement"):
        argv = ["parity", "--duration", "0.1", "--rows", "0", "--dtype", "float64"]
        assert cli.main([*argv, "--only", only]) == 0
        out = capsys.readouterr().out
        assert "1 runs of 0.1 s" in out and "figure-eight/pole-placement" in out
        assert "figure_eight" not in out


# --- the experiments extra, absent -------------------------------------------------------


def _absent(monkeypatch, module: str) -> None:
    """``module`` as if not installed: import fails and find_spec finds nothing."""
    for loaded in [m for m in sys.modules if m == module or m.startswith(module + ".")]:
        monkeypatch.delitem(sys.modules, loaded)
    monkeypatch.setitem(sys.modules, module, None)
    assert not extras.installed(module)


@pytest.mark.parametrize("command", [["sweep"], ["sweep", "--paper"], ["compare"]])
def test_plots_without_matplotlib_name_the_extra_before_running(
    command, monkeypatch, capsys, tmp_path
):
    _absent(monkeypatch, "matplotlib")
    with pytest.raises(SystemExit) as exc:
        cli.main([*command, "--plots", str(tmp_path / "img")])
    assert exc.value.code == 2
    out = capsys.readouterr()
    _check_line(out.err, command[0], "--plots needs matplotlib")
    assert out.out == "", "the runs went ahead before the missing extra was reported"
    assert not (tmp_path / "img").exists()


def test_plots_without_matplotlib_message(monkeypatch, capsys, tmp_path):
    _absent(monkeypatch, "matplotlib")
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--plots", str(tmp_path)])
    err = capsys.readouterr().err
    assert err == (
        "ddmr sweep: error: --plots needs matplotlib, which is not installed: "
        "pip install 'ddmr[experiments]'\n"
    )


def test_an_optional_import_failing_late_still_names_the_extra(monkeypatch, capsys):
    """A path that imports an optional module without asking first is still one line."""
    _absent(monkeypatch, "matplotlib")
    parser = cli.ArgumentParser(prog="ddmr x")

    def plots(_args):
        from ddmr.experiments import plots

        return plots.paths({}, "never.png", "never")

    with pytest.raises(SystemExit) as exc:
        cli.run_command(parser, plots, parser.parse_args([]))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err == "ddmr x: error: matplotlib is not installed: pip install 'ddmr[experiments]'\n"


def test_no_progress_bar_without_tqdm(monkeypatch, capsys):
    _absent(monkeypatch, "tqdm")
    assert cli.main(["sweep", "--zeta", "0.5", "--duration", "1"]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    assert out.out.startswith("1 runs × 101 samples")


@pytest.mark.slow
def test_compare_without_python_control_leaves_placed_k_out_with_one_line(monkeypatch, capsys):
    _absent(monkeypatch, "control")
    assert cli.main(["compare", "--duration", "1", "--no-progress"]) == 0
    out = capsys.readouterr()
    assert out.err == (
        "ddmr compare: warning: the 'placed K' law needs python-control, which is not "
        "installed: pip install 'ddmr[experiments]'; left out\n"
    )
    assert "placed K" not in out.out
    laws = {"paper, eq. (17)", "paper, scheduled", "Kanayama", "RAMSETE", "LTV (LQR)"}
    assert all(law in out.out for law in laws)
    n = len(compare.references()) * len(compare.CONDITIONS) * len(compare.OFFSETS) * len(laws)
    assert f"\n{n} runs of 1 s" in out.out


def test_sweep_output_is_still_written_with_the_extra_present(tmp_path, capsys):
    """The early --csv check accepts what it should: a file in an existing folder."""
    csv = tmp_path / "s.csv"
    assert cli.main(["sweep", "--zeta", "0.5", "--duration", "1", "--csv", str(csv)]) == 0
    assert csv.read_text().count("\n") == 2


@pytest.mark.parametrize("sub", ["run", "emulate"])
@pytest.mark.parametrize(
    ("edit", "text"),
    [
        (("wheel_radius = 0.08", "wheel_radius = -0.08"), "[robot] wheel_radius must be finite"),
        (
            ("left = { node = 0, direction = -1 }", "left = { node = 0, direction = 2 }"),
            "[drives] left.direction must be 1 or -1, got 2",
        ),
        (("vel_gain = 0.1667", "vel_gain = 0"), "[emulator] vel_gain must be finite and > 0"),
        (("current_limit = 20.0       #", "#"), "[drives] vel_limit needs current_limit too"),
        (("[drives]", "[drive]"), "unknown table or key drive"),
    ],
)
def test_a_bad_robot_file_is_one_line_naming_its_key(sub, edit, text, capsys, tmp_path):
    """The robot file is read and checked before any bus is opened, by both commands."""
    good = (Path(__file__).resolve().parents[2] / "examples" / "geared_robot.toml").read_text()
    old, new = edit
    assert old in good
    robot = tmp_path / "bad.toml"
    robot.write_text(good.replace(old, new, 1))
    with pytest.raises(SystemExit) as exc:
        cli.main([sub, *VIRTUAL, "--robot", str(robot)])
    assert exc.value.code == 2
    _check_line(capsys.readouterr().err, sub, f"bad.toml: {text}")


@pytest.mark.parametrize("option", [["--cluster", "local"], ["--scheduler", "tcp://h:8786"]])
def test_a_cluster_without_dask_names_the_extra_before_running(option, monkeypatch, capsys):
    _absent(monkeypatch, "distributed")
    with pytest.raises(SystemExit) as exc:
        cli.main(["sweep", "--monte-carlo", "5", "--duration", "1", *option])
    assert exc.value.code == 2
    out = capsys.readouterr()
    assert out.out == "", "the runs went ahead before the missing extra was reported"
    assert out.err == (
        f"ddmr sweep: error: {option[0]} needs dask.distributed, which is not installed: "
        "pip install 'ddmr[cluster]'\n"
    )


def test_monte_carlo_without_dask_runs_here(monkeypatch, capsys):
    _absent(monkeypatch, "distributed")
    argv = ["sweep", "--monte-carlo", "4", "--zeta", "0.7", "--duration", "1", "--no-progress"]
    assert cli.main([*argv, "--radius-error", "0.01"]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    assert out.out.startswith("4 draws × 1 gain points = 4 runs × 101 samples")
