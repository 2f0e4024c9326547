"""The finsler command line and its configuration files.

Reference values come from the library calls the commands wrap (a different code path:
argument parsing, config files, printing) and from the sysplotter parameter mapping.
"""

import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.app.cli import main, sweep_point
from analysis.app.config import ConfigError, gait_from_spec, system_from_spec
from analysis.cost import gait_cost
from analysis.gaits import SineGait, WaypointGait
from systems import LinkChain, ScaledDrag, ViscousDrag, scaled_two_link

FINSLER = Path(sys.executable).with_name("finsler")


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_console_script_is_installed_and_helps():
    out = subprocess.run([FINSLER, "--help"], capture_output=True, text=True, check=True).stdout
    for command in ("connection", "gait", "optimize", "paper", "sweep", "examples:"):
        assert command in out


@pytest.mark.parametrize("command", ["connection", "gait", "optimize", "paper", "sweep"])
def test_subcommand_help(capsys, command):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0 and "usage: finsler " + command in capsys.readouterr().out


def test_gait_json_matches_library(capsys):
    code, out, _ = run(capsys, "gait", "scaled_two_link", "--amplitude", "0.8", "--json")
    assert code == 0
    result = json.loads(out)
    ref = gait_cost(scaled_two_link(), SineGait(0.8))
    assert result["displacement"] == ref.displacement.tolist()
    assert result["efficiency"] == ref.efficiency and result["energy"] == ref.energy


def test_gait_from_toml_file_with_sysplotter_names(tmp_path, capsys):
    path = tmp_path / "swimmer.toml"
    path.write_text(
        "[system]\nlinklengths = [1, 1]\ndrag_ratio = 2\ndrag_bw_ratio = 4\n"
        '[gait]\ntype = "sine"\namplitude = 1.2\nperiod = 3.0\n'
    )
    code, out, _ = run(capsys, "gait", str(path), "--json")
    assert code == 0
    ref = gait_cost(scaled_two_link(), SineGait(1.2, period=3.0))
    assert json.loads(out)["displacement"] == ref.displacement.tolist()
    # command-line flags override the file's gait
    code, out, _ = run(capsys, "gait", str(path), "--amplitude", "0.5", "--json")
    ref = gait_cost(scaled_two_link(), SineGait(0.5, period=3.0))
    assert json.loads(out)["displacement"] == ref.displacement.tolist()


def test_gait_recording_and_unwritable_target(tmp_path, capsys):
    code, out, _ = run(capsys, "gait", "scaled_two_link", "--rrd", str(tmp_path / "r.rrd"))
    assert code == 0 and (tmp_path / "r.rrd").stat().st_size > 0
    target = tmp_path / "no" / "r.rrd"
    code, out, err = run(capsys, "gait", "scaled_two_link", "--rrd", str(target))
    assert code == 2 and out == ""  # checked before any work
    assert err == f"finsler: error: --rrd {target}: folder {target.parent} does not exist\n"


def test_connection_one_joint_csv_and_plot(tmp_path, capsys):
    csv, png = tmp_path / "a.csv", tmp_path / "a.png"
    code, _, _ = run(
        capsys,
        "connection",
        "scaled_two_link",
        "--points",
        "5",
        "--csv",
        str(csv),
        "--plot",
        str(png),
    )
    assert code == 0 and png.stat().st_size > 1000
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    system = scaled_two_link()
    alpha = np.linspace(-1.5, 1.5, 5)[:, None]
    np.testing.assert_array_equal(table[:, 1:4], system.body_velocity(alpha, np.ones_like(alpha)))
    np.testing.assert_array_equal(table[:, 4:], -system.body_velocity(alpha, -np.ones_like(alpha)))


def test_connection_fan_and_mat(tmp_path, capsys):
    mat = tmp_path / "s.mat"
    code, out, _ = run(
        capsys,
        "connection",
        "scaled_three_link",
        "--at",
        "0.5",
        "-0.3",
        "--points",
        "4",
        "--mat",
        str(mat),
        "--plot",
        str(tmp_path / "fan.png"),
    )
    assert code == 0 and "6 cone(s)" in out and mat.exists()
    assert out.count("pattern ") == 6
    grid_png = tmp_path / "grid.png"
    code, out, _ = run(
        capsys, "connection", "scaled_three_link", "--points", "5", "--grid-plot", str(grid_png)
    )
    assert code == 0 and grid_png.stat().st_size > 1000
    assert "cones per shape on the 5x5 grid: 1 to 6" in out  # 1 cone at alpha = 0


def test_sweep_table_and_csv(tmp_path, capsys):
    csv = tmp_path / "s.csv"
    code, _, err = run(
        capsys,
        "sweep",
        "--param",
        "drag_bw_ratio=1,4",
        "--param",
        "amplitude=0.5:1:2",
        "--measure",
        "displacement",
        "--csv",
        str(csv),
    )
    assert code == 0 and "sweep (displacement)" in err  # progress bar on stderr
    lines = csv.read_text().splitlines()
    assert lines[0] == "drag_bw_ratio,amplitude,dx,dy,dtheta" and len(lines) == 5
    dx = float(lines[4].split(",")[2])
    ref = sweep_point(2, 1.0, 2.0, 4.0, 1.0, np.pi / 2, "displacement")["dx"]
    assert dx == ref
    assert sweep_point(2, 1.0, 2.0, 1.0, 1.0, 0.0, "displacement")["dx"] == 0.0  # reversible


def test_paper_lists_folders(capsys):
    code, out, _ = run(capsys, "paper")
    assert code == 0 and "scales_and_locomotion" in out


@pytest.mark.slow
def test_paper_passes_options_to_run_py():
    out = subprocess.run(
        [FINSLER, "paper", "three_link_scales", "--", "--help"], capture_output=True, text=True
    )
    assert out.returncode == 0 and "--quick" in out.stdout


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["gait", "nosuch"], "unknown system preset 'nosuch'"),
        (["gait", "scaled_two_link", "--amplitude", "1", "2"], "2 joint(s), the system has 1"),
        (["gait", "scaled_two_link", "--period", "-1"], "period must be finite and > 0"),
        (["gait", "/no/such.toml"], "cannot read"),
        (["gait", "scaled_two_link", "--rrd", "out.txt"], "must end in .rrd"),
        (["connection", "purcell", "--range", "1", "0"], "MIN < MAX"),
        (["connection", "purcell", "--at", "1"], "--at needs 2 values"),
        (["sweep"], "at least one --param"),
        (["sweep", "--param", "foo=1"], "--param foo: unknown"),
        (["sweep", "--param", "amplitude=a"], "comma list"),
        (["sweep", "--param", "n_links=1.5"], "n_links: values must be integers >= 2"),
        (["sweep", "--param", "amplitude=1", "--workers", "0"], "--workers must be >= 1"),
        (["paper", "nosuch"], "unknown paper"),
        (["optimize", "purcell", "--joint-limit", "7"], "joint_limit"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, needle):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert err.startswith("finsler: error: ") and err.count("\n") == 1 and needle in err
    assert "Traceback" not in err


def test_argparse_errors_exit_2_without_traceback(capsys):
    with pytest.raises(SystemExit) as info:
        main(["gait"])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "Traceback" not in err
    assert "the following arguments are required: SYSTEM" in err


def test_system_specs():
    assert repr(system_from_spec("purcell")) == repr(system_from_spec({"preset": "purcell"}))
    native = system_from_spec(
        {"link_lengths": [0.5, 0.5], "drag": {"forward": 1, "backward": 4, "lateral": 2}}
    )
    assert repr(native) == repr(scaled_two_link())
    per_link = system_from_spec(
        {"link_lengths": [1, 1], "drag": [{"longitudinal": 1, "lateral": 2}, {"forward": 1}]}
    )
    assert repr(per_link) == repr(LinkChain([1, 1], (ViscousDrag(1, 2), ScaledDrag(forward=1))))
    sysp = system_from_spec({"linklengths": [1, 1, 1], "baseframe": 2, "drag_bw_ratio": 4})
    assert sysp.frame == 1


@pytest.mark.parametrize(
    ("spec", "needle"),
    [
        ({"link_lengths": [1, 1], "colour": "red"}, "unknown key(s) ['colour']"),
        ({"link_lengths": [1, 1], "drag": {"forward": -1}}, "system.drag: forward must be finite"),
        ({"link_lengths": [1, 1], "drag": {"longitudinal": 1, "backward": 2}}, "viscous drag"),
        ({"linklengths": [1, 1], "frame": "tail"}, "one naming scheme"),
        ({"drag_ratio": 2}, "need linklengths"),
        ({"frame": "tail"}, "give preset, link_lengths"),
        ({"preset": "purcell", "link_lengths": [1, 1]}, "unknown key(s) ['link_lengths']"),
        ({"link_lengths": [1, 0]}, "link_lengths must all be > 0"),
        (3, "must be a table"),
    ],
)
def test_bad_system_specs_name_the_key(spec, needle):
    with pytest.raises(ConfigError, match=None) as info:
        system_from_spec(spec)
    assert needle in str(info.value)


def test_gait_specs():
    sine = gait_from_spec({}, 2)
    assert sine.amplitude.tolist() == [1.0, 1.0] and sine.period == 2 * np.pi
    w = gait_from_spec({"type": "waypoint", "points": [[0], [1], [0]], "period": 2.0}, 1)
    assert isinstance(w, WaypointGait) and w.period == 2.0
    with pytest.raises(ConfigError, match="gait.type must be one of"):
        gait_from_spec({"type": "zigzag"})
    with pytest.raises(ConfigError, match=r"gait \(sine\): unknown key\(s\) \['points'\]"):
        gait_from_spec({"points": [[0], [1]]})
    with pytest.raises(ConfigError, match="gait: amplitude"):
        gait_from_spec({"amplitude": "big"})


def test_bad_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[system\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        system_from_spec(bad)
    nosys = tmp_path / "g.json"
    nosys.write_text(json.dumps({"gait": {}}))
    with pytest.raises(ConfigError, match=r"no \[system\] table"):
        system_from_spec(nosys)
    with pytest.raises(ConfigError, match="must end in .toml or .json"):
        from analysis.app.config import load_config

        load_config(tmp_path / "x.yaml")


TOKENS = [
    "scaled_two_link",
    "purcell",
    "nosuch",
    "x.toml",
    "--amplitude",
    "--phase",
    "--period",
    "--offset",
    "--range",
    "--points",
    "--at",
    "--param",
    "amplitude=1",
    "amplitude=0.5:1:2",
    "drag_bw_ratio=0",
    "n_links=1",
    "phase_lag=",
    "=",
    "--measure",
    "cost",
    "--rrd",
    "out.txt",
    "--csv",
    "/nonexistent/dir/x.csv",
    "--plot",
    "--json",
    "-1",
    "0",
    "1",
    "2",
    "nan",
    "inf",
    "abc",
]


@settings(max_examples=60, deadline=None, database=None, derandomize=True)
@given(
    st.sampled_from(["connection", "gait", "sweep"]), st.lists(st.sampled_from(TOKENS), max_size=6)
)
def test_fuzzed_command_lines_never_trace_back(command, tokens):
    """Random command lines: exit 0, or 1/2 with a one-line `finsler: error:`, never a traceback."""
    err, here = io.StringIO(), os.getcwd()
    with tempfile.TemporaryDirectory() as work:
        os.chdir(work)  # files named by the tokens land here
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = main([command, *tokens])
        except SystemExit as exc:  # argparse: usage + one error line, status 2
            assert exc.code in (0, 2)
            assert "Traceback" not in err.getvalue(), err.getvalue()
            return
        finally:
            os.chdir(here)
    text = err.getvalue()
    assert "Traceback" not in text and "internal error" not in text, text
    assert code in (0, 1, 2)
    if code:
        assert text.splitlines()[-1].startswith("finsler: error: "), text
