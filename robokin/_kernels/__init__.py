"""Compiled kernels: the hot loops of robokin, written once in plain Python and compiled with numba.

Every module in this package imports numba at its top, so nothing here is imported by
``import robokin``: the public modules import a kernel module on first use of a compiled path
(``import robokin`` stays free of numba; the CLI commands that solve nothing never load it).

The kernels are the only implementation of their algorithm. With ``NUMBA_DISABLE_JIT=1`` they run
as ordinary (slow) Python, which is how the tests check the source against the compiled code. See
``docs/compiled.md`` for why numba was chosen and what the first call costs.
"""
