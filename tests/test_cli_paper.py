"""``twr-opt paper``: what it writes and prints, and what it refuses."""

import contextlib
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.cli import main
from twr_opt.cli.common import parse_inclinations
from twr_opt.output import paper_files as output
from twr_opt.paper.case import CSV_COLUMNS

EXPECTED_HEADER = ("t,p,x_A,y_A,x_H,y_H,beta,dbeta,ddbeta,psi,dpsi,alpha1,alpha2,alpha3,"
                   "dalpha1,dalpha2,dalpha3,v_A,dv_A,M1,M2,lam1,lam2,N1,N2,N3,mu1,mu2")
FAST = ["--samples", "501"]
ROUTES = Path(__file__).resolve().parents[1] / "examples" / "routes"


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
    assert len(pngs) == 13 and "overlay_dragging_vs_propelling.png" in pngs
    assert sum(n.startswith("loads_") for n in pngs) == 4
    assert "summary.json" in names
    assert not [p for p in out.parent.iterdir() if p.name.endswith(".partial")]
    for name in csvs:
        lines = (out / name).read_text().splitlines()
        assert lines[0] == EXPECTED_HEADER == ",".join(CSV_COLUMNS)
        assert len(lines) == 1 + 2001
        data = np.loadtxt(out / name, delimiter=",", skiprows=1)
        assert data.shape == (2001, 28) and np.all(np.isfinite(data))
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Progress on stderr, the table and the verdict on stdout.
    assert "inverse kinematics" in stderr and "wrote 18 files" in stderr
    assert "the paper's wheel loads" in stderr and stdout.startswith("wheel loads: paper")
    lines = stdout.strip().splitlines()
    assert lines[1].split()[:2] == ["layout", "gamma[rad]"]
    assert sum(line.startswith(("dragging", "propelling")) for line in lines) == 8  # rows, verdicts
    assert sum(": valid (lift-off, friction, round trip checked)" in line for line in lines) == 4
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
    # The load model, the unit of every CSV column, a verdict per case.
    assert summary["wheel_loads"] == "paper" and summary["valid"] is True
    assert list(summary["columns"]) == list(CSV_COLUMNS)
    assert summary["columns"]["M1"] == "N m" and summary["columns"]["mu1"] == "-"
    assert summary["columns"]["dbeta"] == "rad/s" and summary["columns"]["N3"] == "N"
    for c in cases:
        assert c["wheel_loads"] == "paper"
        assert (c["valid"], c["reasons"], c["findings"]) == (True, [], [])
        assert c["checks"] == ["lift-off", "friction", "round trip"]
        assert 0 < c["friction_needed"]["mu1"] < 1 and c["least_load_N"]["N3"] > 0


# The paper's table rows as README and the paper's case have printed them since the
# paper's loads were first reproduced (peak |M1|, |M2| in N m, energy in J):
# (layout, gamma) -> (|M1|max, |M2|max, energy).
TODAYS_FIGURES = {("dragging", math.pi / 24): (0.9865, 0.9859, 67.841),
                  ("dragging", 0.0): (0.5932, 0.5940, 38.745),
                  ("propelling", math.pi / 24): (1.1004, 1.1000, 71.404),
                  ("propelling", 0.0): (0.6159, 0.6154, 38.745)}


def test_paper_mode_reproduces_todays_figures(default_run):
    _, out, _, _ = default_run
    summary = json.loads((out / "summary.json").read_text())
    for c in summary["cases"]:
        m1, m2, energy = TODAYS_FIGURES[(c["layout"], c["gamma"])]
        assert round(c["peaks"]["M1"], 4) == m1 and round(c["peaks"]["M2"], 4) == m2
        assert round(c["energy_J"], 3) == energy


def _static_caster_load(layout: str) -> float:
    """At rest on the level the chassis weight m4 g, at l2 from the axle, is carried
    by the axle and the caster's contact, at l + l4 behind the axle (dragging) or
    l - l4 ahead of it (propelling, the caster trailing D by l4): the moment about
    the axle gives N3 (the wheels' own weight sits on the axle)."""
    p = RobotParams.paper()
    arm = p.l + p.l4 if layout == "dragging" else p.l - p.l4
    return p.m4 * p.g * p.l2 / arm


def test_dynamic_loads_differ_and_hold_the_statics(tmp_path, capsys):
    out = tmp_path / "dyn"
    code = main(["paper", "--wheel-loads", "dynamic", "--gamma", "0", "--no-figures", "--out", str(out),
                 *FAST])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert captured.out.startswith("wheel loads: dynamic") and "from the dynamics" in captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["wheel_loads"] == "dynamic" and summary["settings"]["wheel_loads"] == "dynamic"
    p = RobotParams.paper()
    for c in summary["cases"]:
        assert c["wheel_loads"] == "dynamic" and c["valid"] is True
        data = np.loadtxt(out / c["csv"], delimiter=",", skiprows=1)
        col = {k: data[:, i] for i, k in enumerate(CSV_COLUMNS)}
        # At t = 0 the robot is at rest (the take-off's acceleration starts at zero).
        N3 = _static_caster_load(c["layout"])
        assert col["N3"][0] == pytest.approx(N3, rel=1e-9)
        assert col["N1"][0] + col["N2"][0] == pytest.approx(p.mass * p.g - N3, rel=1e-9)
        # The paper's eq. (18) gives N1 = N2 = N0 (1 - l2/l) at rest on the level, N3 the rest
        # of 2 N0: another caster load altogether.
        assert abs(col["N3"][0] - (2 * p.N0 - 2 * p.static_wheel_load)) > 5.0
        # In motion the loads shift (load transfer): N1 and N2 part somewhere.
        assert np.max(np.abs(col["N1"] - col["N2"])) > 1.0


def test_friction_option_and_an_invalid_case_exit_1(tmp_path, capsys):
    """Judged against a floor of 0.3, the dragging robot on the slope (it needs 0.354 per wheel,
    |F_i|/N_i of the paper's loads) is invalid; the files are written all the same."""
    out = tmp_path / "slippery"
    code = main(["paper", "--friction", "0.3", "--no-figures", "--out", str(out), *FAST])
    captured = capsys.readouterr()
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["valid"] is False and summary["verdict_limits"]["friction"] == 0.3
    verdicts = {(c["layout"], c["gamma"]): c for c in summary["cases"]}
    bad = verdicts[("dragging", math.pi / 24)]
    assert bad["valid"] is False and [f["check"] for f in bad["findings"]] == ["friction", "friction"]
    assert bad["findings"][0]["limit"] == 0.3 and bad["findings"][0]["amount"] > 0.3
    data = np.loadtxt(out / bad["csv"], delimiter=",", skiprows=1)
    mu = data[:, CSV_COLUMNS.index("mu1")]  # every 4th of the 2001 samples the verdict judges
    assert bad["verdict_samples"] == 2001 and bad["findings"][0]["amount"] >= np.max(mu)
    assert bad["findings"][0]["amount"] == pytest.approx(np.max(mu), rel=5e-3)  # 0.354, 0.353
    assert verdicts[("dragging", 0.0)]["valid"] is True  # 0.13 on the level
    assert "dragging, gamma = 0.1309 rad: INVALID: friction: drive wheel 1" in captured.out
    assert "INVALID" in captured.err


def test_a_coarse_grid_is_judged_on_a_fine_one(tmp_path, capsys):
    """Three samples of the paper's motion on the slope see friction 0.231 of the 0.354 the
    dragging robot needs (at t = 6.49 s, between them): the verdict against a floor of 0.3 is
    the 2001-sample one all the same, and the three rows are those of the 2001-sample run."""
    runs = {}
    for n in (3, 2001):
        out = tmp_path / f"n{n}"
        code = main(["paper", "--friction", "0.3", "--layout", "dragging", "--no-figures",
                     "--out", str(out), "--samples", str(n)])
        runs[n] = (code, json.loads((out / "summary.json").read_text()),
                   np.loadtxt(out / "dragging_gamma_7.5deg.csv", delimiter=",", skiprows=1))
    (code3, coarse, rows3), (code, fine, rows) = runs[3], runs[2001]
    assert code3 == code == 1 and rows3.shape == (3, 28) and rows.shape == (2001, 28)
    assert "3 samples (judged on 2001)" in capsys.readouterr().err
    np.testing.assert_allclose(rows3, rows[::1000], rtol=1e-12, atol=1e-12)
    mu = rows3[:, CSV_COLUMNS.index("mu1")]
    assert mu.max() < 0.3 < rows[:, CSV_COLUMNS.index("mu1")].max()
    for a, b in zip(coarse["cases"], fine["cases"], strict=True):
        counts = (a["samples"], a["verdict_samples"], b["samples"], b["verdict_samples"])
        assert counts == (3, 2001, 2001, 2001)
        for key in ("valid", "findings", "friction_needed", "least_load_N", "round_trip_error_m"):
            assert a[key] == b[key], key
    slope = coarse["cases"][0]
    assert slope["valid"] is False and slope["findings"][0]["amount"] == pytest.approx(0.354, abs=5e-4)


def test_a_slope_that_lifts_the_caster_is_invalid(tmp_path, capsys):
    """The propelling robot up 0.4 rad: its caster, ahead of the axle, loses its load over the
    crest (the dynamic loads); the case is reported invalid with the place, exit 1."""
    out = tmp_path / "steep"
    code = main(["paper", "--wheel-loads", "dynamic", "--layout", "propelling", "--gamma", "0.4",
                 "--no-figures", "--out", str(out), *FAST])
    capsys.readouterr()
    assert code == 1
    case = json.loads((out / "summary.json").read_text())["cases"][0]
    lift = [f for f in case["findings"] if f["check"] == "lift-off"]
    assert case["valid"] is False and len(lift) == 1 and "N3" in lift[0]["message"]
    data = np.loadtxt(out / case["csv"], delimiter=",", skiprows=1)
    N3 = data[:, CSV_COLUMNS.index("N3")]
    # The verdict judges 2001 samples, of which the CSV's 501 are every 4th (over two crests of
    # nearly the same least load: the place may be the other one's).
    assert lift[0]["amount"] <= N3.min() < 0 and lift[0]["amount"] == pytest.approx(N3.min(), rel=1e-2)
    near = np.argmin(np.abs(data[:, 0] - lift[0]["t"]))
    assert N3[near] == pytest.approx(lift[0]["amount"], rel=1e-2)


def test_route_segment_gamma_applies_to_its_samples(tmp_path, capsys):
    """examples/routes/ramp.toml: 2 m up 5 deg, then level. Its torques equal, on the ramp, those
    of the same route without grades run at --gamma 5 deg and, on the level, those at 0."""
    ramp = ROUTES / "ramp.toml"
    text = ramp.read_text().replace('gamma = "5 deg"', "").replace("gamma = 0.0", "")
    flat = tmp_path / "flat.toml"
    flat.write_text(text)
    runs = {}
    for name, extra in (("route", ["--route", str(ramp)]),
                        ("at5", ["--route", str(flat), "--gamma", "5*pi/180"]),
                        ("at0", ["--route", str(flat), "--gamma", "0"])):
        out = tmp_path / name
        assert main(["paper", "--layout", "dragging", "--no-figures", "--out", str(out), *FAST, *extra]) == 0
        summary = json.loads((out / "summary.json").read_text())
        runs[name] = (summary, np.loadtxt(out / summary["cases"][0]["csv"], delimiter=",", skiprows=1))
    capsys.readouterr()
    summary, route = runs["route"]
    assert summary["route"]["segment_lengths"][0] == pytest.approx(2.0)
    assert summary["cases"][0]["gamma"] is None  # no single gamma: the route's grades
    assert summary["route_grades"] == pytest.approx([math.radians(5), 0.0, 0.0, 0.0, 0.0])
    assert summary["cases"][0]["gamma_per_sample"]["min"] == 0.0
    p = route[:, CSV_COLUMNS.index("p")]
    on_ramp = p < summary["route"]["breakpoints"][1]
    assert 0 < on_ramp.sum() < p.size
    M1 = CSV_COLUMNS.index("M1")
    np.testing.assert_allclose(route[on_ramp, M1], runs["at5"][1][on_ramp, M1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(route[~on_ramp, M1], runs["at0"][1][~on_ramp, M1], rtol=0, atol=1e-12)
    assert np.max(np.abs(route[on_ramp, M1] - runs["at0"][1][on_ramp, M1])) > 0.1
    # A route with a gamma on every segment takes no --gamma.
    assert main(["paper", "--route", str(ramp), "--gamma", "0", "--out", str(tmp_path / "x")]) == 2
    assert "--gamma does not apply" in capsys.readouterr().err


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
    ["--take-off", "0"], ["--friction", "0"], ["--friction", "x"],
    ["--route", "no-such-route.toml"], ["--route", "x.toml", "--amplitude", "0.5"],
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


def test_unknown_load_model_is_refused(tmp_path, capsys):
    code = main(["paper", "--wheel-loads", "static", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "wheel_loads" in err[0] and "'static'" in err[0]
    assert list(tmp_path.iterdir()) == []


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


def test_a_repeated_gamma_adds_inclinations():
    """``--gamma 0 --gamma=-pi/24`` solved the last alone, silently."""
    from twr_opt.cli import build_parser

    for command in (["paper"], ["optimize", "--objective", "min-time"]):
        args = build_parser().parse_args([*command, "--gamma", "0", "--gamma=-pi/24", "--gamma", "0.1"])
        assert args.gamma == ["0", "-pi/24", "0.1"], command
