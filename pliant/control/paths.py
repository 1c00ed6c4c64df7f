"""Which path a block of the tick runs: the numpy reference or the compiled kernels.

Every block with a compiled form (the IK, :mod:`pliant.control.kernels`; the direction
estimate, the conditioning, eq. 1–4 and the joint PD, :mod:`pliant.control.tick_kernels`; the
supervisor's checks, :mod:`pliant.control.check_kernels`) takes ``compiled`` at construction:
True for the kernels (numba, extra ``pliant[fast]``), False for the numpy reference, None for
what :envvar:`PLIANT_KERNELS` says (numpy when unset). The reference is the readable code and
the test oracle; both give the same results to rounding. numba is imported only when a
compiled block is built.
"""

from __future__ import annotations

from types import ModuleType

from pliant.control import checks
from pliant.control.ik import KERNELS_ENV, compiled_by_default
from pliant.errors import ParameterError


def chosen(compiled: bool | None) -> bool:
    """``compiled``, or when None what :data:`~pliant.control.ik.KERNELS_ENV` selects.

    Raises:
        ParameterError: ``compiled`` is not a bool or None, or the variable is not
            ``numba``, ``numpy`` or empty.
    """
    if compiled is None:
        return compiled_by_default()
    return checks.flag("compiled", compiled)


def tick_kernels() -> ModuleType:
    """:mod:`pliant.control.tick_kernels` (importing numba and loading or compiling its cached
    kernels on first use).

    Raises:
        ParameterError: numba is not installed.
    """
    try:
        from pliant.control import tick_kernels
    except ImportError as error:
        raise _missing(error) from error
    return tick_kernels


def check_kernels() -> ModuleType:
    """:mod:`pliant.control.check_kernels`, as :func:`tick_kernels`."""
    try:
        from pliant.control import check_kernels
    except ImportError as error:
        raise _missing(error) from error
    return check_kernels


def _missing(error: ImportError) -> ParameterError:
    return ParameterError(
        f"the compiled path needs numba ({error}): pip install 'pliant[fast]', or "
        f"compiled=False ({KERNELS_ENV}=numpy)"
    )
