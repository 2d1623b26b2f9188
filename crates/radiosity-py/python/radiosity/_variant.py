"""Variants of one scene: materials changed, light groups dimmed."""

from dataclasses import dataclass, field
from typing import Mapping, Sequence

from ._radiosity import Scene, Solution, solve

__all__ = ["Variant"]


@dataclass(frozen=True)
class Variant:
    """One variant of a scene: what changes against the scene it is applied to.

    Args:
        materials: material name -> {"reflectance": (r, g, b), "emission": (r, g, b)}
            (either or both), as `Scene.with_materials` takes them: reflectance 0..1 per
            linear RGB channel, emitted radiance in W/(m² sr).
        dim: light group -> factor (dimensionless, ≥ 0), as `Solution.dimmed` takes
            them: applied to the solution, so it never changes the mesh or the form
            factors.
        name: a label for listings; not used by the engine.

    A variant's result is, by definition, ``v.solve(scene, **settings)``:
    ``solve(v.scene(scene), **settings)``, then ``.dimmed(v.dim)`` where `dim` is not
    empty. `radiosity.distributed.solve_variants` gives exactly that, for many variants
    at once.
    """

    materials: Mapping[str, Mapping[str, Sequence[float]]] = field(default_factory=dict)
    dim: Mapping[str, float] = field(default_factory=dict)
    name: str = ""

    def scene(self, base: Scene) -> Scene:
        """The variant's scene: `base` with its materials changed (`base` itself where
        none are)."""
        return base.with_materials(dict(self.materials)) if self.materials else base

    def finish(self, solution: Solution) -> Solution:
        """The variant's solution from a solve of `scene(base)`: dimmed by `dim` where it
        names any group."""
        return solution.dimmed(dict(self.dim)) if self.dim else solution

    def solve(self, base: Scene, **settings) -> Solution:
        """Solve the variant serially: ``finish(solve(scene(base), **settings))``."""
        return self.finish(solve(self.scene(base), **settings))


def as_variant(v) -> Variant:
    """A Variant from a Variant, or from a dict of material changes."""
    if isinstance(v, Variant):
        return v
    if isinstance(v, Mapping):
        return Variant(materials=dict(v))
    raise TypeError(
        f"variants: expected radiosity.Variant objects (or dicts of material changes), "
        f"got {type(v).__name__}"
    )

