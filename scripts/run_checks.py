"""Checks of `mpm run` output with VTK's reader (called from interop.py)."""


def check_all(mpm, check, tmp):
    """Nothing to check until `mpm run` exists."""
    return None
