"""MuJoCo's C functions for the compiled simulation step (`forward_dynamics`, `tracking`).

From the mujoco package's own shared library, declared to numba as external functions (their
addresses registered with LLVM under their names, so that compiled code calling them stays
cacheable): a call from Python through the bindings costs about as much as the small functions
it calls here, and a step makes a dozen. Pointers pass as integers: the model and data as
`MjModel._address`, `MjData._address` (`addresses`), arrays as `array.ctypes.data`; the arrays
of MjData the compiled code reads are the bindings' views of the same memory. These are the
functions the bindings call, on the same structures: the results are the same to the bit.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import llvmlite.binding as llvm
import mujoco
from numba import types

from shoulder_mj.errors import InputFileError

_FOLDER = Path(mujoco.__file__).parent
_FILES = sorted(_FOLDER.glob("libmujoco.so*")) + sorted(_FOLDER.glob("libmujoco*.dylib")) \
    + sorted(_FOLDER.glob("mujoco.dll"))
if not _FILES:
    raise InputFileError(f"{_FOLDER}: no MuJoCo shared library (libmujoco.so*) in the mujoco "
                         "package")
_LIBRARY = ctypes.CDLL(str(_FILES[0]))
_POINTER, _INT = types.uintp, types.int32


def _function(name: str, *arguments) -> types.ExternalFunction:
    llvm.add_symbol(name, ctypes.cast(getattr(_LIBRARY, name), ctypes.c_void_p).value)
    return types.ExternalFunction(name, types.void(_POINTER, _POINTER, *arguments))


mj_step1 = _function("mj_step1")
mj_step2 = _function("mj_step2")
mj_fwdActuation = _function("mj_fwdActuation")
mj_fwdAcceleration = _function("mj_fwdAcceleration")
mj_fwdConstraint = _function("mj_fwdConstraint")
mj_rnePostConstraint = _function("mj_rnePostConstraint")
mj_fullM = _function("mj_fullM", _POINTER)
"""(m, d, dst)"""
mj_solveM = _function("mj_solveM", _POINTER, _POINTER, _INT)
"""(m, d, x, y, n)"""
mj_applyFT = _function("mj_applyFT", _POINTER, _POINTER, _POINTER, _INT, _POINTER)
"""(m, d, force, torque, point, body, qfrc_target)"""


def addresses(mj_model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, int]:
    """The C pointers of a model and its data, for the functions above."""
    return mj_model._address, data._address
