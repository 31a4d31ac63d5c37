"""Long operations release the GIL: two Python threads flattening at once give the bits of one
run, and other Python code keeps running while an operation works."""

import threading
import time

import numpy as np

import libdeep
from conftest import bits, shared_file


def leaves():
    return libdeep.read(shared_file("openexr-images/LowResLeftView_Leaves.exr"))


def planes(flat):
    return {name: bits(flat.channel(name)).copy() for name in flat.channel_names}


def test_two_threads_flatten_at_once_with_the_bits_of_one_run():
    image = leaves()
    reference = planes(libdeep.flatten(image, filter="gaussian", threads=1))
    results, errors = {}, []
    start = threading.Barrier(2)

    def work(key, threads):
        try:
            start.wait()
            for _ in range(3):
                results.setdefault(key, []).append(
                    planes(libdeep.flatten(image, filter="gaussian", threads=threads)))
        except Exception as e:  # reported below, in the main thread
            errors.append(e)

    workers = [threading.Thread(target=work, args=("a", 0)),
               threading.Thread(target=work, args=("b", 2))]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert not errors
    for key in ("a", "b"):
        assert len(results[key]) == 3
        for run in results[key]:
            assert run.keys() == reference.keys()
            for name in reference:
                np.testing.assert_array_equal(run[name], reference[name], err_msg=name)


def test_python_keeps_running_during_an_operation():
    image = leaves()
    t0 = time.perf_counter()
    libdeep.flatten(image, filter="gaussian", threads=1)
    alone = time.perf_counter() - t0

    done = threading.Event()

    def work():
        for _ in range(3):
            libdeep.flatten(image, filter="gaussian", threads=1)
        done.set()

    worker = threading.Thread(target=work)
    ticks = []
    worker.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    gaps = np.diff(ticks)
    # Holding the GIL would stall this loop for a whole flatten (`alone` seconds) at a time.
    assert len(ticks) > 10
    assert gaps.max() < max(0.5 * alone, 0.05), (gaps.max(), alone)


def test_other_operations_run_in_threads_too():
    image = leaves()
    expected = libdeep.tidy(image, threads=1)
    out = [None, None]

    def work(i):
        out[i] = libdeep.tidy(image, threads=1)

    workers = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    for result in out:
        np.testing.assert_array_equal(result.counts, expected.counts)
        np.testing.assert_array_equal(bits(result.z), bits(expected.z))
        np.testing.assert_array_equal(bits(result["R"]), bits(expected["R"]))
