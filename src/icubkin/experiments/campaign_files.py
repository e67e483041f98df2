"""A campaign run on Dask and written down: one task a trial, resumable, a table, plots and a summary.

``run_campaign(settings, out)`` draws the trials (:func:`~.campaign.draw_trials`), skips those whose
row is already in ``out/trials/`` (a campaign stopped half-way resumes; a folder holding another
campaign's trials is refused), runs the rest as Dask tasks (a LocalCluster of ``workers`` processes,
or a running cluster by its scheduler's address) with a progress bar, writing each row as it comes,
and then writes:

- ``trials.zarr`` (an xarray Dataset over the dimension ``trial``, one variable a column) and
  ``trials.csv``: every trial's parameters and outcome, in trial order;
- ``survival_polar.png``: each trial at its push direction (angle, start frame: 0 the walking
  direction, 90 the robot's left) and gait phase (radius), survived or fallen; ``survival_impulse.png``:
  survival against the impulse (binned) when the impulse varies;
- ``summary.json``: the survival rate with its 95 % Wilson interval, per direction sector (sagittal:
  within 45 degrees of forward or backward; lateral: the rest), the wall time and the workers, and
  the trials that raised (each counted as not survived, its reason in the table's ``error``).

SI units, degrees for directions.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..errors import IcubkinError
from .campaign import CampaignSettings, draw_trials, run_trial, wilson_interval

__all__ = ["run_campaign", "SURVIVAL_GOAL"]

#: issue 21's goal: survive 7.5 N s at the pelvis in 95 % of a campaign
SURVIVAL_GOAL = 0.95


def _row_file(out: Path, index: int) -> Path:
    return out / "trials" / f"{index:05d}.json"


def _finished(out: Path, specs) -> dict[int, dict]:
    """The rows already written for these specs; raises when a stored row is another campaign's."""
    done = {}
    for spec in specs:
        path = _row_file(out, spec.index)
        if not path.is_file():
            continue
        row = json.loads(path.read_text())
        drawn = {k: v for k, v in asdict(spec).items() if k not in ("settings", "friction")}
        stored = {k: row.get(k) for k in drawn}
        if stored != drawn:
            raise IcubkinError(f"{path} holds a trial of another campaign (other seed or settings): use another --out")
        done[spec.index] = row
    return done


def _run(specs, scheduler, workers, rows, out: Path) -> None:
    from ..dask import client, progress

    if not specs:
        return
    with client(scheduler, workers) as c:
        futures = c.map(run_trial, specs, pure=False)
        for f in progress(futures, total=len(specs), desc="trials"):
            row = f.result()
            rows[row["index"]] = row
            _row_file(out, row["index"]).write_text(json.dumps(row))


def _sector(direction_deg: float) -> str:
    d = direction_deg % 180.0
    return "sagittal" if d < 45.0 or d >= 135.0 else "lateral"


def _rate(rows: list[dict]) -> dict:
    n, k = len(rows), sum(r["survived"] for r in rows)
    if n == 0:
        return {"trials": 0}
    lo, hi = wilson_interval(k, n)
    return {"trials": n, "survived": k, "rate": k / n, "ci95": [lo, hi]}


def _table(rows: list[dict], out: Path) -> None:
    import xarray as xr

    columns = list(rows[0])
    data = {
        c: ("trial", np.array([r[c] if r[c] is not None else np.nan for r in rows])) for c in columns if c != "index"
    }
    ds = xr.Dataset(data, coords={"trial": [r["index"] for r in rows]})
    ds.to_zarr(out / "trials.zarr", mode="w", zarr_format=2)  # v2: its string columns have a spec
    with open(out / "trials.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)


def _plots(rows: list[dict], settings: CampaignSettings, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    ok = np.array([r["survived"] for r in rows])
    theta = np.radians([r["direction_deg"] for r in rows])
    phase = np.array([r["phase"] for r in rows])
    fig = plt.figure(figsize=(5.5, 5.5))
    ax = fig.add_subplot(projection="polar")
    ax.scatter(theta[ok], phase[ok], c="tab:green", label="survived", s=30)
    ax.scatter(theta[~ok], phase[~ok], c="tab:red", marker="x", label="fell", s=40)
    ax.set_ylim(0.0, 1.0)
    ax.set_title(
        f"push direction (0 = walking direction, 90 = left) and gait phase (radius), step {settings.push_step}"
    )
    ax.legend(loc="lower right", fontsize=8)
    fig.savefig(out / "survival_polar.png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    files.append("survival_polar.png")
    lo, hi = settings.impulse_range
    if hi > lo:
        impulse = np.array([r["impulse"] for r in rows])
        edges = np.linspace(lo, hi, min(8, max(2, len(rows) // 8)) + 1)
        mid, rate = [], []
        for a, b in zip(edges[:-1], edges[1:]):
            sel = (impulse >= a) & (impulse <= b)
            if sel.any():
                mid.append(0.5 * (a + b))
                rate.append(ok[sel].mean())
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(mid, rate, "o-")
        ax.set_xlabel("impulse [N s]")
        ax.set_ylabel("survival rate")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
        fig.savefig(out / "survival_impulse.png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        files.append("survival_impulse.png")
    return files


def run_campaign(settings: CampaignSettings, out, scheduler: str | None = None, workers: int | None = None) -> dict:
    """Run (or resume) the campaign into ``out`` (see the module docstring); returns the summary."""
    out = Path(out)
    (out / "trials").mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    specs = draw_trials(settings)
    rows = _finished(out, specs)
    resumed = len(rows)
    _run([s for s in specs if s.index not in rows], scheduler, workers, rows, out)
    table = [rows[i] for i in sorted(rows)]
    _table(table, out)
    files = _plots(table, settings, out)
    overall = _rate(table)
    summary = {
        "settings": asdict(settings),
        "survival": overall,
        "by_direction": {
            k: _rate([r for r in table if _sector(r["direction_deg"]) == k]) for k in ("sagittal", "lateral")
        },
        "fall_times_s": sorted(r["fall_time_s"] for r in table if r["fell"]),
        "errors": [{"trial": r["index"], "error": r["error"]} for r in table if r.get("error")],
        "step_adjustments_per_trial": float(np.mean([r["adjustments"] for r in table])),
        "resumed_trials": resumed,
        "workers": workers,
        "scheduler": scheduler,
        "wall_s": time.perf_counter() - wall,
        "goal": {"survival_rate": SURVIVAL_GOAL, "passed": overall["rate"] >= SURVIVAL_GOAL},
        "files": ["trials.zarr", "trials.csv", *files, "summary.json"],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary
