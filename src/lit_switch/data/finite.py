"""Refuse NaN / inf in a dataset's observations or actions at load time.

A non-finite entry would pass through the normaliser (its mean and std become NaN) and make
every loss NaN a few steps into a fit, far from its cause. The readers call ``require_finite``
on the arrays they return, so the user sees one line naming the file, the field and the fix.
"""

from __future__ import annotations

import numpy as np

from lit_switch.errors import UserError


def require_finite(array: np.ndarray, where: str, field: str, fix: str) -> None:
    """UserError if ``array`` holds a NaN or inf: ``<where>: <field> holds N NaN/inf values ...; <fix>``.

    >>> require_finite(np.array([[0.0, np.nan]]), "k.hdf5", "observations", "re-download it")
    Traceback (most recent call last):
    ...
    lit_switch.errors.UserError: k.hdf5: observations holds 1 NaN/inf value (first in row 0): the file is corrupt; re-download it
    """
    if not np.issubdtype(array.dtype, np.floating):
        return
    bad = ~np.isfinite(array)
    if not bad.any():
        return
    n = int(bad.sum())
    row = int(np.flatnonzero(bad.reshape(len(bad), -1).any(axis=1))[0]) if bad.ndim > 1 else int(np.flatnonzero(bad)[0])
    raise UserError(f"{where}: {field} holds {n} NaN/inf value{'s' if n > 1 else ''} (first in row {row}): "
                    f"the file is corrupt; {fix}")
