"""Physically based diffuse global illumination by the radiosity method, in physical units.

The engine is the Rust library of this repository; this package hands it numpy arrays
and gets numpy arrays back::

    import radiosity as rad
    scene = rad.cornell_box()                  # or rad.load("room.obj", units="mm")
    sol = rad.solve(scene, elements=1000)      # radiosity per element, W/m²
    img = rad.render(sol, width=256, height=256)   # (256, 256, 3) radiance, W/(m² sr)

Units: lengths in metres, radiosity, irradiance and emitted exitance in W/m², radiance
in W/(m² sr), power in W, reflectance 0..1 per linear RGB channel. Every argument left
out takes the command line's default; ``DEFAULTS`` lists them. Long work releases the
GIL and stops on Ctrl-C. Many variants of one scene share their form factors
(``form_factors``, ``Variant``) and run on a dask cluster with
``radiosity.distributed.solve_variants``. See docs/python.md.
"""

from ._radiosity import (
    FormFactors,
    Progress,
    RadiosityError,
    RadiosityWarning,
    Scene,
    Solution,
    Solver,
    __version__,
    _defaults,
    cornell_box,
    form_factor_key,
    form_factors,
    load,
    load_solution,
    render,
    solve,
    view_factors,
)
from ._image import Image
from ._variant import Variant

#: The default of every optional argument, as the command line has them (read from the
#: engine, so they cannot differ): element count, tolerance, image size, ...
DEFAULTS = _defaults()

__all__ = [
    "DEFAULTS",
    "FormFactors",
    "Image",
    "Progress",
    "RadiosityError",
    "RadiosityWarning",
    "Scene",
    "Solution",
    "Solver",
    "Variant",
    "__version__",
    "cornell_box",
    "form_factor_key",
    "form_factors",
    "load",
    "load_solution",
    "render",
    "solve",
    "view_factors",
]
