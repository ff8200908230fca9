"""Shared test set-up: numba's on-disk cache keyed by the physics sources (as the Makefile
does), so a run outside ``make`` reuses compiled kernels and never a stale one."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

if "NUMBA_CACHE_DIR" not in os.environ:
    digest = hashlib.sha1(b"".join(p.read_bytes() for p in sorted((ROOT / "physics").glob("*.py"))))
    os.environ["NUMBA_CACHE_DIR"] = str(ROOT / ".cache" / "numba" / digest.hexdigest()[:12])
