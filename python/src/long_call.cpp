#include "long_call.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

namespace pydeep {

namespace {

PyObject* cancelledType = nullptr;

struct Shared {
    std::atomic<std::size_t> done{0}, total{0};
    std::atomic<bool> cancel{false};
    std::mutex mutex;
    std::condition_variable finished;
    bool over = false;
    std::exception_ptr error;
};

} // namespace

void bindCancelled(py::module_& m) {
    py::object type = py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc(
        "libdeep.Cancelled",
        "An operation stopped because its progress callback returned False (a "
        "KeyboardInterrupt, so that it stops a script as Ctrl-C does).",
        PyExc_KeyboardInterrupt, nullptr));
    if (!type) throw py::error_already_set();
    m.attr("Cancelled") = type;
    cancelledType = type.inc_ref().ptr();
}

void runLongVoid(py::handle progress, const std::function<void(const ProgressHook&)>& work) {
    const bool report = !progress.is_none();
    if (report && !PyCallable_Check(progress.ptr()))
        throw py::type_error("progress: expected a callable (done, total) or None");
    auto shared = std::make_shared<Shared>();
    const ProgressHook hook = [shared](std::size_t done, std::size_t total) {
        shared->total.store(total, std::memory_order_relaxed);
        std::size_t seen = shared->done.load(std::memory_order_relaxed);
        while (done > seen && !shared->done.compare_exchange_weak(seen, done)) {
        }
        return !shared->cancel.load(std::memory_order_relaxed);
    };

    std::optional<py::error_already_set> pythonError;
    bool callbackCancelled = false;
    {
        py::gil_scoped_release release;
        std::thread worker([&] {
            try {
                work(hook);
            } catch (...) {
                shared->error = std::current_exception();
            }
            std::lock_guard<std::mutex> lock(shared->mutex);
            shared->over = true;
            shared->finished.notify_one();
        });
        std::unique_lock<std::mutex> lock(shared->mutex);
        while (!shared->over) {
            if (shared->finished.wait_for(lock, std::chrono::milliseconds(20),
                                          [&] { return shared->over; }))
                break;
            if (shared->cancel) continue; // stopping: only wait
            lock.unlock();
            {
                py::gil_scoped_acquire acquire;
                if (PyErr_CheckSignals() != 0) {
                    pythonError.emplace();
                } else if (report && shared->total.load() > 0) {
                    try {
                        py::object r = py::reinterpret_borrow<py::object>(progress)(
                            shared->done.load(), shared->total.load());
                        if (r.ptr() == Py_False) callbackCancelled = true;
                    } catch (py::error_already_set& e) {
                        pythonError.emplace(std::move(e));
                    }
                }
                if (pythonError || callbackCancelled) shared->cancel = true;
            }
            lock.lock();
        }
        lock.unlock();
        worker.join();
    }
    if (pythonError) throw std::move(*pythonError);
    if (callbackCancelled) {
        PyErr_SetString(cancelledType, "cancelled by the progress callback");
        throw py::error_already_set();
    }
    if (shared->error) std::rethrow_exception(shared->error);
    const std::size_t total = shared->total.load();
    if (report && total > 0) py::reinterpret_borrow<py::object>(progress)(total, total);
}

} // namespace pydeep
