"""Randomised campaigns (``icubkin campaign walk``): trials drawn per (seed, index), so the same seed gives
the same table from 1 or 2 workers; a stopped campaign resumes; another campaign's folder is refused;
the survival rate's interval is Wilson's."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

from icubkin.errors import IcubkinError
from icubkin.experiments.campaign import CampaignSettings, draw_trials, wilson_interval


def test_a_trial_depends_on_its_seed_and_index_only():
    few, many = draw_trials(CampaignSettings(trials=4, seed=3)), draw_trials(CampaignSettings(trials=9, seed=3))
    for a, b in zip(few, many):
        assert (a.impulse, a.direction_deg, a.phase, a.t_push) == (b.impulse, b.direction_deg, b.phase, b.t_push)
    other = draw_trials(CampaignSettings(trials=4, seed=4))
    assert [t.direction_deg for t in other] != [t.direction_deg for t in few]


def test_draws_cover_the_protocol():
    specs = draw_trials(CampaignSettings(trials=200, seed=0, impulse=(2.0, 12.0), model_errors=True))
    d = np.array([s.direction_deg for s in specs])
    phase = np.array([s.phase for s in specs])
    imp = np.array([s.impulse for s in specs])
    assert d.min() >= 0.0 and d.max() < 360.0 and np.histogram(d, bins=4, range=(0, 360))[0].min() > 30
    assert phase.min() >= 0.0 and phase.max() < 1.0
    assert imp.min() >= 2.0 and imp.max() <= 12.0
    friction = np.array([s.friction for s in specs])
    assert friction.min() >= 0.4 and friction.max() <= 1.0
    assert all(s.sensing == "robot" and 0.0 <= s.delay_ms <= 10.0 for s in specs)
    floors = [s.floor.split(":")[0] for s in specs]
    assert {"plate", "step"} == set(floors)
    # the push lands in the third step: from its lift-off (0.8 s + 2 x 0.9 s on the iCub) over one step
    t = np.array([s.t_push for s in specs])
    assert np.all((t >= 2.6 - 1e-9) & (t < 3.5))


def test_wilson_interval():
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson_interval(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    lo, hi = wilson_interval(64, 64)
    assert hi == 1.0 and lo == pytest.approx(0.9434, abs=1e-4)
    with pytest.raises(IcubkinError):
        wilson_interval(0, 0)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(trials=0), "trials"),
        (dict(impulse=-1.0), "impulse"),
        (dict(impulse=(5.0, 2.0)), "impulse"),
        (dict(steps=2, push_step=3), "push_step"),
        (dict(push_duration=0.0), "push_duration"),
    ],
)
def test_bad_campaigns_are_refused(kw, match):
    with pytest.raises(IcubkinError, match=match):
        CampaignSettings(**kw)


HAS_SIM = all(importlib.util.find_spec(m) is not None for m in ("mujoco", "icub_models", "distributed"))


@pytest.mark.slow
@pytest.mark.skipif(not HAS_SIM, reason="needs mujoco, icub-models and dask.distributed")
def test_four_trials_give_the_same_table_from_one_and_two_workers(tmp_path):
    from icubkin.cli.main import main

    args = ["campaign", "walk", "--trials", "4", "--seed", "5", "--steps", "2", "--impulse", "1:4", "--json"]
    codes = [main([*args, "--workers", str(w), "--out", str(tmp_path / f"w{w}")]) for w in (1, 2)]
    one, two = ((tmp_path / f"w{w}" / "trials.csv").read_text() for w in (1, 2))
    assert one == two and len(one.splitlines()) == 5
    s = json.loads((tmp_path / "w2" / "summary.json").read_text())
    assert s["survival"]["trials"] == 4 and codes[1] == (0 if s["goal"]["passed"] else 1)
    assert (tmp_path / "w2" / "survival_polar.png").stat().st_size > 0
    assert (tmp_path / "w2" / "survival_impulse.png").stat().st_size > 0
    import xarray as xr

    ds = xr.open_zarr(tmp_path / "w2" / "trials.zarr")
    assert ds.sizes["trial"] == 4 and set(ds["survived"].values.tolist()) <= {True, False}
    # resumed: nothing re-run, the same table
    main([*args, "--workers", "1", "--out", str(tmp_path / "w1")])
    again = json.loads((tmp_path / "w1" / "summary.json").read_text())
    assert again["resumed_trials"] == 4 and (tmp_path / "w1" / "trials.csv").read_text() == one
    # another seed's campaign in the same folder is refused, naming the problem
    other = ["campaign", "walk", "--trials", "4", "--seed", "6", "--steps", "2", "--impulse", "1:4"]
    assert main([*other, "--workers", "1", "--out", str(tmp_path / "w1")]) != 0


@pytest.mark.slow
@pytest.mark.skipif(not HAS_SIM, reason="needs mujoco and icub-models")
def test_a_model_error_trial_runs_to_its_end():
    """Trial 0 of seed 0's model-error campaign (masses, friction, offsets, delay, noise, a 10 mm step
    or plate): a foot pressed down on a floor piece's edge once made the truth's centre of pressure
    raise (a negative vertical sum) and ended the campaign; now the trial finishes with its outcome."""
    from icubkin.experiments.campaign import run_trial

    spec = draw_trials(CampaignSettings(trials=1, seed=0, impulse=0.0, model_errors=True))[0]
    assert spec.floor and spec.sensing == "robot"
    row = run_trial(spec)
    assert row["error"] == "" and row["steps_completed"] >= 0
    assert row["survived"] == (not row["fell"] and row["steps_completed"] == 10)
