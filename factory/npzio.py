"""Byte-reproducible `.npz` files.

`np.savez` stamps every member with the current time, so two runs that compute the same
arrays write different bytes. `write_npz` gives every member a fixed date and sorts the
keys: equal arrays give equal files, as deterministic stages promise (DESIGN.md).
"""

from __future__ import annotations

import io
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

_EPOCH = (1980, 1, 1, 0, 0, 0)  # the earliest date a zip member can carry


def write_npz(path: Path, arrays: Mapping[str, np.ndarray], compress: bool = False) -> None:
    """Write `arrays` as an `.npz` (deflated if `compress`) whose bytes depend only on them."""
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(path, "w", compression=method) as archive:
        for key, value in sorted(arrays.items()):
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.ascontiguousarray(value), allow_pickle=False)
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_EPOCH)
            info.compress_type = method
            archive.writestr(info, buffer.getvalue())
