"""Each operation from Python, with the keywords that mirror a tool's options, gives the file the
tool writes, sample for sample and bit for bit (both written by libdeep.write, read back): merge
(mattes, tidy), holdout, collapse, transform, the edits, defocus, deepen and recolor."""

import subprocess

import numpy as np
import pytest

import libdeep
from conftest import bits, shared_file, tool

OpenImageIO = pytest.importorskip("OpenImageIO")

BALLS = "openexr-images/LowResLeftView_Balls.exr"
LEAVES = "openexr-images/LowResLeftView_Leaves.exr"
TRUNKS = "openexr-images/LowResLeftView_Trunks.exr"
COMPOSITED = "openexr-images/LowResLeftView_composited.exr"


def run(name, *args):
    subprocess.run([tool(name), *map(str, args), "--threads", "2"], check=True,
                   capture_output=True)


def assert_same_samples(result, path):
    mine = path.with_name("python_" + path.name)
    libdeep.write(mine, result)
    ours, theirs = libdeep.read(mine), libdeep.read(path)
    assert ours.data_window == theirs.data_window
    assert ours.display_window == theirs.display_window
    assert ours.channel_names == theirs.channel_names
    assert [c.type for c in ours.channels] == [c.type for c in theirs.channels]
    np.testing.assert_array_equal(ours.counts, theirs.counts)
    np.testing.assert_array_equal(bits(ours.z), bits(theirs.z))
    np.testing.assert_array_equal(bits(ours.zback), bits(theirs.zback))
    np.testing.assert_array_equal(ours.masks, theirs.masks)
    np.testing.assert_array_equal(ours.flags, theirs.flags)
    for name in ours.channel_names:
        np.testing.assert_array_equal(ours[name].view(np.uint32), theirs[name].view(np.uint32),
                                      err_msg=name)


def read_flat(path):
    """A flat EXR as the tools read it: OpenImageIO's channel order, both windows."""
    buf = OpenImageIO.ImageBuf(str(path))
    spec = buf.spec()
    pixels = buf.get_pixels(OpenImageIO.FLOAT)
    return libdeep.FlatImage.from_array(
        pixels, list(spec.channelnames),
        data_window=(spec.x, spec.y, spec.x + spec.width - 1, spec.y + spec.height - 1),
        display_window=(spec.full_x, spec.full_y, spec.full_x + spec.full_width - 1,
                        spec.full_y + spec.full_height - 1))


@pytest.mark.parametrize("tidy", [False, True])
def test_merge_with_a_matte(tmp_path, tidy):
    balls, leaves, trunks = (shared_file(f) for f in (BALLS, LEAVES, TRUNKS))
    out = tmp_path / "merged.exr"
    run("exrdeepmerge", balls, leaves, "--matte", trunks, "-o", out, *(["--tidy"] if tidy else []))
    ours = libdeep.merge([libdeep.read(balls), libdeep.read(leaves)],
                         mattes=[libdeep.read(trunks)], tidy=tidy)
    assert_same_samples(ours, out)


def test_half_channels_hold_half_values_after_tidy():
    # What tidy stores in HALF channels is rounded to half, so memory and file agree.
    merged = libdeep.merge([libdeep.read(shared_file(f)) for f in (BALLS, LEAVES, TRUNKS)],
                           tidy=True)
    for name in merged.channel_names:
        values = merged[name]
        np.testing.assert_array_equal(bits(values), bits(values.astype(np.float16)), err_msg=name)


def test_holdout(tmp_path):
    out = tmp_path / "held.exr"
    run("exrdeepholdout", shared_file(LEAVES), shared_file(BALLS), "-o", out)
    ours = libdeep.holdout(libdeep.read(shared_file(LEAVES)), libdeep.read(shared_file(BALLS)))
    assert_same_samples(ours, out)


@pytest.mark.parametrize("flags, kwargs", [
    ([], {}),
    (["--preset", "recommended", "--max-samples", "1"], dict(preset="recommended", max_samples=1)),
    (["--z-tolerance", "0.5", "--alpha-tolerance", "off", "--color-tolerance", "0.1"],
     dict(depth_tolerance=0.5, alpha_tolerance=None, color_tolerance=0.1)),
])
def test_collapse(tmp_path, flags, kwargs):
    source = shared_file("opendcx/dcx_random.exr")
    out = tmp_path / "collapsed.exr"
    run("exrdeepcollapse", source, "-o", out, *flags)
    ours, _ = libdeep.collapse(libdeep.read(source), **kwargs)
    assert_same_samples(ours, out)


@pytest.mark.parametrize("flags, kwargs", [
    (["--translate", "3.125,-2"], dict(translate=(3.125, -2))),
    (["--rotate", "30", "--filter", "box", "--box-points", "2"],
     dict(rotate=30, filter="box", box_points=2)),
    (["--scale", "0.5,1.5", "--center", "100,50"], dict(scale=(0.5, 1.5), center=(100, 50))),
    (["--matrix", "1,0.25,0,0,1,0"], dict(matrix=(1, 0.25, 0, 0, 1, 0))),
])
def test_transform(tmp_path, flags, kwargs):
    source = shared_file("oiio/testsuite_oiiotool-deep_src_deepalpha.exr")
    out = tmp_path / "moved.exr"
    run("exrdeeptransform", source, "-o", out, *flags)
    assert_same_samples(libdeep.transform(libdeep.read(source), **kwargs), out)


def test_edit_crop_and_zrange(tmp_path):
    source = shared_file("exrflatten/sample1.exr")
    out = tmp_path / "cropped.exr"
    run("exrdeepedit", source, "-o", out, "--crop", "100,120,300,260", "--zrange", "10,60",
        "--outside")
    ours = libdeep.crop(libdeep.read(source), (100, 120, 300, 260), depth=(10, 60),
                        keep_outside=True)
    assert_same_samples(ours, out)


def test_edit_flags_on_a_selection(tmp_path):
    source = shared_file("exrflatten/sample1.exr")
    image = libdeep.read(source)
    some_id = int(np.bincount(image["id"]).argmax())
    out = tmp_path / "matte.exr"
    run("exrdeepedit", source, "-o", out, "--set-matte", "--set-hard-surface", "--select-id",
        f"id={some_id}", "--zrange", "0,40", "--invert")
    selection = libdeep.SampleSelection(id_channel="id", id_value=some_id, use_depth=True,
                                        near=0, far=40, invert=True)
    libdeep.set_matte(image, selection=selection)
    libdeep.set_hard_surface(image, selection=selection)
    assert_same_samples(image, out)


def test_edit_coverage(tmp_path):
    source = shared_file("opendcx/dcx_random.exr")
    out = tmp_path / "premult.exr"
    run("exrdeepedit", source, "-o", out, "--premult-coverage")
    image = libdeep.read(source)
    libdeep.premultiply_coverage(image)
    assert_same_samples(image, out)


@pytest.mark.parametrize("flags, kwargs", [([], {}),
                                           (["--volume-slice", "0"], dict(volume_slice_px=0))])
def test_defocus(tmp_path, flags, kwargs):
    source = shared_file(BALLS)
    image = libdeep.crop(libdeep.read(source), (300, 250, 427, 377))
    cropped = tmp_path / "crop.exr"
    libdeep.write(cropped, image)
    out = tmp_path / "defocused.exr"
    run("exrdeepdefocus", cropped, "-o", out, "--deep", "--focal-length", "35", "--fstop", "2",
        "--focus-distance", "300", "--blades", "6", "--quality", "4", "--quiet", *flags)
    camera, _ = libdeep.DefocusCamera.from_header(image)
    camera.focal_length_mm, camera.f_stop, camera.focus_distance = 35, 2, 300
    camera.aperture.blades = 6
    assert_same_samples(libdeep.defocus(image, camera, quality=4, **kwargs), out)


def test_deepen(tmp_path):
    source = shared_file(COMPOSITED)
    out = tmp_path / "deep.exr"
    run("exrdeepen", source, "-o", out, "--z", "7.5", "--full-mask")
    ours = libdeep.deepen(read_flat(source), constant_depth=True, depth=7.5, full_mask=True)
    assert_same_samples(ours, out)


@pytest.mark.parametrize("flags, kwargs", [
    ([], {}),
    (["--target-alpha", "--distribute", "colour"], dict(target_alpha=True, distribution="color")),
])
def test_recolor(tmp_path, flags, kwargs):
    deep, flat = shared_file(BALLS), shared_file(COMPOSITED)
    out = tmp_path / "recolored.exr"
    run("exrdeeprecolor", deep, flat, "-o", out, *flags)
    assert_same_samples(libdeep.recolor(libdeep.read(deep), read_flat(flat), **kwargs), out)
