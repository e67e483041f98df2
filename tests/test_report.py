"""The reproduction of the seed's chapter 6: each experiment at small settings, the report, the CLI.

Every test runs something small and checks its outcome; nothing depends on the working directory.
"""

import base64
import importlib.util
import io
import os
import re
from html.parser import HTMLParser

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from icubkin import cli, sim  # noqa: E402
from icubkin.report import common as C  # noqa: E402
from icubkin.report import render  # noqa: E402
from icubkin.report import reproduce as R  # noqa: E402
from icubkin.report.experiments import circle_controller as CC  # noqa: E402
from icubkin.report.experiments import circle_ik as CI  # noqa: E402
from icubkin.report.experiments import gait, orientation, out_of_reach, reach, reach_claims, torso, tree, walking  # noqa: E402
from icubkin.report.experiments import sim_circle as S  # noqa: E402
from icubkin.report.experiments.fk import fk_experiment  # noqa: E402
from icubkin.report.progress import Progress  # noqa: E402
from icubkin.robots.icub import poses  # noqa: E402

pytestmark = pytest.mark.slow  # minutes of work in all: kept out of `pytest -m "not slow"`

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# --- the choices ------------------------------------------------------------------------------
def test_goal_is_reachable_within_the_limits_in_front_of_the_right_hand():
    a = C.arm()
    q = a.q_from_dict({f"r_{k}": v for k, v in poses.REACH_ARM.items()})  # not clipped
    assert np.all((q >= a.lower) & (q <= a.upper))
    p = poses.reach_goal(C.arm())[:3, 3]
    assert p[0] < -0.15 and p[1] > 0.05  # in front (-x) and to the right (+y) in the root frame


def test_seed_circle_lies_on_the_circle_with_the_goal_orientation():
    c = poses.seed_circle(C.arm(), n=12, radius=0.05)
    d = np.linalg.norm(c.points - c.center, axis=1)
    np.testing.assert_allclose(d, 0.05, atol=1e-12)
    np.testing.assert_allclose((c.points - c.center) @ c.normal, 0.0, atol=1e-12)
    np.testing.assert_allclose(c.poses[:, :3, :3], np.broadcast_to(poses.reach_goal(C.arm())[:3, :3], (12, 3, 3)))


# --- 6.1 / 6.2 --------------------------------------------------------------------------------
def test_fk_matches_the_seed_printed_frames():
    fk = fk_experiment()
    assert len(fk.comparisons) == 4
    assert max(c.max_abs_diff for c in fk.comparisons) < 1e-5
    assert fk.chain_vs_tree < 1e-12


# --- 6.3 reaching -------------------------------------------------------------------------------
def test_lambda_zero_at_the_singular_start_stays_finite_but_convulses():
    g = reach.reach_grid(
        lambdas=(0.0,), elbows=(0.0,), solvers=("wdls",), tolerances=(0.1,), max_steps=40, with_default=False
    )
    r = g.run("wdls", 0.1, 0.0, 0.0)
    assert r.finite and np.all(np.isfinite(r.q_final))  # the seed got NaN; KDL 1.5 + our guard do not
    assert r.sigma_min > C.KDL_EPS and r.damped_steps == 0  # so wdls never switched its damping on
    assert r.qdot_peak > reach_claims.VIOLENT_QDOT and not r.converged  # the "convulsion"
    assert reach_claims.claim_holds(g, r) is True


def test_wdls_lambda_is_inert_where_the_seed_formula_is_not():
    g = reach.reach_grid(
        lambdas=(0.1, 0.3), elbows=(0.3,), solvers=("wdls", "dls"), tolerances=(0.1,), max_steps=200, with_default=False
    )
    assert not g.lambda_has_effect("wdls", 0.1)
    assert g.lambda_has_effect("dls", 0.1)
    assert g.run("dls", 0.1, 0.3, 0.3).pos_error > g.run("dls", 0.1, 0.1, 0.3).pos_error
    assert g.run("wdls", 0.1, 0.1, 0.3).converged
    # the strict tolerance shows what really converges: far tighter than e = 0.1
    s = reach.reach_grid(
        lambdas=(0.1,), elbows=(0.3,), solvers=("dls",), tolerances=(1e-3,), max_steps=400, with_default=False
    ).run("dls", 1e-3, 0.1, 0.3)
    assert s.converged and s.pos_error < 0.005 < g.run("dls", 0.1, 0.1, 0.3).pos_error


def test_default_ik_reaches_the_goal_from_the_singular_start():
    runs = reach.default_reach_grid(elbows=(0.0, 0.3))
    assert len(runs) == 4
    for r in runs:
        assert r.success and r.within_limits and r.pos_error < 1e-4 and r.reason == "converged"
    frozen = [r for r in runs if r.torso == "frozen"]
    assert all(np.all(r.q[:3] == 0) for r in frozen)  # the torso did not move


# --- 6.3.1 / 6.3.2 -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_circle():
    return poses.seed_circle(C.arm(), n=6)


def test_controller_circle_budgets_and_limits(small_circle):
    specs = [
        dict(label="b16", figure="", solver="wdls", lam=0.1, limits=True, budget=16, tolerance=1e-3),
        dict(label="b200", figure="", solver="wdls", lam=0.1, limits=True, budget=200, tolerance=1e-3),
        dict(label="nolim", figure="", solver="wdls", lam=0.1, limits=False, budget=200, tolerance=1e-3),
    ]
    cc = CC.circle_controller(small_circle, specs)
    b16, b200, nolim = (cc.by_label(k) for k in ("b16", "b200", "nolim"))
    assert b200.distances.mean() < b16.distances.mean()
    assert b200.converged.all() and b200.max_mm < 2.0
    assert b200.outside == () and len(nolim.outside) > 0  # clamped vs. free to leave the limits
    assert set(b200.touched_lower + b200.touched_upper) <= set(C.arm().joint_names[3:])
    assert len(b200.reached) == small_circle.n and b200.steps == int(b200.steps_per_point.sum())


def test_default_reaches_the_circle_within_limits_where_nr_jl_clamping_does_not(small_circle):
    ci = CI.circle_ik(small_circle)
    jl = ci.by_label("NR_JL, limits (Fig. 6.13 a)")
    nl = ci.by_label("NR_JL, no limits (Fig. 6.13 b)")
    df = ci.by_label("default, limits, torso frozen")
    assert jl.within_limits.all() and jl.fraction_ok < 1.0 and jl.max_mm > 10.0
    assert nl.max_mm < 1e-3 and not nl.within_limits.all()  # Fig. 6.13 (b): on the points, out of limits
    assert df.ok.all() and df.within_limits.all() and df.max_mm < 1e-2
    assert np.all(df.q[:, :3] == 0.0)  # torso frozen


def test_out_of_reach_default_says_so():
    o = out_of_reach.out_of_reach(beyond=1.0, max_steps=60)
    d = {r.label: r for r in o.runs}
    for label in ("default, torso frozen", "default, torso free"):
        assert d[label].success is False and d[label].reason == "target out of reach"
    assert d["default, torso free"].distance >= o.bound_free > 0
    assert d["default, torso frozen"].distance >= o.bound_frozen > o.bound_free
    ctrl = [r for r in o.runs if r.path is not None]
    assert all(np.all(np.isfinite(r.q)) and r.distance < o.start_distance for r in ctrl)  # it approaches


# --- future work ------------------------------------------------------------------------------------
def test_orientation_study(small_circle):
    o = orientation.orientation_study(small_circle)
    get = {(r.orientation, r.method): r for r in o.runs}
    assert get[("goal", "default, torso free")].fraction_ok == 1.0
    assert get[("position only", "NR_JL (seed's)")].fraction_ok == 1.0
    assert get[("hanging hand", "default, torso free")].fraction_ok < 1.0


def test_freeing_the_torso_helps():
    t = torso.torso_study((0.08,), n=8)
    assert t.get(0.08, "default", "free").fraction_ok == 1.0
    assert t.get(0.08, "default", "frozen").fraction_ok < 1.0
    assert t.get(0.08, "nr_jl", "free").fraction_ok > t.get(0.08, "nr_jl", "frozen").fraction_ok


def test_tree_ik_beats_chain_ik_on_both_hands():
    t = tree.tree_study(pairs=12, seed=1)
    assert t.success["tree"] >= 0.9
    assert t.success["tree"] > t.success["chains, torso frozen at 0"]
    assert t.torso_mismatch > 1e-3 and t.example_targets.shape == (2, 4, 4)


# --- the report ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def quick_results():
    return R.run_all(C.Settings.quick_settings())


@pytest.fixture(scope="module")
def report_dir(quick_results, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    page = render.write_report(quick_results, out)
    assert page == (out / "index.html").resolve()
    return out


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs, self.tags, self.ids = [], [], set()

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for k, v in attrs:
            if k in ("src", "href", "srcset", "data", "poster", "action"):
                self.refs.append((tag, k, v or ""))
            if k == "id":
                self.ids.add(v)


def test_report_has_every_section_and_figure(quick_results, report_dir):
    page = (report_dir / "index.html").read_text(encoding="utf-8")
    p = _Refs()
    p.feed(page)
    for anchor in render.SECTIONS:
        assert anchor in p.ids, anchor
    names = render.figure_names(quick_results)
    assert set(render.FIGURES) <= set(names)
    for name in names:
        assert f"fig-{name}" in p.ids, name
        png = (report_dir / "figures" / f"{name}.png").read_bytes()
        assert png.startswith(PNG_MAGIC) and len(png) > 10_000
    imgs = [v for tag, k, v in p.refs if tag == "img"]
    assert len(imgs) == len(names)
    for v in imgs:
        assert v.startswith("data:image/png;base64,")
        assert base64.b64decode(v.split(",", 1)[1]).startswith(PNG_MAGIC)
    md = (report_dir / "report.md").read_text(encoding="utf-8")
    for name in names:
        assert f"(figures/{name}.png)" in md
    assert md.count("\n## ") == page.count("<h2")


def test_report_is_self_contained(report_dir):
    page = (report_dir / "index.html").read_text(encoding="utf-8")
    p = _Refs()
    p.feed(page)
    assert p.refs
    for tag, k, v in p.refs:
        assert v.startswith("data:") or v.startswith("#"), (tag, k, v[:80])
    assert "script" not in p.tags and "link" not in p.tags and "iframe" not in p.tags
    assert not re.search(r"url\(\s*['\"]?(?!data:)", page)
    assert "@import" not in page


def test_report_numbers_come_from_the_run(quick_results, report_dir):
    md = (report_dir / "report.md").read_text(encoding="utf-8")
    res = quick_results
    g = res.grid
    r = g.run("dls", C.SEED_TOLERANCE, 0.2, 0.3)
    assert f"{r.steps} steps, {render.mm(r.pos_error)}" in md
    assert "| tree | " in md and render.pct(res.tree.success["tree"]) in md
    assert f"{res.tree.pairs} random reachable pairs" in md
    jl = res.circle_ik.by_label("NR_JL, limits (Fig. 6.13 a)")
    assert f"{int(jl.ok.sum())}/{len(jl.ok)}" in md
    assert "Mode: **quick" in md
    assert f"step budget {res.settings.max_steps} per goal" in md


# --- the circle in simulation (MuJoCo) ---------------------------------------------------------------
def _needs_mujoco():
    """Skip where MuJoCo is missing, unless the environment variable CI is set: then fail."""
    if importlib.util.find_spec("mujoco") is None:
        msg = "MuJoCo is not installed (pip install 'icubkin[sim]')"
        if os.environ.get("CI"):
            pytest.fail(msg + "; CI is set, so this is a failure")
        pytest.skip(msg + "; set CI to make this a failure")


def _section(md: str) -> str:
    return md.split("## The circle in simulation", 1)[1].split("\n## ", 1)[0]


def test_simulation_section_has_its_figures_and_table(quick_results, report_dir):
    _needs_mujoco()
    x = quick_results.simulation
    assert x.available and x.trajectory == S.SIM_TRAJECTORY and x.within_limits
    assert [r.model for r in x.runs] == list(S.MODELS)
    page = (report_dir / "index.html").read_text(encoding="utf-8")
    p = _Refs()
    p.feed(page)
    assert "sim-circle" in p.ids and "fig-sim_circle" in p.ids
    md = (report_dir / "report.md").read_text(encoding="utf-8")
    sec = _section(md)
    assert "(figures/sim_circle.png)" in sec and "> Finding:" in sec
    table = [ln for ln in sec.splitlines() if ln.startswith("| ")]
    assert len(table) == 1 + len(x.runs)  # header + one row per simulated robot
    assert all(any(ln.startswith(f"| {r.label} |") for ln in table) for r in x.runs)
    # the numbers of the table come from the run
    pr = x.run("printed")
    assert f"{render.mm(pr.vs_dh.mean())} / {render.mm(pr.vs_dh.max())}" in sec
    assert f"{render.mm(x.run('dh').settle_error.mean())} / {render.mm(x.run('dh').settle_error.max())}" in sec
    # the plot: metres, the frame named
    fig = S.fig_sim_circle(quick_results)
    labels = [a.get_xlabel() for a in fig.axes] + [a.get_ylabel() for a in fig.axes]
    for axis in ("x", "y", "z"):
        assert any(lab.startswith(f"{axis} [m] ({render.FRAME}") for lab in labels), (axis, labels)
    if x.images:  # rendering worked: the MuJoCo frame is there
        assert "fig-sim_frame" in p.ids and (report_dir / "figures" / "sim_frame.png").stat().st_size > 10_000
        assert set(x.images) == set(S.RENDERED) and x.images["dh"].shape == (480, 640, 3)
    else:
        assert x.render_reason and "No OpenGL backend" in sec
        if os.environ.get("CI"):
            pytest.fail(f"CI is set but MuJoCo rendered no frame: {x.render_reason}")


def test_simulated_dh_model_settles_and_the_printed_webots_model_is_off(quick_results):
    _needs_mujoco()
    x = quick_results.simulation
    dh, pr = x.run("dh"), x.run("printed")
    assert dh.settle_error.max() < 1e-3 and dh.vs_dh.max() < 1e-3  # gravity compensated: on the kinematic hand
    assert np.linalg.norm(dh.centre - x.circle.center) < 1e-3 and abs(dh.radius - x.circle.radius) < 1e-3
    assert pr.settle_error.max() < 1e-3  # its servos settle just as well ...
    assert x.from_dh("printed").min() > 0.01  # ... on another arm: every point > 10 mm off
    assert np.linalg.norm(x.centre_from_dh("printed")) > 0.01 and x.tilt("printed") > 1.0
    assert x.from_dh("corrected_axes").max() < 2e-3  # the DH axes fix it (hand-read coordinates)
    assert x.axis_angles["r_shoulder_pitch"][0] > 10 and x.axis_angles["r_elbow"][0] < 0.5
    assert x.run("dh_nocomp").settle_error.max() > 5e-3  # no compensation: the hand sags


def test_report_renders_without_mujoco(monkeypatch, quick_results, tmp_path):
    def missing():
        raise sim.SimUnavailable("MuJoCo is not installed (No module named 'mujoco'); pip install 'icubkin[sim]'")

    monkeypatch.setattr(sim, "import_mujoco", missing)  # what the report calls
    x = S.sim_circle(poses.seed_circle(C.arm(), n=4), np.zeros((4, C.arm().nq)))
    assert not x.available and "not installed" in x.reason
    g = gait.run(C.Settings.quick_settings(), quick_results, Progress(enabled=False))
    assert not g.available and "not installed" in g.reason
    w = walking.run(C.Settings.quick_settings(), quick_results, Progress(enabled=False))
    assert not w.available and "not installed" in w.reason
    res = quick_results.replace(simulation=x, gait=g, walking=w)
    assert render.figure_names(res) == render.FIGURES
    page = render.write_report(res, tmp_path / "rep")
    p = _Refs()
    p.feed(page.read_text(encoding="utf-8"))
    assert set(render.SECTIONS) <= p.ids and not any(i.startswith("fig-sim") for i in p.ids)
    assert all(f"fig-{n}" in p.ids for n in render.FIGURES)
    sec = _section((tmp_path / "rep" / "report.md").read_text(encoding="utf-8"))
    assert "MuJoCo is not installed here" in sec and "icubkin[sim]" in sec
    assert "libegl1" in sec and "libosmesa6" in sec and "| " not in sec
    gsec = _gait_section((tmp_path / "rep" / "report.md").read_text(encoding="utf-8"))
    assert "Not run here" in gsec and "icubkin[sim,official]" in gsec and "| " not in gsec
    wsec = _walking_section((tmp_path / "rep" / "report.md").read_text(encoding="utf-8"))
    assert "Not run here" in wsec and "| " not in wsec


def test_report_without_opengl_keeps_the_plot_and_table(monkeypatch, quick_results, tmp_path):
    _needs_mujoco()
    c = poses.seed_circle(C.arm(), n=4)
    q = CI.circle_ik(c).by_label(S.SIM_TRAJECTORY).q
    # MuJoCo already imported, no backend chosen yet, MUJOCO_GL=disable: what a machine without OpenGL records
    with sim.fresh_gl_choice():
        monkeypatch.setenv("MUJOCO_GL", "disable")
        assert sim.gl_backend() == "disable"
        x = S.sim_circle(c, q, models=("dh", "printed"), move_time=0.1, hold_time=0.3)
    assert x.available and not x.images and "OpenGL" in x.render_reason
    assert x.run("dh").settle_error.max() < 1e-3 and x.from_dh("printed").min() > 0.01
    res = quick_results.replace(simulation=x)
    optional = {**gait.EXPERIMENT.figures, **walking.EXPERIMENT.figures}
    assert [n for n in render.figure_names(res) if n not in optional] == [*render.FIGURES, "sim_circle"]
    render.write_report(res, tmp_path / "rep")
    sec = _section((tmp_path / "rep" / "report.md").read_text(encoding="utf-8"))
    assert "(figures/sim_circle.png)" in sec and "sim_frame" not in sec
    assert "No OpenGL backend rendered offscreen here" in sec and "libosmesa6" in sec
    assert sum(ln.startswith("| ") for ln in sec.splitlines()) == 3  # header + the two robots
    assert "> Finding:" in sec


def _gait_section(md: str) -> str:
    return md.split("## Gait stability", 1)[1].split("\n## ", 1)[0]


def _walking_section(md: str) -> str:
    return md.split("## Walking: the iCub in MuJoCo", 1)[1].split("\n## ", 1)[0]


def test_walking_section_quotes_the_walk(quick_results, report_dir):
    """The quick report walks 2 steps; the table quotes that walk's summary, beside the published speeds."""
    _needs_mujoco()
    x = quick_results.walking
    assert x.available and x.setting == "quick (2 steps)" and not x.fast
    s = x.summary
    assert s["steps_completed"] == 2 and s["fell"] is False
    sec = _walking_section((report_dir / "report.md").read_text(encoding="utf-8"))
    g = s["goals"]["min_zmp_margin_m"]
    verdict = "met" if g["passed"] else "**missed**"
    assert f"| {g['value'] * 1e3:.1f} mm | ≥ 10.0 mm | {verdict} |" in sec
    assert "| steps completed | 2 | 2 | met |" in sec and "| fell | no | no | met |" in sec
    assert "0.28-0.41 m/s" in sec and "(figures/walk.png)" in sec and "> What it depends on" in sec


def test_gait_section_reports_the_balance_run(quick_results, report_dir):
    """The quick report runs the CI balance setting; its table and bullets quote that run's summary."""
    _needs_mujoco()
    x = quick_results.gait
    assert x.available and x.setting == "short (CI)" and x.summary["passed"]
    sec = _gait_section((report_dir / "report.md").read_text(encoding="utf-8"))
    s = x.summary
    assert (
        f"| least ZMP margin inside the support polygon | {render.mm(s['min_zmp_margin_m'])} | at least 10 mm | met |"
        in sec
    )
    assert f"| time on one foot | {s['single_support_s']:.2f} s | at least 2 s | met |" in sec
    assert f"{s['reach_m'] * 100:.1f} cm ahead of the standing shoulders" in sec
    assert "(figures/balance.png)" in sec and "> What it depends on" in sec
    if os.environ.get("CI") or x.stills is not None:
        assert x.stills is not None and x.stills.shape[2] == 3, x.render_reason
        assert "(figures/balance_stills.png)" in sec


def test_controllers_section_quotes_its_runs(quick_results, report_dir):
    """The three controllers on Pattacini's protocol: the table's numbers are the runs' summaries."""
    x = quick_results.controllers
    md = (report_dir / "report.md").read_text(encoding="utf-8")
    sec = md.split("## The seed's controller beside", 1)[1].split("\n## ", 1)[0]
    for (protocol, c), s in x.summary.items():
        assert f"{render.mm(s['path_deviation_max_m'])} / {render.mm(s['path_deviation_rms_m'])}" in sec, (protocol, c)
    mj, rr = x.summary[("p2p", "minjerk")], x.summary[("p2p", "resolved-rate")]
    assert mj["constraint_violation_max"] <= 1e-9 < rr["constraint_violation_max"]  # iKin's rows: held / broken
    assert mj["jerk_rms_m_s3"] < rr["jerk_rms_m_s3"] and mj["final_error_m"] < 1e-3
    st = x.summary[("p2p", "minjerk-straight")]
    assert st["path_deviation_max_m"] < mj["path_deviation_max_m"] and {p for p, _ in x.summary} == {
        "p2p",
        "lemniscate",
    }
    verdict = "meets every goal" if all(g["passed"] for g in st["goals"].values()) else "misses"
    assert f"The straight setting {verdict}" in sec
    assert "(figures/controllers_p2p.png)" in sec and "(figures/controllers_speed.png)" in sec


def test_mm_formatting():
    assert render.mm(0.0954) == "95.4 mm"
    assert render.mm(0.1234) == "123 mm"
    assert render.mm(2.1e-7) == "2e-04 mm"
    assert render.mm(float("nan")) == "NaN"


# --- the CLI and the progress bar -------------------------------------------------------------------
def test_cli_reproduce_prints_the_page(monkeypatch, quick_results, tmp_path, capsys):
    seen = {}

    def fake_run_all(settings=None, progress=None):
        seen["quick"] = settings.quick
        return quick_results

    monkeypatch.setattr(R, "run_all", fake_run_all)
    code = cli.main(["reproduce", "--out", str(tmp_path / "rep"), "--quick"])
    out = capsys.readouterr()
    assert code == 0 and seen["quick"] is True
    page = out.out.strip().splitlines()[-1]
    assert page.endswith("index.html") and (tmp_path / "rep" / "index.html").exists()
    assert "figures and the page" in out.err  # progress on stderr


def test_cli_reproduce_bad_out_exits_2(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("x")
    code = cli.main(["reproduce", "--out", str(f), "--quick"])
    err = capsys.readouterr().err
    assert code == 2 and "not a directory" in err and err.count("\n") == 1


def test_progress_bar_modes():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    s = io.StringIO()
    bar = Progress(stream=s)
    bar.start("stage", 3)
    for _ in range(3):
        bar.advance()
    assert bar.done() >= 0 and "stage ..." in s.getvalue() and "done in" in s.getvalue()
    t = Tty()
    bar = Progress(stream=t)
    bar.start("tty stage", 2)
    bar.advance()
    bar.advance()
    bar.done()
    assert "\r[" in t.getvalue() and "2/2" in t.getvalue()
    q = io.StringIO()
    bar = Progress(stream=q, enabled=False)
    bar.start("x", 1)
    bar.done()
    assert q.getvalue() == ""
