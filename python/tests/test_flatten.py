"""libdeep.flatten equals exrdeepflatten's output bit for bit (every option the tool has), the
FlatImage views, and the option checks."""

import subprocess

import numpy as np
import pytest

import libdeep
from conftest import bits, shared_file, small_image, tool

OpenImageIO = pytest.importorskip("OpenImageIO")

# (file, exrdeepflatten options, the same as libdeep.flatten keywords)
CASES = [
    ("openexr-images/LowResLeftView_Balls.exr", [], {}),
    ("openexr-images/LowResLeftView_Leaves.exr", ["--filter", "gaussian"], dict(filter="gaussian")),
    ("opendcx/dcx_random.exr", ["--mode", "numeric", "--steps", "3"],
     dict(mode="numeric", steps=3)),
    ("oiio/testsuite_oiiotool-deep_src_deepalpha.exr", ["--filter", "mitchell",
                                                         "--filter-width", "2.5"],
     dict(filter="mitchell", filter_width=2.5)),
    ("exrflatten/sample1.exr", ["--channels", "R,A", "--no-depth"],
     dict(channels=["R", "A"], depth=False)),
    ("opendcx/dcx_matte.exr", ["--legacy"], dict(legacy=True)),
    ("openexr/42.deep.exr", ["--filter", "blackman-harris"], dict(filter="blackman-harris")),
    ("openexr-images/Stereo_Trunks.exr", ["--part", "rgba.right"], dict(part="rgba.right")),
]


def read_flat_exr(path):
    """(channel name -> float32 plane, data window) of a flat EXR, through OpenImageIO."""
    buf = OpenImageIO.ImageBuf(str(path))
    spec = buf.spec()
    pixels = buf.get_pixels(OpenImageIO.FLOAT)
    assert pixels.shape == (spec.height, spec.width, spec.nchannels)
    planes = {name: pixels[:, :, c] for c, name in enumerate(spec.channelnames)}
    window = (spec.x, spec.y, spec.x + spec.width - 1, spec.y + spec.height - 1)
    return planes, window


@pytest.mark.parametrize("relative, flags, kwargs", CASES, ids=[c[0].split("/")[1] for c in CASES])
def test_flatten_equals_exrdeepflatten_bit_for_bit(tmp_path, relative, flags, kwargs):
    source = shared_file(relative)
    out = tmp_path / "flat.exr"
    subprocess.run([tool("exrdeepflatten"), source, "-o", out, "--threads", "1", *flags],
                   check=True)
    planes, window = read_flat_exr(out)

    kwargs = dict(kwargs)
    image = libdeep.read(source, kwargs.pop("part", 0))
    flat = libdeep.flatten(image, threads=2, **kwargs)
    assert tuple(flat.data_window) == window
    assert sorted(flat.channel_names) == sorted(planes)
    for name in flat.channel_names:
        np.testing.assert_array_equal(bits(flat.channel(name)), bits(planes[name]), err_msg=name)


def test_flat_image_views_and_arrays(balls):
    flat = libdeep.flatten(balls)
    assert flat.channel_names == ["A", "B", "G", "R", "Z"]
    assert (flat.height, flat.width) == (balls.height, balls.width)
    assert flat.data_window == balls.data_window and flat.display_window == balls.display_window
    r = flat.channel("R")
    assert r.shape == (flat.height, flat.width) and r.dtype == np.float32
    assert r.__array_interface__["data"][0] == flat._address("R")
    rgba = flat.to_array(["R", "G", "B", "A"])
    assert rgba.shape == (flat.height, flat.width, 4)
    np.testing.assert_array_equal(rgba[:, :, 0], r)
    np.testing.assert_array_equal(np.asarray(flat)[:, :, 3], flat["R"])
    del flat
    assert np.isfinite(r).all()  # the view keeps the flat image
    with pytest.raises(KeyError):
        libdeep.flatten(balls).channel("Y")


def test_flatten_of_the_papers_two_surfaces():
    # Two samples covering the left and right halves, opaque red and half-transparent blue:
    # per subpixel, half the pixel is red, half is 0.5 blue.
    image = libdeep.DeepImage.from_arrays(
        np.array([[2]]), z=[1.0, 2.0],
        channels={"R": np.array([1.0, 0.0], np.float32), "B": np.array([0.0, 0.5], np.float32),
                  "A": np.array([1.0, 0.5], np.float32)},
        masks=np.array([0x0F0F0F0F0F0F0F0F, 0xF0F0F0F0F0F0F0F0], np.uint64),
        flags=np.array([1, 1], np.uint32))
    flat = libdeep.flatten(image)
    assert flat["R"][0, 0] == 0.5 and flat["B"][0, 0] == 0.25 and flat["A"][0, 0] == 0.75
    assert flat["Z"][0, 0] == 1.0
    legacy = libdeep.flatten(image, legacy=True, depth=False)
    assert legacy.channel_names == ["R", "B", "A"]  # the image's order
    assert legacy["R"][0, 0] == 1.0 and legacy["A"][0, 0] == 1.0


def test_flatten_stats_report_repairs():
    image = libdeep.DeepImage.from_arrays(
        np.array([[2]]), z=[1.0, float("nan")],
        channels={"A": np.array([1.5, 0.5], np.float32),
                  "R": np.array([float("inf"), 0.5], np.float32)})
    flat, stats = libdeep.flatten(image, return_stats=True)
    assert isinstance(flat, libdeep.FlatImage)
    assert (stats.samples, stats.non_finite_values, stats.alpha_clamped, stats.bad_depths) == \
        (2, 1, 1, 1)
    assert stats.to_dict() == dict(samples=2, non_finite_values=1, alpha_clamped=1, bad_depths=1)
    assert "non_finite_values=1" in repr(stats)


@pytest.mark.parametrize("kwargs, argument", [
    (dict(mode="exact"), "mode"),
    (dict(filter="lanczos"), "filter"),
    (dict(steps=0), "steps"),
    (dict(filter_width=-1.0), "filter_width"),
    (dict(channels="R"), "channels"),
    (dict(limits=3), "limits"),
])
def test_bad_options_name_the_argument(kwargs, argument):
    with pytest.raises(ValueError, match="^" + argument + ":"):
        libdeep.flatten(small_image(), **kwargs)


def test_work_limits_raise_error():
    image = small_image()
    many = libdeep.DeepImage.from_arrays(
        np.array([[64]]), z=np.zeros(64, np.float32), zback=np.ones(64, np.float32),
        channels={"A": np.full(64, 0.5, np.float32)}, flags=np.ones(64, np.uint32))
    with pytest.raises(libdeep.Error, match=r"pixel \(0, 0\).*maxStepsPerPixel"):
        libdeep.flatten(many, limits=libdeep.WorkLimits(max_steps_per_pixel=100))
    assert libdeep.flatten(image, limits={"max_steps_per_pixel": 0}).width == 3


def test_flatten_difference():
    a = small_image()
    b = a.copy()
    same = libdeep.flatten_difference(a, b)
    assert same.max == 0.0 and same.differing_pixels == 0 and same.pixels == 6
    b.channel("R")[:] += 0.25
    diff = libdeep.flatten_difference(a, b, channels=["R"])
    assert diff.channels == ["R"] and diff.max > 0.1 and diff.differing_pixels == 4
