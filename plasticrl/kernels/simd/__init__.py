"""SIMD lanes for numba, knowing nothing of tasks or rules.

* :mod:`.types`: the lane vector ``LaneVec(n)`` (LLVM ``<4 x double>`` chunks) and ``LaneMask(n)``, their
  intrinsics (``vload``/``vstore`` of a row of a ``[rows, L]`` array, ``vsplat``, ``vwhere``, ``vany``,
  ``vabs``, ``vfloor``) and operator overloads;
* :mod:`.math`: the fast (Cephes) ``tanh``/``sin``/``cos`` on lane vectors, with their error against libm;
* :mod:`.generic`: the small vocabulary (``ld``/``st`` of a row, ``where``, ``anyof``, ``fabs``, ``cos``,
  ``sincos``, ``tanh``, ...) in which every equation of the package is written once; numba compiles it for
  a float64 (the scalar kernel) and for a ``LaneVec`` (the lane kernel, exact or fast).
"""

from plasticrl.kernels.simd.generic import TANH_SATURATE
from plasticrl.kernels.simd.math import approximation_errors, fast_cos, fast_sin, fast_tanh, libm, vcos, vexp_pos, vsincos, vtanh
from plasticrl.kernels.simd.types import (REGISTER, LaneMask, LaneVec, fetch_add, vabs, vany, vfloor, vload, vpow2, vsplat, vstore, vwhere,
                    vzero, width_of)

__all__ = ["REGISTER", "TANH_SATURATE", "LaneMask", "LaneVec", "approximation_errors", "fast_cos", "fast_sin",
           "fast_tanh", "fetch_add", "libm", "vabs", "vany", "vcos", "vexp_pos", "vfloor", "vload", "vpow2", "vsincos",
           "vsplat", "vstore", "vtanh", "vwhere", "vzero", "width_of"]
