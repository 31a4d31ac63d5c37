"""info() gives what `exrdeepinfo --json` prints, key for key, for every third-party file; stats()
and the other summaries agree with it."""

import json
import subprocess

import pytest

import libdeep
from conftest import SHARED, deep_parts, shared_file, small_image, tool

FILES = sorted({path for path, _ in deep_parts()})


@pytest.mark.skipif(not FILES, reason="no shared test data")
@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_info_equals_exrdeepinfo_json(path):
    out = subprocess.run([tool("exrdeepinfo"), path, "--json"], check=True, capture_output=True,
                         text=True).stdout
    expected = [json.loads(line) for line in out.splitlines()]
    ours = libdeep.info(path)
    # JSON has no tuples and no NaN distinctions here: compare through JSON.
    assert json.loads(json.dumps(ours)) == expected
    assert [list(d) for d in ours] == [list(d) for d in expected]  # same key order


def test_info_by_part_and_its_errors():
    stereo = shared_file("openexr-images/Stereo_Trunks.exr")
    assert [d["part_name"] for d in libdeep.info(stereo)] == ["rgba.left", "rgba.right"]
    assert [d["part"] for d in libdeep.info(stereo, 1)] == [1]
    assert [d["part"] for d in libdeep.info(stereo, "rgba.right")] == [1]
    with pytest.raises(libdeep.Error, match="no part 7"):
        libdeep.info(stereo, 7)
    flat = shared_file("openexr-images/LowResLeftView_composited.exr")
    with pytest.raises(libdeep.Error, match="not a deep image"):
        libdeep.info(flat)


def test_stats_match_info(balls):
    stats = libdeep.stats(balls)
    info = libdeep.info(SHARED / "openexr-images/LowResLeftView_Balls.exr")[0]
    assert stats.samples == info["samples"] == balls.sample_count
    assert stats.pixels_with_samples == info["pixels_with_samples"]
    assert stats.mean_samples_per_non_empty_pixel == info["mean_samples_per_nonempty_pixel"]
    assert stats.mask_coverage == info["mask_coverage"]
    assert stats.measured.state == info["state_measured"]
    assert stats.claimed == info["state_claimed"]
    d = stats.to_dict()
    assert d["measured"] == stats.measured.to_dict()
    assert d["legacy_masks"] == stats.legacy_masks == info["legacy_masks"]
    assert libdeep.stats(balls, threads=1) == stats


def test_measure_state_and_count_values():
    image = small_image()
    report = libdeep.measure_state(image)
    assert report.state in ("messy", "sorted", "non-overlapping", "tidy")
    assert report.to_dict() == dict(unsorted_pixels=report.unsorted_pixels,
                                    overlapping_pixels=report.overlapping_pixels,
                                    state=report.state)
    image.z[1], image.z[2] = 9.0, 1.0  # pixel (12, 20): unsorted now
    image.zback[1], image.zback[2] = 9.0, 1.0
    assert libdeep.measure_state(image).unsorted_pixels == 1
    image.channel("A")[0] = float("nan")
    image.channel("A")[1] = 2.0
    counts = libdeep.count_values(image)
    assert counts.non_finite == 1 and counts.alpha_above_one == 1 and counts.any_repaired
    assert "NaN" in counts.describe()
