"""Array types for annotations: what an array holds, not only that it is one.

The core computes in float64 or float32 (the firmware's type), so a float
array of either width is ``FloatArray``; NumPy's ``NDArray`` without a
parameter would say nothing about its elements.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

#: float64 or float32 elements: the run's dtype.
FloatArray = NDArray[np.floating[Any]]
#: One flag per sample or row (``saturated``).
BoolArray = NDArray[np.bool_]
#: One value of the run's dtype, or one per run of a batch (a parameter
#: record of the NumPy reference holds either).
Values = FloatArray | np.floating[Any]
#: The parameters of a law or a trajectory as the core reports them: each
#: kind has its own fields (floats, pairs, a 2×3 matrix, sample columns).
Params = dict[str, Any]
#: The names of the two dtypes the core computes in.
DTypeName = Literal["float64", "float32"]

__all__ = ["BoolArray", "DTypeName", "FloatArray", "Params", "Values"]
