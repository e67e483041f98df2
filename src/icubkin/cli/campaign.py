"""``icubkin campaign walk``: randomised pushed and perturbed walks on Dask (:mod:`icubkin.experiments.campaign`).

Writes ``trials.zarr``, ``trials.csv``, ``survival_polar.png`` (and ``survival_impulse.png`` for an
impulse range) and ``summary.json`` into ``--out``; resumes from the trials already there; exits 1
when the survival rate is below the issue's 95 % (the summary says by how much).
"""

from __future__ import annotations

import json

from ..errors import IcubkinError
from ..options import count
from .common import add_command, add_json, add_robot

EXAMPLES = [
    "campaign walk --trials 64 --seed 0 --impulse 7.5 --out out/campaign",
    "campaign walk --trials 64 --seed 1 --impulse 2:12 --out out/impulses",
    "campaign walk --trials 64 --seed 2 --model-errors --impulse 0 --out out/rough",
    "campaign walk --trials 256 --scheduler tcp://10.0.0.5:8786 --out out/big",
]


def _impulse(text: str):
    try:
        if ":" in text:
            lo, hi = (float(v) for v in text.split(":"))
            return (lo, hi)
        return float(text)
    except ValueError:
        raise IcubkinError(f"--impulse {text!r}: a number of N s, or LO:HI") from None


def _campaign(args) -> int:
    from ..experiments.campaign import CampaignSettings
    from ..experiments.campaign_files import run_campaign

    settings = CampaignSettings(
        robot=args.robot,
        trials=count(args.trials, "--trials", minimum=1),
        seed=int(args.seed),
        steps=count(args.steps, "--steps", minimum=1),
        impulse=_impulse(args.impulse),
        push_duration=float(args.push_duration),
        model_errors=bool(args.model_errors),
        push_step=min(3, int(args.steps)),
        step_adjustment=not args.no_step_adjustment,
    )
    s = run_campaign(settings, args.out, scheduler=args.scheduler, workers=args.workers)
    v = s["survival"]
    if args.json:
        print(json.dumps(s))
    else:
        lo, hi = v["ci95"]
        sag, lat = (s["by_direction"][k].get("rate", float("nan")) for k in ("sagittal", "lateral"))
        print(
            f"campaign {args.kind}: {v['survived']} of {v['trials']} survived ({100 * v['rate']:.1f} %, "
            f"95 % CI {100 * lo:.1f}-{100 * hi:.1f} %); sagittal {sag:.2f}, lateral {lat:.2f}; "
            f"{s['wall_s']:.0f} s; files in {args.out}"
        )
    return 0 if s["goal"]["passed"] else 1


def register(subparsers) -> None:
    """Add ``campaign`` to the ``icubkin`` parser's subparsers."""
    p = add_command(
        subparsers,
        "campaign",
        "randomised pushes and model errors on Dask, one walk a trial (pip install icubkin[sim,official,dask])",
        EXAMPLES,
    )
    p.add_argument("kind", choices=("walk",), help="what each trial runs (balance campaigns: not yet)")
    add_robot(p)
    p.add_argument("--trials", type=int, default=64, help="number of trials (default 64)")
    p.add_argument("--seed", type=int, default=0, help="the campaign's seed: trial i draws from (seed, i)")
    p.add_argument("--steps", type=int, default=10, help="steps of each walk (default 10)")
    p.add_argument("--impulse", default="7.5", help="push impulse [N s], or LO:HI drawn uniformly (0: no push)")
    p.add_argument("--push-duration", type=float, default=0.05, help="how long each push lasts [s] (default 0.05)")
    p.add_argument("--model-errors", action="store_true", help="masses, friction, offsets, delay, noise, a floor")
    p.add_argument("--no-step-adjustment", action="store_true", help="keep the planned footsteps (for comparison)")
    p.add_argument("--scheduler", default=None, help="a running Dask scheduler's address (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None, help="the LocalCluster's workers (default: one per core)")
    p.add_argument("--out", required=True, help="output folder (a campaign there is resumed)")
    add_json(p)
    p.set_defaults(func=_campaign)
