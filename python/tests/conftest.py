"""Shared fixtures of the Python tests. CTest runs them with PYTHONPATH at the build's package
folder and DEEP_SHARED_DATA, DEEP_SOURCE_DIR, DEEP_BIN_DIR (when the tools are built) set."""

import os
import pathlib

import numpy as np
import pytest

import libdeep

HERE = pathlib.Path(__file__).resolve().parent
SOURCE_DIR = pathlib.Path(os.environ.get("DEEP_SOURCE_DIR", HERE.parents[1]))
SHARED = pathlib.Path(os.environ.get("DEEP_SHARED_DATA", SOURCE_DIR.parent / "shared" / "data"))
BIN_DIR = os.environ.get("DEEP_BIN_DIR")


def shared_file(relative):
    path = SHARED / relative
    if not path.exists():
        pytest.skip(f"shared test data not found: {path}")
    return path


def deep_parts():
    """(file, part index) of every deep part of every third-party file (damaged/ excluded)."""
    if not SHARED.is_dir():
        return []
    parts = []
    for path in sorted(SHARED.glob("*/*.exr")):
        if path.parent.name == "damaged":
            continue
        for p in libdeep.list_parts(path):
            if p.deep:
                parts.append((path, p.index))
    return parts


def tool(name):
    """Path of a tool of the build; skipped when the build has no tools (DEEP_BUILD_TOOLS off)."""
    if BIN_DIR is None:
        pytest.skip("the build has no tools (DEEP_BUILD_TOOLS=OFF)")
    path = pathlib.Path(BIN_DIR) / name
    assert path.exists(), f"{path} is not built"
    return path


def bits(array):
    """The raw bits of a float32 array, for bit-exact comparisons (NaN == NaN with its payload)."""
    return np.ascontiguousarray(array, dtype=np.float32).view(np.uint32)


def small_image(masks=True):
    """A 3x2 image with 0..3 samples a pixel, every column set to distinct values."""
    counts = np.array([[0, 1, 2], [3, 0, 1]], dtype=np.uint32)
    n = int(counts.sum())
    z = np.arange(1, n + 1, dtype=np.float32)
    arrays = dict(
        z=z,
        zback=z + 0.5,
        channels={
            "R": np.linspace(0.1, 0.7, n).astype(np.float32),
            "A": np.full(n, 0.5, np.float32),
            "id": np.arange(100, 100 + n, dtype=np.uint32),
        },
    )
    if masks:
        arrays["masks"] = np.array([0, 1, 0x0F0F0F0F0F0F0F0F, 2**64 - 1, 0xFFFF, 1 << 63, 2],
                                   dtype=np.uint64)
        arrays["flags"] = np.array([0, 1, 2, 3, 0x100, 1, 0], dtype=np.uint32)
    return libdeep.DeepImage.from_arrays(counts, data_window=(10, 20, 12, 21), **arrays)


@pytest.fixture
def balls():
    return libdeep.read(shared_file("openexr-images/LowResLeftView_Balls.exr"))
