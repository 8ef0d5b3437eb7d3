"""``twr-opt paper``: what it writes and prints, and what it refuses."""

import contextlib
import io
import json
import math

import numpy as np
import pytest

from twr_opt.cli import main
from twr_opt.cli.common import parse_inclinations
from twr_opt.output import paper_files as output
from twr_opt.paper.case import CSV_COLUMNS

EXPECTED_HEADER = ("t,p,x_A,y_A,x_H,y_H,beta,dbeta,ddbeta,psi,dpsi,alpha1,alpha2,alpha3,"
                   "dalpha1,dalpha2,dalpha3,v_A,dv_A,M1,M2,lam1,lam2,N1,N2")
FAST = ["--samples", "501"]


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """``twr-opt paper --out DIR`` with every other option at its default."""
    out = tmp_path_factory.mktemp("cli") / "paper"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["paper", "--out", str(out)])
    return code, out, stdout.getvalue(), stderr.getvalue()


def test_default_run_writes_everything(default_run):
    code, out, stdout, stderr = default_run
    assert code == 0
    names = sorted(p.name for p in out.iterdir())
    csvs = [n for n in names if n.endswith(".csv")]
    pngs = [n for n in names if n.endswith(".png")]
    assert csvs == ["dragging_gamma_0deg.csv", "dragging_gamma_7.5deg.csv",
                    "propelling_gamma_0deg.csv", "propelling_gamma_7.5deg.csv"]
    assert len(pngs) == 9 and "overlay_dragging_vs_propelling.png" in pngs
    assert "summary.json" in names
    assert not [p for p in out.parent.iterdir() if p.name.endswith(".partial")]
    for name in csvs:
        lines = (out / name).read_text().splitlines()
        assert lines[0] == EXPECTED_HEADER == ",".join(CSV_COLUMNS)
        assert len(lines) == 1 + 2001
        data = np.loadtxt(out / name, delimiter=",", skiprows=1)
        assert data.shape == (2001, 25) and np.all(np.isfinite(data))
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Progress on stderr, the table and the verdict on stdout.
    assert "inverse kinematics" in stderr and "wrote 14 files" in stderr
    lines = stdout.strip().splitlines()
    assert lines[0].split()[:2] == ["layout", "gamma[rad]"]
    assert sum(line.startswith(("dragging", "propelling")) for line in lines) == 4
    assert lines[-1].startswith("paper's claim \"extremum torques and multipliers are higher for the "
                                "propelling system\"")
    assert all(f"{q} " in lines[-1] for q in ("M1", "M2", "lam1", "lam2"))


def test_summary_json(default_run):
    _, out, stdout, _ = default_run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n0"] == "table" and summary["n0_derived"] is False
    assert summary["params"]["N0"] == 43.35 and summary["params"]["l5"] == 0.27
    assert summary["path"]["spec"] == {"type": "paper", "amplitude": 1.0, "period": 2.45,
                                       "lead_in": 0.5, "lead_out": 0.5}
    assert summary["path"]["curvature_jumps"] == []
    assert summary["settings"]["track_offset"] == 0.27
    cases = summary["cases"]
    assert [(c["layout"], c["gamma"]) for c in cases] == [
        ("dragging", math.pi / 24), ("dragging", 0.0), ("propelling", math.pi / 24), ("propelling", 0.0)]
    for c in cases:
        assert set(c) >= {"layout", "gamma", "csv", "duration", "round_trip_error_m", "peaks", "rms",
                          "energy_J"}
        assert set(c["peaks"]) == {"M1", "M2", "lam1", "lam2"} and set(c["rms"]) == {"M1", "M2"}
        assert (out / c["csv"]).exists()
        assert c["round_trip_error_m"] < 1e-3
        assert c["duration"] > 0 and c["energy_J"] > 0
        data = np.loadtxt(out / c["csv"], delimiter=",", skiprows=1)
        assert c["peaks"]["M1"] == np.max(np.abs(data[:, CSV_COLUMNS.index("M1")]))
    assert summary["claim"]["line"] == stdout.strip().splitlines()[-1]
    assert set(summary["figures"]) == {p.name for p in out.glob("*.png")}


def test_options(tmp_path, capsys):
    out = tmp_path / "d"
    params = tmp_path / "robot.toml"
    params.write_text('n0 = "derived"\nm4 = 6.0\n')
    code = main(["paper", "--layout", "dragging", "--gamma", "pi/12", "--track-offset", "0.133",
                 "--speed", "0.25", "--take-off", "1.5", "--braking", "0.5", "--amplitude", "0.8",
                 "--period", "3", "--lead-in", "0.3", "--lead-out", "0", "--params", str(params),
                 "--out", str(out), "--no-figures", *FAST])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert sorted(p.name for p in out.iterdir()) == ["dragging_gamma_15deg.csv", "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n0"] == "derived"
    assert summary["params"]["N0"] == pytest.approx(0.5 * (1.5 + 1.5 + 6.0) * 9.81)
    s = summary["settings"]
    assert (s["track_offset"], s["speed"], s["take_off"], s["braking"], s["samples"]) == (
        0.133, 0.25, 1.5, 0.5, 501)
    assert summary["path"]["spec"]["lead_out"] == 0 and summary["cases"][0]["gamma"] == math.pi / 12
    assert summary["cases"][0]["round_trip_error_m"] < 1e-3
    assert "not checked" in captured.out.strip().splitlines()[-1]


def test_rerun_replaces_files(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    args = ["paper", "--layout", "propelling", "--gamma", "0", "--no-figures", "--out", str(out), *FAST]
    assert main(args) == 0
    assert main(args) == 0
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "propelling_gamma_0deg.csv", "summary.json"]
    assert (out / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("options", [
    ["--amplitude", "0"], ["--amplitude", "-1"], ["--period", "0"], ["--speed", "0"],
    ["--speed", "-0.3"], ["--track-offset", "0"], ["--track-offset", "-0.27"],
    ["--layout", "sideways"], ["--take-off", "60"], ["--braking", "60"], ["--amplitude", "nan"],
    ["--period", "inf"], ["--gamma", "inf"], ["--gamma", "2"], ["--gamma", "0", "0"],
    ["--speed", "fast"], ["--samples", "2"], ["--samples", "many"], ["--lead-in", "-0.5"],
    ["--take-off", "0"],
], ids=lambda o: " ".join(o))
def test_invalid_options(tmp_path, capsys, options):
    out = tmp_path / "out"
    code = main(["paper", *FAST, *options, "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("twr-opt paper: error: "), captured.err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # no temporary directory left behind either
    assert captured.out == ""


def test_invalid_option_leaves_existing_dir_alone(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.csv").write_text("x")
    assert main(["paper", "--speed", "0", "--out", str(out)]) == 2
    assert [p.name for p in out.iterdir()] == ["old.csv"]


def test_out_is_a_file(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["paper", "--out", str(target), *FAST]) == 2
    assert target.read_text() == "x"


def test_failure_while_writing_leaves_nothing(tmp_path, capsys, monkeypatch):
    """A figure that cannot be written after the CSVs were: DIR never appears."""
    calls = []

    def failing_save(fig, path, dpi=110):
        calls.append(path)
        if len(calls) == 3:
            raise OSError("disk full")
        fig.savefig(path, dpi=20, format="png")

    monkeypatch.setattr(output, "save_figure", failing_save)
    out = tmp_path / "out"
    with pytest.raises(OSError, match="disk full"):
        main(["paper", "--layout", "dragging", "--gamma", "0", "--out", str(out), "--samples", "101"])
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_parse_inclinations():
    assert parse_inclinations(["pi/24", "-pi/12", "0.5*pi/3", "0.1"], ()) == (
        math.pi / 24, -math.pi / 12, 0.5 * math.pi / 3, 0.1)
    assert parse_inclinations(None, (0.2,)) == (0.2,)
    with pytest.raises(ValueError, match="pi/2"):
        parse_inclinations(["pi"], ())  # not below pi/2
    with pytest.raises(ValueError, match="divides by zero"):
        parse_inclinations(["pi/0"], ())
    with pytest.raises(ValueError, match="twice"):
        parse_inclinations(["pi/24", "0.1308996938995747"], ())
