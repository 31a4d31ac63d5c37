"""The worked scripts of samples/python run, and give what the tools or the library give another
way: the held-out comp equals exrdeepmerge --matte + exrdeepflatten's PNG bit for bit, the QC
check finds the planted problems and agrees with measure_state on every real file, the id
coverage equals the alpha left when every other sample is a matte."""

import importlib.util
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import libdeep
from conftest import SOURCE_DIR, deep_parts, shared_file, tool

SAMPLES = SOURCE_DIR / "samples" / "python"
OpenImageIO = pytest.importorskip("OpenImageIO")


def load(name):
    spec = importlib.util.spec_from_file_location(name, SAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(script, *args, check=True):
    return subprocess.run([sys.executable, SAMPLES / script, *map(str, args)], check=check,
                          capture_output=True, text=True, env=dict(os.environ))


def png_pixels(path):
    buf = OpenImageIO.ImageBuf(str(path))
    spec = buf.spec()
    assert spec.format == OpenImageIO.UINT8
    return (spec.full_width, spec.full_height), buf.get_pixels(OpenImageIO.UINT8)


def test_held_out_comp_equals_the_tools_png(tmp_path):
    folder = shared_file("openexr-images/LowResLeftView_Balls.exr").parent
    ours = tmp_path / "comp.png"
    out = run("comp_held_out.py", folder, ours, "--holdout", "Balls").stdout
    assert "Balls held out" in out
    merged, theirs = tmp_path / "merged.exr", tmp_path / "tools.png"
    subprocess.run([tool("exrdeepmerge"), folder / "LowResLeftView_Leaves.exr",
                    folder / "LowResLeftView_Trunks.exr", "--matte",
                    folder / "LowResLeftView_Balls.exr", "-o", merged], check=True)
    subprocess.run([tool("exrdeepflatten"), merged, "-o", theirs, "--filter", "gaussian"],
                   check=True)
    size, pixels = png_pixels(ours)
    assert size == (1024, 576) and pixels.shape == (576, 1024, 4)
    np.testing.assert_array_equal(pixels, png_pixels(theirs)[1])
    exr, tool_exr = tmp_path / "comp.exr", tmp_path / "tools.exr"
    run("comp_held_out.py", folder, exr, "--holdout", "Balls")
    subprocess.run([tool("exrdeepflatten"), merged, "-o", tool_exr, "--filter", "gaussian",
                    "--no-depth"], check=True)
    ours_exr, theirs_exr = libdeep.read_flat(exr), libdeep.read_flat(tool_exr)
    assert ours_exr.channel_names == theirs_exr.channel_names == ["R", "G", "B", "A"]
    np.testing.assert_array_equal(ours_exr.to_array().view(np.uint32),
                                  theirs_exr.to_array().view(np.uint32))
    # The balls cut holes: somewhere the leaves alone are opaque, the comp is transparent.
    leaves = libdeep.flatten(libdeep.read(folder / "LowResLeftView_Leaves.exr"))
    assert (pixels[:, :, 3] == 0).sum() > 1000 and leaves["A"].max() == 1.0


def planted_image():
    """4x2 pixels: (1,0) unsorted, (2,0) two overlapping volumes, (3,0) a NaN colour,
    (0,1) 5 samples (over a budget of 4, sorted and disjoint), the rest clean."""
    pixels = {
        (0, 0): [(1, 1), (2, 3)],
        (1, 0): [(5, 5), (4, 4)],
        (2, 0): [(1, 4), (2, 6)],
        (3, 0): [(7, 7)],
        (0, 1): [(i, i + 0.5) for i in range(5)],
        (1, 1): [(3, 3), (3, 4)],  # a point at a volume's front: neither overlaps
    }
    counts = np.zeros((2, 4), np.uint32)
    z, zb = [], []
    for y in range(2):
        for x in range(4):
            for front, back in pixels.get((x, y), []):
                z.append(front)
                zb.append(back)
            counts[y, x] = len(pixels.get((x, y), []))
    n = len(z)
    red = np.full(n, 0.5, np.float32)
    red[int(counts.ravel()[:3].sum())] = np.nan  # the sample of pixel (3, 0)
    return libdeep.DeepImage.from_arrays(counts, z=np.array(z, np.float32),
                                         zback=np.array(zb, np.float32),
                                         channels={"R": red, "A": np.full(n, 0.5, np.float32)})


def test_qc_check_reports_the_planted_pixels(tmp_path):
    path = tmp_path / "planted.exr"
    libdeep.write(path, planted_image())
    result = run("qc_check.py", path, "--budget", "4", "--json", check=False)
    assert result.returncode == 1
    report = json.loads(result.stdout)
    assert report["unsorted"] == {"pixels": 1, "first": [[1, 0]]}
    assert report["overlapping"] == {"pixels": 1, "first": [[2, 0]]}
    assert report["nan"] == {"pixels": 1, "first": [[3, 0]]}
    assert report["over_budget"] == {"pixels": 1, "first": [[0, 1]]}
    text = run("qc_check.py", path, check=False).stdout
    assert "FAILED" in text and "unsorted: 1 pixel(s), e.g. (1, 0)" in text
    clean = tmp_path / "clean.exr"
    libdeep.write(clean, libdeep.crop(planted_image(), (0, 0, 0, 0)))
    assert run("qc_check.py", clean, "--budget", "4").stdout.split(":")[1].startswith(" ok")


def test_qc_check_agrees_with_measure_state_on_every_real_file():
    qc = load("qc_check")
    parts = deep_parts()
    if not parts:
        pytest.skip("no shared test data")
    for path, part in parts:
        image = libdeep.read(path, part)
        report = qc.check(image)
        state = libdeep.measure_state(image)
        assert (len(report["unsorted"]), len(report["overlapping"])) == \
            (state.unsorted_pixels, state.overlapping_pixels), (path.name, part)
        assert len(report["nan"]) == 0


def test_qc_check_names_a_bad_file(tmp_path):
    (tmp_path / "bad.exr").write_text("no")
    result = run("qc_check.py", tmp_path / "bad.exr", check=False)
    assert result.returncode == 1 and "bad.exr" in result.stderr


def test_analysis_histograms_and_id_coverage():
    path = shared_file("openexr/objectid.deep.exr")
    analysis = load("analysis")
    image = libdeep.read(path)
    per_pixel = analysis.samples_histogram(image)
    assert per_pixel.sum() == image.pixel_count
    assert (per_pixel * np.arange(len(per_pixel))).sum() == image.sample_count
    counts, edges = analysis.depth_histogram(image, bins=8)
    assert counts.sum() == np.isfinite(image.z).sum() and len(edges) == 9

    ids = image.channel("id")
    values, n = np.unique(ids, return_counts=True)
    object_id = int(values[n.argmax()])
    coverage = analysis.id_coverage(image, "id", object_id)
    # The same another way: every other sample a matte (holds out, shows nothing).
    others = image.copy()
    libdeep.set_matte(others, selection=libdeep.SampleSelection(id_channel="id",
                                                                id_value=object_id, invert=True))
    np.testing.assert_allclose(coverage, libdeep.flatten(others)["A"], atol=2e-6)
    assert coverage.max() <= 1.0 and coverage.sum() > 100

    out = run("analysis.py", path).stdout
    assert f"id {object_id} (id): {int(n.max())} samples" in out
    assert "samples a pixel: pixels" in out and "depth: samples" in out
