"""Input that cannot hurt (issue #16): every number on the command line is range-checked when it is
read, and a refusal is one line on stderr naming the option and the problem, with exit status 2 and
no traceback, before any work is done."""

from __future__ import annotations

import pytest

from assist.cli import main
from assist.experiments import _args
from common.errors import InputError

SWEEP = ["experiment", "intent-sweep"]


def refused(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    return code, out, lines


@pytest.mark.parametrize("argv, option, problem", [
    # seeds: 0 .. 2**32 - 1 everywhere
    (["perceive", "--scene", "desk", "--seed", "-1"], "--seed -1", "from 0 to 4294967295"),
    (["scene", "desk", "--json", "--seed", "-1"], "--seed -1", "from 0 to 4294967295"),
    (["episode", "--scene", "desk", "--seed", "4294967296"], "--seed 4294967296", "a seed is a 32-bit word"),
    (["demo", "--seed", "-5"], "--seed -5", "from 0 to 4294967295"),
    (["experiment", "paper-table2", "--seed", "1.5"], "--seed 1.5", "expected a whole number"),
    (["experiment", "docking", "--seed", "-1"], "--seed -1", "from 0 to"),
    (["experiment", "intent", "--seed", "99999999999"], "--seed 99999999999", "from 0 to"),
    (SWEEP + ["--seed", "-1"], "--seed -1", "from 0 to"),
    (["experiment", "perception-errors", "--seed", "-1"], "--seed -1", "from 0 to"),
    (["experiment", "perception-scenes", "--seed", "x"], "--seed x", "expected a whole number"),
    # counts, bounded above with the reason
    (["experiment", "paper-table2", "--runs", "1001"], "--runs 1001", "more run for days"),
    (["experiment", "perception-scenes", "--runs", "100000"], "--runs 100000", "from 1 to 1000"),
    (["experiment", "docking", "--runs", "0"], "--runs 0", "from 1 to 100"),
    (["experiment", "intent", "--change-runs", "101"], "--change-runs 101", "from 0 to 100"),
    (SWEEP + ["--layouts", "100001"], "--layouts 100001", "from 1 to 100000"),
    (SWEEP + ["--jobs", "0"], "--jobs 0", "from 1 to 64"),
    (SWEEP + ["--jobs", "65"], "--jobs 65", "more only add start-up time"),
    # comma lists: no empty item, finite, bounded, not too many
    (["experiment", "perception-errors", "--lateral-m", "0,,1"], "--lateral-m '0,,1'", "an item is empty"),
    (["experiment", "perception-errors", "--lateral-m", "0,"], "--lateral-m '0,'", "an item is empty"),
    (["experiment", "perception-errors", "--heading-deg", "0,nan"], "--heading-deg nan", "finite number"),
    (["experiment", "perception-errors", "--lateral-m", "5"], "--lateral-m 5", "at most 1"),
    (["experiment", "perception-errors", "--heading-deg", ",".join(["1"] * 21)], "--heading-deg", "at most 20"),
    # poses: finite, within 10 km, one turn
    (["plan", "--scene", "desk", "--to", "1e308,0,0"], "--to '1e308,0,0'", "within ±10000 m"),
    (["plan", "--scene", "desk", "--to", "0", "--from", "nan,0,0"], "--from 'nan,0,0'", "finite"),
    (["plan", "--scene", "desk", "--to", "0.5,0.5,1e6"], "--to '0.5,0.5,1e6'", "within ±360 degrees"),
    (["plan", "--scene", "desk", "--to", "0", "--from", "1,2"], "--from '1,2'", "expected x,y,yaw"),
    # the camera pose of a real cloud: perception's own limits
    (["perceive", "--cloud", "x.pcd", "--camera-height", "0", "--camera-pitch-deg", "20"], "--camera-height 0",
     "more than 0"),
    (["perceive", "--cloud", "x.pcd", "--camera-height", "inf", "--camera-pitch-deg", "20"], "--camera-height inf",
     "finite"),
    (["perceive", "--cloud", "x.pcd", "--camera-height", "1.2", "--camera-pitch-deg", "90"], "--camera-pitch-deg 90",
     "at most 89"),
    # --set / --grid: the field's own limits (the config's validation), and nothing past ±10000
    (["experiment", "intent", "--set", "commit_dwell_s=1e12"], "--set 'commit_dwell_s=1e12'", "within ±10000"),
    (["experiment", "intent", "--set", "commit_dwell_s=nan"], "--set 'commit_dwell_s=nan'", "finite"),
    (["experiment", "intent", "--set", "commit_dwell_s=-1"], "commit_dwell_s", "must be >= 0.0"),
    (["experiment", "intent", "--set", "commit_prob=2"], "commit_prob", "must be <= 1.0"),
    (SWEEP + ["--set", "commit_dwell_s=1e12"], "--set 'commit_dwell_s=1e12'", "within ±10000"),
    (SWEEP + ["--grid", "switch_dwell_s=0.2,,0.5"], "--grid 'switch_dwell_s=0.2,,0.5'", "a value is empty"),
    (SWEEP + ["--grid", "switch_dwell_s=0.2,-3"], "switch_dwell_s", "must be >= 0.0"),
])
def test_a_refused_value_is_one_line_naming_the_option_and_exit_2(capsys, argv, option, problem):
    code, out, lines = refused(capsys, argv)
    assert code == 2 and out == ""
    assert len(lines) == 1, lines
    line = lines[0]
    assert line.startswith(f"dockassist {argv[0]}: error: ") and option in line and problem in line, line
    assert "Traceback" not in line


def test_values_in_range_are_read_as_numbers():
    assert _args.whole_number("4294967295", "--seed", 0, _args.SEED_MAX) == 2**32 - 1
    assert _args.numbers("0, 0.05 ,0.1", "--lateral-m", -1.0, 1.0) == [0.0, 0.05, 0.1]
    p = _args.pose("1.5,-2,90", "--to")
    assert (p.x_m, p.y_m) == (1.5, -2.0) and p.yaw_rad == pytest.approx(1.5707963)
    assert _args.setting("switch_dwell_s=0.2,0.5", "--grid", {"switch_dwell_s"}, many=True) == ("switch_dwell_s",
                                                                                                 [0.2, 0.5])
    assert _args.number("10", "--camera-height", 0.0, 10.0, above_lo=True) == 10.0
    with pytest.raises(InputError, match="more than 0"):
        _args.number("0", "--camera-height", 0.0, 10.0, above_lo=True)
