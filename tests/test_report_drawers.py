"""The run views drawn by another process (issue 13: the end of `brakelab run --jobs 2` used one
core): a drawer process draws the bytes this process draws, and a report whose run views are
shared between the two is the report made in process, byte for byte, whoever drew which view."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from brakelab.campaign.executors import InProcessExecutor
from brakelab.campaign.runner import run_campaign
from brakelab.io.manifest import read_manifest
from brakelab.report import build, views
from brakelab.report.build import FILE_NAMES, load_runs, write_report
from brakelab.report.drawers import drawing_pool, start_workers

REPO = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-c", "from brakelab.cli.main import app; app()"]

# five runs of two cases, every one drawn (the extremes of each case); one wet stop fails its limit
FIVE = """\
    name: five
    seed: 11
    defaults: {trigger_time_s: 0.1, hold_time_s: 0.5, manoeuvre: ebs}
    criteria:
      stopping_distance_m: {max: 10, source: "FS EBS inspection"}
    cases:
      - name: dry
        surface: dry
        sweep: {mode: zip, parameters: {initial_speed_kmh: [30, 40, 50]}}
      - name: wet
        surface: wet
        sweep: {mode: zip, parameters: {initial_speed_kmh: [40, 60]}}
    """


@pytest.fixture(scope="module")
def five(tmp_path_factory):
    """FIVE simulated in process without a report, and its report made in process: (dir, files)."""
    base = tmp_path_factory.mktemp("five")
    path = base / "five.yaml"
    path.write_text(textwrap.dedent(FIVE))
    out = base / "out"
    run_campaign(path, out, report=False)
    write_report(out)
    return out, _files(out)


def _files(out: Path) -> dict[str, bytes]:
    return {name: (out / "report" / name).read_bytes() for name in FILE_NAMES.values()}


def _runs(out: Path):
    return load_runs(out, read_manifest(out)["runs"], InProcessExecutor())


def _same_view(a: views.DrawnRunView, b: views.DrawnRunView) -> None:
    assert [(c, anchor) for c, anchor, _ in a.figures] == [(c, anchor) for c, anchor, _ in b.figures]
    for (_, anchor, png_a), (_, _, png_b) in zip(a.figures, b.figures):
        assert png_a == png_b, anchor
    assert (a.overlay is None) == (b.overlay is None)
    if a.overlay is not None:
        assert a.overlay.label == b.overlay.label
        for name in ("t_s", "v_mps", "decel_mps2"):
            x, y = getattr(a.overlay, name), getattr(b.overlay, name)
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), name


MODULES = "sorted(m for m in ('numba', 'pandas', 'brakelab.simulation.engine', 'typer') if m in __import__('sys').modules)"


def test_a_drawer_draws_each_run_view_as_this_process_does_without_the_simulator(five):
    out, _ = five
    runs = [d for d in _runs(out) if d.result.log]
    assert len(runs) == 5
    here = [views.drawn_run_view(d) for d in runs]  # this process has numba (the simulator): compiled kernels
    assert all(len(v.figures) == 3 and v.overlay is not None and v.overlay.t_s.size > 2 for v in here)
    with drawing_pool(1) as pool:
        start_workers(pool)
        there = [pool.submit(views.drawn_run_view, d).result() for d in runs]
        # a drawer holds the plotting and the analysis only (its analysis then runs numba's
        # kernels in plain Python, the same numbers bit for bit)
        assert pool.submit(eval, MODULES).result() == []
    for a, b in zip(here, there):
        _same_view(a, b)
    assert len({png for v in here for _, _, png in v.figures}) == 15  # five different runs, three figures each


def test_a_report_with_its_run_views_shared_with_a_drawer_is_the_report_made_in_process(five, tmp_path):
    out, serial = five
    html = serial["report.html"].decode()
    drawn = [d.result.id for d in _runs(out) if f'id="run-{d.result.id}-series"' in html]
    assert len(drawn) == 4  # the extremes of each case: all but the middle dry run
    for rid in drawn:  # each with its three figures
        assert all(f'id="run-{rid}-{part}"' in html for part in ("slip", "energy")), rid
    for blocked_s in (0.0, 4.0):  # the drawer free, then busy at first: this process draws most views itself
        with drawing_pool(1) as pool:
            start_workers(pool)
            if blocked_s:
                pool.submit(time.sleep, blocked_s)
            write_report(out, executor=pool)
        assert _files(out) == serial, blocked_s


def test_run_views_taken_back_or_left_to_the_drawer_come_back_complete_and_in_order(five):
    out, _ = five
    runs = [d for d in _runs(out) if d.result.log]
    here = [views.drawn_run_view(d) for d in runs]
    with drawing_pool(1) as pool:
        start_workers(pool)
        shared = build._RunViews(pool, runs)
        for feeder in shared.feeders:  # the drawer draws them all before they are asked for
            feeder.join()
        assert shared.front == len(runs)
        all_there = shared.results(lambda n: None)
        pool.submit(time.sleep, 3.0)  # busy: the views are drawn here, but the first one
        counts: list[int] = []
        taken = build._RunViews(pool, runs)
        mostly_here = taken.results(counts.append)
    assert counts == sorted(counts) and counts[-1] == len(runs)
    for drawn in (all_there, mostly_here):
        assert len(drawn) == len(runs)
        for a, b in zip(here, drawn):
            _same_view(a, b)


def test_an_error_in_a_drawer_is_raised_and_nothing_hangs(five):
    out, _ = five
    runs = [d for d in _runs(out) if d.result.log]
    with drawing_pool(1) as pool:
        start_workers(pool)
        with pytest.raises(TypeError):
            build._RunViews(pool, ["not a run"] * 3 + runs[:1]).results(lambda n: None)
        assert pool.submit(int, "7").result() == 7  # the drawer is still there


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                found.append(int(entry))
    return found


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_while_the_drawer_draws_exits_130_and_leaves_no_process(five, tmp_path):
    campaign = tmp_path / "five.yaml"
    campaign.write_text(textwrap.dedent(FIVE))
    out = tmp_path / "out"
    # a session of its own, as a terminal's foreground job: Ctrl-C goes to the whole group
    proc = subprocess.Popen([*CLI, "run", str(campaign), "--out", str(out), "--quiet", "--jobs", "2"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    end = time.monotonic() + 120
    drawer = None
    while drawer is None and time.monotonic() < end and proc.poll() is None:
        drawer = next((p for p in _children(proc.pid) if "spawn_main" in _cmdline(p)), None)
        time.sleep(0.02)
    assert drawer is not None, proc.communicate()
    time.sleep(1.0)  # into its imports or its first view
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    end = time.monotonic() + 10
    while _group_alive(proc.pid) and time.monotonic() < end:
        time.sleep(0.05)
    assert not _group_alive(proc.pid), "a drawer or a worker outlived the CLI"
    assert read_manifest(out)["counts"]["done"] == 5  # the runs are kept; there is no report
    assert not (out / "report" / "report.html").exists()


@pytest.mark.skipif(sys.platform != "linux", reason="the campaign's local workers fork on Linux only")
def test_a_forking_pool_draws_its_views_only_once_this_process_is_done_drawing():
    """A forked worker shares this process' open font files (one file offset for both): the two
    drawing at once read each other's glyphs ("invalid outline"). The views wait for results()."""
    import concurrent.futures as cf
    import multiprocessing

    forking = cf.ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork"))
    try:
        assert build._forks(forking)
        later = build._RunViews(forking, [])
        assert later.deferred is forking and not later.futures and not later.feeders
    finally:
        forking.shutdown()
    with drawing_pool(1) as spawned:  # the drawers are spawned: they draw while this one does
        assert not build._forks(spawned)


def test_a_forked_child_forgets_the_glyph_layouts_of_its_parent():
    """The layout memo's and mathtext's glyphs hold the parent's FT2Font objects (shared font
    files): a forked child starts without them, and draws the same pixels."""
    import multiprocessing

    from brakelab import plotting
    from matplotlib.figure import Figure

    def draw() -> bytes:
        fig = Figure(figsize=(2, 1))
        fig.add_subplot().set_title("0.25 deceleration [m/s$^2$]")
        return plotting.render_rgba(fig)[2]

    from matplotlib.mathtext import MathTextParser

    here = draw()
    assert plotting._layout_memo and MathTextParser._parse_cached.cache_info().currsize  # remembered here
    context = multiprocessing.get_context("fork")
    with context.Pool(1) as pool:
        memo_size, there = pool.apply(_child_memo_and_pixels)
    assert memo_size == 0
    assert there == here


def _child_memo_and_pixels():
    from brakelab import plotting
    from matplotlib.figure import Figure

    from matplotlib.mathtext import MathTextParser

    size = len(plotting._layout_memo) + MathTextParser._parse_cached.cache_info().currsize
    fig = Figure(figsize=(2, 1))
    fig.add_subplot().set_title("0.25 deceleration [m/s$^2$]")
    return size, plotting.render_rgba(fig)[2]


def test_a_drawing_pool_has_at_most_max_drawers_processes():
    from brakelab.report.drawers import MAX_DRAWERS

    with drawing_pool(15) as pool:  # --jobs 16
        assert pool._max_workers == MAX_DRAWERS  # (no process started: none is asked for)
    with drawing_pool(1) as pool:
        assert pool._max_workers == 1
