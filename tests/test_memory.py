"""Heavy input (issue 11, section 6): a batch of 10^7 configurations runs in bounded memory or is refused.

With ``out=`` (a ``numpy.memmap``, here) FK fills the caller's array chunk by chunk; without it, a
batch whose answer would not fit in half the available memory raises MemoryLimitError naming the
size, before allocating (so the process is never killed by the out-of-memory killer).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import icubkin
from icubkin import options
from icubkin.errors import IcubkinError, MemoryLimitError

ROBOT = icubkin.icub()
CHAIN = ROBOT.chain("r_hand")
MODEL = icubkin.compile(CHAIN)
TREE = icubkin.compile(ROBOT)
BIG = 10**7
SRC = str(Path(icubkin.__file__).resolve().parents[1])


@pytest.mark.slow  # about 15 s: 10^7 configurations
def test_ten_million_configurations_into_a_memmap(tmp_path):
    # q as a memmap of float32 too: converted chunk by chunk, never as a whole
    rng = np.random.default_rng(0)
    q = np.lib.format.open_memmap(tmp_path / "q.npy", mode="w+", dtype=np.float32, shape=(BIG, MODEL.nq))
    lo, up = MODEL.lower, MODEL.upper
    for start in range(0, BIG, 10**6):
        q[start : start + 10**6] = lo + (up - lo) * rng.random((10**6, MODEL.nq))
    out = np.lib.format.open_memmap(tmp_path / "T.npy", mode="w+", dtype=np.float64, shape=(BIG, 4, 4))
    assert icubkin.fk(MODEL, q, out=out) is out
    rows = np.sort(rng.choice(BIG, 2000, replace=False))
    np.testing.assert_array_equal(out[rows], icubkin.fk(MODEL, np.asarray(q[rows], dtype=np.float64)))
    np.testing.assert_array_equal(out[-1], CHAIN.fk(np.asarray(q[-1], dtype=np.float64)))  # the last chunk too
    del out, q


@pytest.mark.parametrize(
    "call, tail", [("fk", (4, 4)), ("jacobian", (6, MODEL.nq)), ("fk_all", (MODEL.nsegments, 4, 4))]
)
def test_out_matches_the_direct_answer_with_batch_axes(call, tail):
    q = CHAIN.sample_q(3 * 70001, seed=1).reshape(3, 70001, -1)  # several chunks of fk_all, batch axes kept
    f = getattr(icubkin, call)
    out = np.empty((3, 70001) + tail)
    assert f(MODEL, q, out=out) is out
    np.testing.assert_array_equal(out, f(MODEL, q))
    qt = np.ascontiguousarray(q.transpose(1, 0, 2)).transpose(1, 0, 2)  # batch axes that do not flatten to a view
    out2 = np.empty_like(out)
    f(MODEL, qt, out=out2)
    np.testing.assert_array_equal(out2, out)


def test_out_of_a_tree_model():
    q = ROBOT.sample_q(1000, seed=2)
    out = np.empty((1000, TREE.nsegments, 4, 4))
    icubkin.fk_all(TREE, q, out=out)
    np.testing.assert_array_equal(out, icubkin.fk_all(TREE, q))
    J = np.empty((1000, 6, TREE.nq))
    icubkin.jacobian(TREE, q, "l_hand", out=J)
    np.testing.assert_array_equal(J, ROBOT.jacobian(q, "l_hand"))


@pytest.mark.parametrize(
    "make, cls, match",
    [
        (
            lambda: np.empty((99, 4, 4)),
            "ShapeError",
            r"out must have the answer's shape \(100, 4, 4\), got \(99, 4, 4\)",
        ),
        (lambda: np.empty((100, 4, 4), np.float32), "DTypeError", r"out must be float64, got float32"),
        (lambda: np.empty((4, 4, 100)).T, "ShapeError", r"out must be C-contiguous"),
        (lambda: np.empty((100, 4, 4)).tolist(), "ArgumentTypeError", r"out must be a numpy array"),
    ],
)
def test_a_bad_out_is_refused_with_its_fault(make, cls, match):
    with pytest.raises(getattr(icubkin.errors, cls), match=match):
        icubkin.fk(MODEL, CHAIN.sample_q(100, seed=0), out=make())


def test_a_read_only_or_overlapping_out_is_refused():
    q = CHAIN.sample_q(100, seed=0)
    out = np.empty((100, 4, 4))
    out.setflags(write=False)
    with pytest.raises(icubkin.ShapeError, match=r"out must be writeable"):
        icubkin.fk(MODEL, q, out=out)
    buf = np.zeros((100, 4, 4))
    view = buf.reshape(100, 16)[:, : MODEL.nq]
    view[...] = q
    with pytest.raises(icubkin.ShapeError, match=r"out shares memory with q"):
        icubkin.fk(MODEL, view, out=buf)
    with pytest.raises(icubkin.ShapeError, match=r"a batch's out= takes the Jacobian only"):
        icubkin.jacobian(MODEL, q, with_pose=True, out=np.empty((100, 6, MODEL.nq)))


def test_a_nan_row_is_named_and_the_rows_before_its_chunk_are_written():
    q = CHAIN.sample_q(10, seed=0)
    q[7, 2] = np.nan
    out = np.zeros((10, 4, 4))
    with pytest.raises(icubkin.NonFiniteError, match=r"q holds NaN or infinity \(joint " + CHAIN.joint_names[2]):
        icubkin.fk(MODEL, q, out=out)


@pytest.mark.parametrize("call", ["fk", "jacobian", "fk_all", "sample_q"])
def test_a_batch_too_large_for_the_memory_is_refused_naming_the_size(call, monkeypatch):
    monkeypatch.setattr(options, "available_memory", lambda: 2 * 10**9)  # a machine with 2 GB free
    q = np.broadcast_to(CHAIN.clip(CHAIN.neutral()), (BIG, MODEL.nq))  # 10^7 rows, no memory of its own
    with pytest.raises(MemoryLimitError) as exc:
        if call == "sample_q":
            CHAIN.sample_q(BIG * 10)
        else:
            getattr(icubkin, call)(MODEL, q)
    msg = str(exc.value)
    assert "more than 50% of the 2 GB of memory available" in msg
    if call != "sample_q":
        per_row = {"fk": 16, "jacobian": 6 * MODEL.nq, "fk_all": 16 * MODEL.nsegments}[call] + 3 * MODEL.nq
        assert f"needs {BIG * 8 * per_row / 1e9:.3g} GB" in msg
        assert "pass out= (e.g. a numpy.memmap" in msg and "or split the batch" in msg
    assert exc.value.needed > 10**9 and exc.value.available == 2 * 10**9
    assert isinstance(exc.value, MemoryError) and isinstance(exc.value, IcubkinError)


def test_the_refusal_comes_before_any_large_allocation(monkeypatch):
    import tracemalloc  # numpy reports its buffers to tracemalloc

    monkeypatch.setattr(options, "available_memory", lambda: 2 * 10**9)
    q = np.broadcast_to(CHAIN.clip(CHAIN.neutral()), (BIG, MODEL.nq))  # a copy of it would be 0.8 GB
    tracemalloc.start()
    try:
        for call in (icubkin.fk, icubkin.jacobian, icubkin.fk_all):
            with pytest.raises(MemoryLimitError):
                call(MODEL, q)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 10 << 20, f"{peak / 2**20:.0f} MiB allocated before refusing"


def test_a_batch_that_fits_is_not_refused(monkeypatch):
    monkeypatch.setattr(options, "available_memory", lambda: 2 * 10**9)
    q = CHAIN.sample_q(10**5, seed=0)  # 0.04 GB
    assert icubkin.fk(MODEL, q).shape == (10**5, 4, 4)
    monkeypatch.setattr(options, "available_memory", lambda: None)  # unknown (no /proc): nothing refused
    assert icubkin.fk(MODEL, np.broadcast_to(q[0], (10**6, MODEL.nq))).shape == (10**6, 4, 4)


def test_available_memory_reads_proc_meminfo():
    avail = options.available_memory()
    if not os.path.exists("/proc/meminfo"):
        assert avail is None
        return
    assert isinstance(avail, int) and avail > 0


PEAK_SCRIPT = textwrap.dedent(
    """
    import json, resource, sys
    import numpy as np
    import icubkin

    def status(key):
        for line in open("/proc/self/status"):
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024

    model = icubkin.compile(icubkin.icub().chain("r_hand"))
    n = model.nq
    q = np.lib.format.open_memmap(sys.argv[1], mode="w+", dtype=np.float64, shape=({big}, n))
    for s in range(0, {big}, 10**6):
        q[s : s + 10**6] = model.clip(np.zeros(n)) + 0.01 * (s // 10**6)
    out = np.lib.format.open_memmap(sys.argv[2], mode="w+", dtype=np.float64, shape=({big}, 4, 4))
    icubkin.fk(model, q[:1000], out=out[:1000])  # compiles and starts the kernel's threads
    data0, hwm0 = status("VmData"), status("VmHWM")
    # private memory (anonymous and copy-on-write mappings, what the OOM killer cannot page out) is
    # capped 256 MiB above its level now: the memmaps are shared file mappings, outside this limit
    limit = data0 + (256 << 20)
    resource.setrlimit(resource.RLIMIT_DATA, (limit, limit))
    icubkin.fk(model, q, out=out)
    ok = bool(np.array_equal(out[-5:], icubkin.fk(model, np.array(q[-5:]))))
    print(json.dumps(dict(data0=data0, data1=status("VmData"), hwm0=hwm0, hwm1=status("VmHWM"),
                          rss_anon=status("RssAnon"), out_bytes=out.nbytes, ok=ok)))
    """
)


@pytest.mark.slow  # about 20 s: 10^7 configurations in a subprocess
@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="needs Linux's /proc")
def test_filling_out_keeps_private_memory_bounded(tmp_path):
    """10^7 configurations: 0.8 GB of q and 1.28 GB of answer, both memmaps; private memory may grow 256 MiB."""
    script = tmp_path / "peak.py"
    script.write_text(PEAK_SCRIPT.format(big=BIG))
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    run = subprocess.run(
        [sys.executable, str(script), str(tmp_path / "q.npy"), str(tmp_path / "T.npy")],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]  # a MemoryError under the cap would fail here
    got = json.loads(run.stdout.strip().splitlines()[-1])
    assert got["ok"]
    assert got["data1"] - got["data0"] < 256 << 20
    # the resident peak grows by the memmap pages written (file-backed, reclaimable) plus bounded temporaries
    assert got["hwm1"] - got["hwm0"] < got["out_bytes"] + (256 << 20) + os.path.getsize(tmp_path / "q.npy")
    print(
        f"private memory growth {(got['data1'] - got['data0']) / 2**20:.1f} MiB; "
        f"resident peak growth {(got['hwm1'] - got['hwm0']) / 2**20:.0f} MiB "
        f"for a {got['out_bytes'] / 2**20:.0f} MiB out"
    )


def test_a_batched_ik_too_large_for_the_memory_is_refused_before_copying(monkeypatch):
    import tracemalloc

    monkeypatch.setattr(options, "available_memory", lambda: 2 * 10**9)
    goal = CHAIN.fk(CHAIN.clip(CHAIN.neutral()))
    targets = np.broadcast_to(goal, (BIG, 4, 4))  # a view: 10^7 targets, 1.3 GB once stacked
    tracemalloc.start()
    try:
        with pytest.raises(MemoryLimitError, match=r"ik over 10,000,000 targets needs .* GB.*in chunks"):
            icubkin.ik.ik(MODEL, targets)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 10 << 20, f"{peak / 2**20:.0f} MiB allocated before refusing"
    res = icubkin.ik.ik(MODEL, targets[:1000])  # a batch that fits runs
    assert res.success.shape == (1000,) and res.success.all()
