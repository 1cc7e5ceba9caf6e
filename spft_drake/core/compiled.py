"""numba, with its machine code cached on disk where it can be (the compiled hot-path kernels use this)."""

import numba


def compiled(function, njit=numba.njit):
    """``function`` compiled by numba, its machine code cached on disk where a folder for it can be written.

    Without one (a read-only install and a read-only home), numba refuses to
    cache: the function is then compiled anew in each process.
    """
    try:
        return njit(cache=True)(function)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        return njit(function)
