"""Long work releases the GIL and stops on Ctrl-C."""

import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import radiosity as rad


def test_gil_is_released_while_solving(cornell):
    """A Python thread keeps counting while a solve runs: its longest pause is a small
    part of the solve (holding the GIL would pause it for the whole solve)."""
    stamps = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        start = time.perf_counter()
        rad.solve(cornell, elements=1200)
        end = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [s for s in stamps if start <= s <= end]
    duration = end - start
    assert duration > 0.2, "the solve is too short to tell"
    edges = [start, *during, end]
    longest = max(b - a for a, b in zip(edges, edges[1:]))
    assert len(during) > 20
    assert longest < 0.25 * duration, (longest, duration)


CTRL_C = textwrap.dedent(
    """
    import os, signal, threading, time, warnings
    import radiosity as rad
    warnings.simplefilter("ignore")
    # Python leaves SIGINT ignored when it started ignored (a background job of a
    # shell without job control): restore the handler that raises KeyboardInterrupt.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    scene = rad.cornell_box()
    sent = []
    def fire():
        time.sleep(0.5)
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)
    threading.Thread(target=fire, daemon=True).start()
    try:
        rad.solve(scene, elements=3000)
        print("finished")
    except KeyboardInterrupt:
        print("interrupted", time.perf_counter() - sent[0])
        # The work stopped too: the process is idle afterwards.
        c = time.process_time(); time.sleep(0.5); print("cpu", time.process_time() - c)
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT by os.kill is POSIX")
def test_ctrl_c_stops_a_long_solve_within_a_second():
    """SIGINT during a solve of several seconds raises KeyboardInterrupt in under a
    second, and the engine's threads stop working (little CPU time afterwards)."""
    p = subprocess.run([sys.executable, "-c", CTRL_C], capture_output=True, text=True,
                       timeout=300)
    out = p.stdout.split()
    assert out[0] == "interrupted", p.stdout + p.stderr
    assert float(out[1]) < 1.0
    assert out[2] == "cpu" and float(out[3]) < 0.2


def test_threads_argument(cornell):
    """threads=1 gives the same solution as all cores; 0 or too many is a ValueError
    naming the argument."""
    a = rad.solve(cornell, elements=100, threads=1)
    b = rad.solve(cornell, elements=100)
    assert np.array_equal(a.radiosity, b.radiosity)
    assert a.summary()["timing"]["threads"] == 1
    for bad in (0, rad.DEFAULTS["max_threads"] + 1):
        with pytest.raises(ValueError, match="threads"):
            rad.solve(cornell, elements=100, threads=bad)
