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
    # The worker reads a counter the main thread keeps incrementing, just before and just after
    # each flatten: had the flatten held the GIL, the main thread could not have run during it.
    image = leaves()
    counter = [0]
    during = []
    done = threading.Event()

    def work():
        for _ in range(3):
            before = counter[0]
            libdeep.flatten(image, filter="gaussian", threads=1)
            during.append(counter[0] - before)
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    while not done.is_set():
        counter[0] += 1
        time.sleep(0.001)
    worker.join()
    assert len(during) == 3
    assert min(during) >= 10, during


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
