# Type stubs of the extension module. Units: metres, W/m² (radiosity, irradiance,
# exitance), W/(m² sr) (radiance), W (power), reflectance 0..1 per linear RGB channel.
# Every optional argument defaults to None, meaning the command line's default
# (radiosity.DEFAULTS); the docstrings (help()) state each one.

import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._image import Image

__version__: str

_ArrayLike = npt.ArrayLike
_Vec3 = Union[Sequence[float], npt.NDArray[np.floating]]

class RadiosityError(ValueError):
    """Bad input: the command line's message, with the file and line where there is one."""

class RadiosityWarning(UserWarning):
    """Something in the input the engine worked around."""

class Scene:
    """A validated scene, in metres."""

    @staticmethod
    def from_arrays(
        vertices: _ArrayLike,
        faces: _ArrayLike,
        reflectance: _ArrayLike,
        emission: Optional[_ArrayLike] = None,
        two_sided: bool = False,
        names: Optional[Sequence[str]] = None,
    ) -> Scene:
        """vertices (n, 3) m; faces (m, 3|4) int; reflectance (m, 3) or (3,) 0..1;
        emission (m, 3) or (3,) radiance W/(m² sr)."""
    @property
    def faces(self) -> int: ...
    @property
    def objects(self) -> list[str]: ...
    @property
    def emitted_w(self) -> npt.NDArray[np.float64]:
        """(3,) emitted power, W."""
    @property
    def bounds(self) -> npt.NDArray[np.float64]:
        """(2, 3) minimum and maximum corner, m."""
    @property
    def cameras(self) -> list[str]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def options(self) -> dict[str, Any]: ...
    @property
    def materials(self) -> dict[str, dict[str, Tuple[float, float, float]]]:
        """name -> {"reflectance": (r, g, b) 0..1, "emission": (r, g, b) W/(m² sr)}."""
    def with_materials(
        self, changes: Dict[str, Dict[str, Sequence[float]]]
    ) -> Scene:
        """A variant: the named materials' reflectance and/or emission changed."""
    def __reduce__(self) -> Tuple[Any, ...]: ...

class FormFactors:
    """A form factor matrix and the key of the mesh and method it was computed for."""

    @property
    def key(self) -> str:
        """"ELEMENTS-FINGERPRINT", as form_factor_key gives it."""
    @property
    def elements(self) -> int: ...
    @property
    def matrix(self) -> npt.NDArray[np.float32]:
        """(n, n) F_ij, a copy."""
    def __reduce__(self) -> Tuple[Any, ...]: ...

class Solution:
    """The per-element result of a solve."""

    @property
    def radiosity(self) -> npt.NDArray[np.float64]:
        """(n, 3) radiosity, W/m²."""
    @property
    def irradiance(self) -> npt.NDArray[np.float64]:
        """(n, 3) irradiance, W/m²."""
    @property
    def illuminance(self) -> npt.NDArray[np.float64]:
        """(n,) illuminance, lux."""
    @property
    def area(self) -> npt.NDArray[np.float64]:
        """(n,) element area, m²."""
    @property
    def centroid(self) -> npt.NDArray[np.float64]:
        """(n, 3) element centroid, m."""
    @property
    def normal(self) -> npt.NDArray[np.float64]:
        """(n, 3) unit normal."""
    @property
    def object(self) -> npt.NDArray[np.str_]:
        """(n,) object name per element."""
    @property
    def elements(self) -> int: ...
    def __len__(self) -> int: ...
    @property
    def emitted_w(self) -> npt.NDArray[np.float64]:
        """(3,) emitted power, W."""
    @property
    def absorbed_w(self) -> npt.NDArray[np.float64]:
        """(3,) absorbed power, W."""
    @property
    def escaped_w(self) -> Optional[npt.NDArray[np.float64]]:
        """(3,) power that leaves the scene, W (None when loaded from a file)."""
    @property
    def light_groups(self) -> List[str]:
        """The light groups, each solved alone ([[light]]/[[luminaire]] group; "default")."""
    def dimmed(self, factors: Dict[str, float]) -> "Solution":
        """The groups at other levels (dimensionless ≥ 0; unnamed stay at 1), as --dim."""
    def illuminance_at(
        self,
        points: _ArrayLike,
        normals: _ArrayLike,
        visibility_rays: Optional[int] = None,
    ) -> Dict[str, npt.NDArray[np.float64]]:
        """Lux at (n, 3) points (m) facing (n, 3) normals: illuminance_lux, direct_lux,
        indirect_lux, luminaires_lux, surfaces_lux, as photometry --points."""
    @property
    def scene(self) -> Scene: ...
    @property
    def method(self) -> str: ...
    @property
    def solver(self) -> str: ...
    def summary(self) -> dict[str, Any]: ...
    def save(self, path: Union[str, os.PathLike[str]]) -> None: ...
    def __reduce__(self) -> Tuple[Any, ...]: ...

class Progress:
    """One solver step."""

    @property
    def iteration(self) -> int: ...
    @property
    def residual(self) -> float:
        """Fraction of the emitted power."""

class Solver:
    """Step a uniform solver yourself."""

    def __init__(
        self,
        scene: Scene,
        elements: Optional[int] = None,
        form_factors: Optional[str] = None,
        solver: Optional[str] = None,
        tolerance: Optional[float] = None,
        threads: Optional[int] = None,
        *,
        max_element_size: Optional[float] = None,
        hemicube_res: Optional[int] = None,
        hemicubes_per_axis: Optional[int] = None,
        near_field: Optional[float] = None,
        rays_per_pair: Optional[int] = None,
        seed: Optional[int] = None,
        max_iterations: Optional[int] = None,
        memory_budget: Optional[float] = None,
    ) -> None: ...
    def step(self) -> Progress: ...
    def solution(self) -> Solution: ...
    @property
    def iteration(self) -> int: ...
    @property
    def residual(self) -> float: ...
    @property
    def converged(self) -> bool: ...
    @property
    def tolerance(self) -> float: ...
    @property
    def max_iterations(self) -> Optional[int]: ...
    @property
    def elements(self) -> int: ...
    @property
    def solver(self) -> str: ...

def load(
    path: Union[str, os.PathLike[str]],
    units: str = "m",
    allow_outside_paths: bool = False,
) -> Scene:
    """A scene file the command line reads, or "builtin:cornell"."""

def cornell_box() -> Scene: ...
def solve(
    scene: Scene,
    elements: Optional[int] = None,
    form_factors: Optional[str] = None,
    solver: Optional[str] = None,
    tolerance: Optional[float] = None,
    threads: Optional[int] = None,
    progress: Optional[Callable[[int, float], Any]] = None,
    *,
    max_element_size: Optional[float] = None,
    hemicube_res: Optional[int] = None,
    hemicubes_per_axis: Optional[int] = None,
    near_field: Optional[float] = None,
    rays_per_pair: Optional[int] = None,
    seed: Optional[int] = None,
    max_iterations: Optional[int] = None,
    memory_budget: Optional[float] = None,
    hr_threshold: Optional[float] = None,
    precomputed: Optional[FormFactors] = None,
) -> Solution:
    """Mesh, form factors, solve: `radiosity solve`. max_element_size in m,
    memory_budget in GiB, hr_threshold in W/m²; precomputed: form factors of the same
    mesh (form_factors), used instead of computing them."""

def form_factors(
    scene: Scene,
    elements: Optional[int] = None,
    form_factors: Optional[str] = None,
    solver: Optional[str] = None,
    tolerance: Optional[float] = None,
    threads: Optional[int] = None,
    *,
    max_element_size: Optional[float] = None,
    hemicube_res: Optional[int] = None,
    hemicubes_per_axis: Optional[int] = None,
    near_field: Optional[float] = None,
    rays_per_pair: Optional[int] = None,
    seed: Optional[int] = None,
    max_iterations: Optional[int] = None,
    memory_budget: Optional[float] = None,
    hr_threshold: Optional[float] = None,
) -> FormFactors:
    """Mesh and compute F without solving; solve's arguments."""

def form_factor_key(
    scene: Scene,
    elements: Optional[int] = None,
    form_factors: Optional[str] = None,
    solver: Optional[str] = None,
    tolerance: Optional[float] = None,
    threads: Optional[int] = None,
    *,
    max_element_size: Optional[float] = None,
    hemicube_res: Optional[int] = None,
    hemicubes_per_axis: Optional[int] = None,
    near_field: Optional[float] = None,
    rays_per_pair: Optional[int] = None,
    seed: Optional[int] = None,
    max_iterations: Optional[int] = None,
    memory_budget: Optional[float] = None,
    hr_threshold: Optional[float] = None,
) -> str:
    """The key of the mesh and method a solve uses ("ELEMENTS-FINGERPRINT"); meshes only."""

def load_solution(path: Union[str, os.PathLike[str]]) -> Solution: ...
def render(
    solution: Solution,
    width: Optional[int] = None,
    height: Optional[int] = None,
    eye: Optional[_Vec3] = None,
    target: Optional[_Vec3] = None,
    up: Optional[_Vec3] = None,
    fov: Optional[float] = None,
    final_gather: Optional[bool] = None,
    *,
    camera: Optional[str] = None,
    samples: Optional[int] = None,
    renderer: Optional[str] = None,
    shadow_samples: Optional[int] = None,
    indirect_samples: Optional[int] = None,
    gather_resolution: Optional[int] = None,
    edge_samples: Optional[int] = None,
    threads: Optional[int] = None,
) -> Image:
    """(height, width, 3) float32 radiance, W/(m² sr); eye and target in m, fov in
    degrees."""

def view_factors(
    vertices: _ArrayLike,
    faces: _ArrayLike,
    tolerance: Optional[float] = None,
    *,
    occlusion: Optional[str] = None,
    visibility_error: Optional[float] = None,
    max_rays: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    errors: bool = False,
) -> Any:
    """scipy.sparse.csr_array (m, m) of F_ij (dimensionless), or (F, E) with errors=True."""

def _defaults() -> dict[str, Any]: ...
def _scene_from_state(state: bytes) -> Scene: ...
def _form_factors_from_state(elements: int, fingerprint: int, matrix: bytes) -> FormFactors: ...
def _solution_from_state(saved: bytes, report: Optional[Tuple[str, Sequence[float]]] = None) -> Solution: ...
def _png(
    pixels: _ArrayLike,
    exposure: Optional[float] = None,
    tone_map: Optional[str] = None,
    exact: Optional[_ExactImage] = None,
) -> bytes: ...

class _ExactImage: ...
