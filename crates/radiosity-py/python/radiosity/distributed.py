"""Many variants of one scene on a `dask.distributed` cluster.

    from dask.distributed import Client, LocalCluster
    import radiosity as rad
    from radiosity.distributed import solve_variants

    scene = rad.cornell_box()
    variants = [rad.Variant(), rad.Variant(dim={"default": 0.5}),
                rad.Variant(materials={"red": {"reflectance": (0.3, 0.1, 0.1)}})]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None) as cluster, \\
            Client(cluster) as client:
        solutions = solve_variants(client, scene, variants, elements=1000, threads=1)

Variants whose meshes are the same share one form factor computation: one task computes
F per distinct `form_factor_key`, and one task per variant solves with it. The results
are those of the serial loop ``[v.solve(scene, **settings) for v in variants]``, bit for
bit. This module imports without dask; `solve_variants` needs ``dask[distributed]``.
"""

import hashlib
import pickle
from typing import Dict, List, Sequence

from . import _radiosity
from ._variant import Variant, as_variant

__all__ = ["solve_variants", "plan"]

#: Prefixes of the task keys `solve_variants` submits (for counting them in a task
#: stream): one form factor task per distinct key, one solve task per variant.
FORM_FACTOR_TASK = "radiosity-form-factors"
SOLVE_TASK = "radiosity-solve"


def _digest(*parts) -> str:
    """A stable hex digest of picklable parts (scenes pickle as their description)."""
    return hashlib.sha256(pickle.dumps(parts, protocol=4)).hexdigest()[:32]


def plan(scene, variants: Sequence, **settings) -> Dict[str, List[int]]:
    """Which variants share form factors: `form_factor_key` -> the indices of the
    variants (in input order) whose meshes have that key. Meshes every variant (quick
    beside the form factors); raises what `Scene.with_materials` and `form_factor_key`
    raise for a bad variant or setting."""
    groups: Dict[str, List[int]] = {}
    for i, v in enumerate(variants):
        s = as_variant(v).scene(scene)
        groups.setdefault(_radiosity.form_factor_key(s, **settings), []).append(i)
    return groups


def _form_factors(scene, settings):
    return _radiosity.form_factors(scene, **settings)


def _solve(scene, ff, variant, settings):
    return variant.finish(_radiosity.solve(scene, precomputed=ff, **settings))


def solve_variants(client, scene, variants: Sequence, *, retries: int = 2, **settings) -> list:
    """Solve many variants of one scene on a dask.distributed cluster.

    Args:
        client: a `distributed.Client`.
        scene: the Scene the variants change.
        variants: `radiosity.Variant`s (or dicts of material changes, as
            `Scene.with_materials` takes them).
        retries: how many times a task that raises is run again (a task lost with a
            worker process is rerun by the scheduler anyway, up to its
            ``distributed.scheduler.allowed-failures``).
        **settings: `radiosity.solve`'s arguments (not `progress` or `precomputed`),
            the same for every variant. Give `threads` (for example 1 with one thread per
            worker): left out, every task uses all cores of its machine.

    Returns:
        list of Solution, in the order of `variants`: those of
        ``[v.solve(scene, **settings) for v in variants]``, bit for bit.

    Variants are meshed here, on the client, to group them by `form_factor_key` (the
    mesh actually built: reflectance and emission grade the default mesh, so a variant
    that changes them may need form factors of its own). Each group gets one task that
    computes `form_factors`, and each variant one task that solves with them; task keys
    are digests of their inputs, so the same work submitted twice is one task. A worker
    that dies takes its tasks and the form factors it held with it; the scheduler runs
    them again elsewhere and the results are the same.

    Raises:
        ImportError: dask.distributed is not installed.
        ValueError, RadiosityError: a variant or setting is not valid (before anything is
            submitted); the hierarchical solver, which has no form factor matrix.
    """
    try:
        import distributed  # noqa: F401  (the client's own package)
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "radiosity.distributed.solve_variants needs dask.distributed: "
            "pip install 'dask[distributed]'"
        ) from e
    for bad in ("progress", "precomputed"):
        if bad in settings:
            raise TypeError(f"solve_variants: {bad} cannot be sent to a cluster's tasks")
    vs: List[Variant] = [as_variant(v) for v in variants]
    scenes = [v.scene(scene) for v in vs]
    keys = [_radiosity.form_factor_key(s, **settings) for s in scenes]
    settings_digest = _digest(sorted(settings.items()))
    ff_futures = {}
    for s, k in zip(scenes, keys):
        if k not in ff_futures:
            ff_futures[k] = client.submit(
                _form_factors,
                s,
                settings,
                key=f"{FORM_FACTOR_TASK}-{k}-{settings_digest[:12]}",
                retries=retries,
            )
    futures = [
        client.submit(
            _solve,
            s,
            ff_futures[k],
            v,
            settings,
            key=f"{SOLVE_TASK}-{_digest(s, v.dim, settings_digest, k)}",
            retries=retries,
        )
        for s, v, k in zip(scenes, vs, keys)
    ]
    return client.gather(futures)
