"""Many variants of one scene: form factors computed once per mesh and shared, on one
machine and on a dask.distributed LocalCluster of two worker processes bound to
127.0.0.1 (one of which is killed mid-run in the last test). Every comparison is exact
(np.array_equal): sharing form factors must not change a single bit."""

import os
import pickle
import signal
import threading
import time

import numpy as np
import pytest

import radiosity as rad
from radiosity.distributed import FORM_FACTOR_TASK, plan, solve_variants

#: Small enough for seconds per form factor matrix in a debug build, large enough for the
#: grading to matter (about 300 elements with the light's extra ones).
SETTINGS = dict(elements=150, threads=1)


def variants():
    """Six variants of the Cornell box: the same mesh for the first three and the
    dimmed one (the light's own reflectance grades nothing; dimming acts on the
    solution), a repainted wall and a coloured light, which may regrade the mesh."""
    red_to_blue = {"red": {"reflectance": (0.1, 0.1, 0.6)}}
    return [
        rad.Variant(name="base"),
        rad.Variant(dim={"default": 0.5}, name="dimmed"),
        rad.Variant(materials={"light": {"reflectance": (0.2, 0.2, 0.2)}}, name="dark lamp"),
        rad.Variant(materials=red_to_blue, name="blue wall"),
        rad.Variant(materials=red_to_blue, dim={"default": 2.0}, name="blue wall, bright"),
        rad.Variant(materials={"light": {"emission": (20.0, 10.0, 4.0)}}, name="warm light"),
    ]


@pytest.fixture(scope="module")
def scene():
    with pytest.warns(rad.RadiosityWarning):
        return rad.cornell_box()


@pytest.fixture(scope="module")
def serial(scene):
    """The reference: the serial loop, one plain solve per variant."""
    return [v.solve(scene, **SETTINGS) for v in variants()]


def same(a, b):
    return np.array_equal(a.radiosity, b.radiosity) and np.array_equal(
        a.irradiance, b.irradiance
    )


def test_shared_form_factors_are_bit_identical(scene, serial):
    """solve(..., precomputed=ff) gives the plain solve exactly, for every variant
    whose key is ff's, and also after ff went through pickle; the variants of the same
    mesh do share a key."""
    ff = rad.form_factors(scene, **SETTINGS)
    assert ff.key == rad.form_factor_key(scene, **SETTINGS)
    assert ff.matrix.shape == (ff.elements, ff.elements)
    again = pickle.loads(pickle.dumps(ff))
    assert again.key == ff.key and np.array_equal(again.matrix, ff.matrix)
    shared = 0
    for v, ref in zip(variants(), serial):
        s = v.scene(scene)
        if rad.form_factor_key(s, **SETTINGS) != ff.key:
            continue
        shared += 1
        for f in (ff, again):
            assert same(v.finish(rad.solve(s, precomputed=f, **SETTINGS)), ref), v.name
    assert shared >= 3


def test_mismatched_form_factors_are_refused(scene):
    """Form factors of another mesh raise RadiosityError naming the keys, and so does
    the hierarchical solver, which has no matrix."""
    ff = rad.form_factors(scene, elements=40, threads=1)
    with pytest.raises(rad.RadiosityError, match="another mesh"):
        rad.solve(scene, precomputed=ff, **SETTINGS)
    with pytest.raises(rad.RadiosityError, match="hierarchical"):
        rad.form_factors(scene, solver="hierarchical", elements=40)


def test_variant_errors(scene):
    """Unknown material names and fields are ValueErrors that say what there is."""
    with pytest.raises(ValueError, match="no material of that name; it has white"):
        scene.with_materials({"blue": {"reflectance": (0.1, 0.1, 0.1)}})
    with pytest.raises(ValueError, match='unknown field "colour"'):
        scene.with_materials({"red": {"colour": (0.1, 0.1, 0.1)}})
    with pytest.raises(ValueError, match="three numbers"):
        scene.with_materials({"red": {"reflectance": (0.1, 0.1)}})
    with pytest.raises(rad.RadiosityError):
        scene.with_materials({"red": {"reflectance": (1.5, 0.1, 0.1)}})
    v = scene.with_materials({"red": {"reflectance": (0.1, 0.2, 0.3)}})
    assert v.materials["red"]["reflectance"] == (0.1, 0.2, 0.3)
    assert v.materials["white"] == scene.materials["white"]


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of two single-threaded worker processes on loopback only, closed
    (with its processes) when the module's tests are done."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster, distributed.Client(cluster) as c:
        yield c


def test_cluster_matches_serial_loop(client, scene, serial):
    """On two workers: one form factor task per distinct key (fewer than variants),
    and every solution equal to the serial loop's."""
    from distributed import get_task_stream

    groups = plan(scene, variants(), **SETTINGS)
    assert 1 <= len(groups) < len(variants())
    with get_task_stream(client) as ts:
        got = solve_variants(client, scene, variants(), **SETTINGS)
    ff_tasks = [t["key"] for t in ts.data if str(t["key"]).startswith(FORM_FACTOR_TASK)]
    assert len(ff_tasks) == len(groups), ff_tasks
    assert len(got) == len(serial)
    for v, a, b in zip(variants(), got, serial):
        assert same(a, b), v.name
        assert a.light_groups == b.light_groups


def test_killed_worker_still_gives_every_result(client, scene, serial):
    """A worker process killed (SIGKILL) while it computes form factors: the scheduler
    reruns its work elsewhere, and the results are complete and still identical."""
    pids = client.run(os.getpid)
    killed = []

    def kill_first_busy():
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not killed:
            for worker, keys in client.processing().items():
                if any(str(k).startswith(FORM_FACTOR_TASK) for k in keys):
                    os.kill(pids[worker], signal.SIGKILL)
                    killed.append(pids[worker])
                    return
            time.sleep(0.005)

    # New settings digests for new task keys: nothing from the previous test is reused.
    settings = dict(SETTINGS, tolerance=rad.DEFAULTS["tolerance"])
    t = threading.Thread(target=kill_first_busy)
    t.start()
    try:
        got = solve_variants(client, scene, variants(), **settings)
    finally:
        t.join()
    assert killed, "no worker was caught computing form factors"
    assert len(got) == len(serial)
    for v, a, b in zip(variants(), got, serial):
        assert same(a, b), v.name
    client.wait_for_workers(2, timeout=30)
    assert killed[0] not in client.run(os.getpid).values()
