"""Deep OpenEXR images with 8x8 subpixel masks: the libdeep C++ library in Python.

    import libdeep
    image = libdeep.read("shot.exr")            # a DeepImage
    image.z, image.masks, image.channel("R")    # numpy views of its memory, no copy
    flat = libdeep.flatten(image, filter="gaussian")
    rgba = flat.to_array(["R", "G", "B", "A"])  # (height, width, 4) float32

Every function is a thin layer over the C++ API (libdeep/include/deep); keyword arguments are
the C++ options' field names in snake_case. Failures raise libdeep.Error (a RuntimeError) with
the library's one-line message; a bad argument raises ValueError naming it. Long operations run
without the GIL and take threads= (0 = all cores). See docs/python.md.
"""

from ._libdeep import *  # noqa: F401,F403
from ._libdeep import __version__  # noqa: F401
