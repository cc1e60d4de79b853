"""Row copies between the kernels' arrays, element by element.

numba's array-to-array setitem (``Q[k] = q``) drags its broadcasting error messages, and with
them numba's string library, into the compilation (about half of the cold compile time of the
rollout); the copies are the same values.
"""

from __future__ import annotations

from .compiler import jit as _jit


def _copy_row(src, dst, k):
    for a in range(src.shape[0]):
        dst[k, a] = src[a]


def _copy_block(src, dst, k):
    for a in range(src.shape[0]):
        for b in range(src.shape[1]):
            dst[k, a, b] = src[a, b]


def _zero_rows(dst, k):
    for a in range(dst.shape[1]):
        for b in range(dst.shape[2]):
            dst[k, a, b] = 0.0


def _copy_from(src, k, dst):
    for a in range(dst.shape[0]):
        dst[a] = src[k, a]


copy_row = _jit(_copy_row)
copy_block = _jit(_copy_block)
zero_rows = _jit(_zero_rows)
copy_from = _jit(_copy_from)
