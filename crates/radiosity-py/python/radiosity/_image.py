"""Images: numpy arrays of radiance that show themselves in Jupyter."""

from typing import Optional

import numpy as np

from . import _radiosity


class Image(np.ndarray):
    """An (height, width, 3) float32 image of linear radiance in W/(m² sr), row 0 at the
    top: a numpy array (``render`` returns one) that shows itself in Jupyter tone-mapped
    as the command line's PNG (``DEFAULTS["exposure"]`` EV, ``DEFAULTS["tone_map"]``).

    Arithmetic and slicing give Images too, displayed from their own values.
    """

    #: The name of the camera the image was rendered from (None for derived arrays).
    camera: Optional[str]

    def __array_finalize__(self, obj):
        self.camera = getattr(obj, "camera", None)
        # The full-precision radiance holds only for the array `render` made.
        self._exact = None

    def to_png(self, exposure: Optional[float] = None, tone_map: Optional[str] = None) -> bytes:
        """The image as an 8-bit sRGB PNG, as ``radiosity render -o x.png`` writes it:
        radiance × 2^exposure (EV, default 0: a radiance of 1 W/(m² sr) is white),
        through the tone map ``"clamp"`` (default), ``"reinhard"`` or ``"filmic"``."""
        return bytes(_radiosity._png(self, exposure, tone_map, self._exact))

    def _repr_png_(self) -> Optional[bytes]:
        if self.ndim != 3 or self.shape[2] != 3 or self.size == 0:
            return None
        return self.to_png()
