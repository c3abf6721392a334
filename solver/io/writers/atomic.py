"""Atomic files: written under a hidden temporary name in their folder, then moved onto the final
name with ``os.replace``, so a final name never holds a half-written file; and strict JSON."""
import json
import math
import os
from pathlib import Path

import numpy as np


def temporary(final):
    """The hidden temporary name of ``final`` (``.<name>.tmp`` in its folder)."""
    final = Path(final)
    return final.with_name(f".{final.name}.tmp")


def _fsync(path):
    with open(path, "rb") as fh:
        os.fsync(fh.fileno())


def _publish(tmp, final):
    _fsync(tmp)  # the bytes are on disk before the name points at them
    os.replace(tmp, final)


def atomic_write(final, write):
    """Call ``write(tmp_path)`` and move the result onto ``final``; on failure remove the temporary."""
    final = Path(final)
    tmp = temporary(final)
    try:
        write(tmp)
        _publish(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return final


def atomic_steps(final, write):
    """:func:`atomic_write` for a generator ``write(tmp_path)`` of a snapshot pass (solver/io/one_pass.py):
    its requests pass through (``yield from``); returns ``final``. Closing it half-way removes the
    temporary."""
    final = Path(final)
    tmp = temporary(final)
    try:
        yield from write(tmp)
        _publish(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return final


def plain(obj):
    """``obj`` with numpy values as Python ones and non-finite floats as None (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dump_json(path, obj):
    """``obj`` as strict indented JSON in ``path`` (numpy values converted, NaN/inf as null)."""
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(plain(obj), fh, indent=2, allow_nan=False)
        fh.write("\n")


def write_json_atomic(path, obj):
    """Write ``obj`` as strict JSON to ``path`` atomically; return the path."""
    return atomic_write(path, lambda tmp: dump_json(tmp, obj))
