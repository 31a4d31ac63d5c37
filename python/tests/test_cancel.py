"""progress= callbacks and cancellation: a callback returning False stops flatten, merge,
collapse, defocus (and tidy, holdout, transform) within a fraction of a second with
libdeep.Cancelled (a KeyboardInterrupt) and returns nothing; Ctrl-C (SIGINT) stops them with
KeyboardInterrupt; an exception in the callback stops them and propagates."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import libdeep
from conftest import shared_file

LATENCY = 0.5  # seconds from the request to the exception


@pytest.fixture(scope="module")
def leaves():
    return libdeep.read(shared_file("openexr-images/LowResLeftView_Leaves.exr"))


@pytest.fixture(scope="module")
def layered(leaves):
    """Leaves eight times over, each copy a little deeper and thicker: a slow tidy and collapse."""
    copies = []
    for k in range(8):
        c = leaves.copy()
        c.zback[:] = c.z + 5.0 + k
        c.z[:] += 0.37 * k
        copies.append(c)
    return libdeep.merge(copies)


def slow_calls(leaves, layered):
    """Operations taking 2 s (defocus, tidy, holdout, flatten) to a minute on one core."""
    focus = float(np.median(leaves.z))
    band = libdeep.crop(layered, (0, 0, 255, 143))  # about 0.1 s a row, 20 s in all
    camera = libdeep.DefocusCamera(focal_length_mm=85, f_stop=1.4, focus_distance=focus * 0.5)
    return {
        "flatten": lambda p: libdeep.flatten(layered, mode="numeric", steps=64, filter="gaussian",
                                             threads=1, progress=p),
        "merge": lambda p: libdeep.merge([layered, layered], tidy=True, threads=1, progress=p),
        "collapse": lambda p: libdeep.collapse(band, preset="recommended", max_samples=1,
                                               depth_tolerance=None, threads=1, progress=p),
        "defocus": lambda p: libdeep.defocus(leaves, camera, max_radius_px=30, threads=1,
                                             progress=p),
        "tidy": lambda p: libdeep.tidy(layered, threads=1, progress=p),
        "holdout": lambda p: libdeep.holdout(layered, layered, threads=1, progress=p),
        "transform": lambda p: libdeep.transform(layered, rotate=33, filter="box", box_points=8,
                                                 threads=1, progress=p),
    }


@pytest.mark.parametrize("name", ["flatten", "merge", "collapse", "defocus", "tidy", "holdout",
                                  "transform"])
def test_a_callback_returning_false_cancels_quickly(leaves, layered, name):
    call = slow_calls(leaves, layered)[name]
    seen = []

    def progress(done, total):
        seen.append((time.perf_counter(), done, total))
        return done == 0  # cancel once some work is done

    result = None
    with pytest.raises(libdeep.Cancelled, match="cancelled by the progress callback"):
        result = call(progress)
    stopped = time.perf_counter()
    assert result is None  # nothing partial comes back
    asked, done, total = seen[-1]
    assert all(t == total and t > 0 for _, _, t in seen)
    assert 0 < done < total, (done, total)  # the operation was under way, not over
    assert stopped - asked < LATENCY, f"{name} took {stopped - asked:.3f} s to stop"


def test_cancelled_is_a_keyboard_interrupt():
    assert issubclass(libdeep.Cancelled, KeyboardInterrupt)
    assert not issubclass(libdeep.Cancelled, Exception)  # `except Exception` does not swallow it


def test_progress_reports_and_ends_at_the_total(leaves):
    calls = []
    flat = libdeep.flatten(leaves, filter="gaussian", mode="numeric", steps=64, threads=1,
                           progress=lambda done, total: calls.append((done, total)))
    assert isinstance(flat, libdeep.FlatImage)
    assert calls and calls[-1] == (leaves.height, leaves.height)  # rows, then the final call
    assert all(total == leaves.height for _, total in calls)
    done = [d for d, _ in calls]
    assert done == sorted(done)
    reference = libdeep.flatten(leaves, filter="gaussian", mode="numeric", steps=64, threads=1)
    np.testing.assert_array_equal(flat["R"], reference["R"])  # progress changes nothing


def test_returning_none_or_true_continues(leaves):
    crop = libdeep.crop(leaves, (0, 0, 200, 100))
    a = libdeep.flatten(crop, progress=lambda d, t: None)
    b = libdeep.flatten(crop, progress=lambda d, t: True)
    np.testing.assert_array_equal(a["A"], b["A"])


def test_ctrl_c_stops_an_operation_with_keyboard_interrupt(leaves, layered):
    call = slow_calls(leaves, layered)["flatten"]
    sent = []

    def interrupt():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(0.3, interrupt)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            call(None)
        stopped = time.perf_counter()
    finally:
        timer.cancel()
    assert not isinstance(caught.value, libdeep.Cancelled)
    assert sent and stopped - sent[0] < LATENCY, f"{stopped - sent[0]:.3f} s after SIGINT"


def test_an_exception_in_the_callback_stops_and_propagates(leaves, layered):
    call = slow_calls(leaves, layered)["flatten"]

    def progress(done, total):
        raise ValueError("stop here")

    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="stop here"):
        call(progress)
    assert time.perf_counter() - t0 < 1.0


def test_progress_must_be_callable(leaves):
    with pytest.raises(TypeError, match="progress"):
        libdeep.flatten(leaves, progress=3)


def test_errors_of_the_operation_still_raise_error():
    many = libdeep.DeepImage.from_arrays(
        np.array([[64]]), z=np.zeros(64, np.float32), zback=np.ones(64, np.float32),
        channels={"A": np.full(64, 0.5, np.float32)}, flags=np.ones(64, np.uint32))
    with pytest.raises(libdeep.Error, match="maxStepsPerPixel"):
        libdeep.flatten(many, limits={"max_steps_per_pixel": 100}, progress=lambda d, t: None)
