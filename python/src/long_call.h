// Long operations from Python: run without the GIL, report progress to a Python callable, and
// stop on Ctrl-C or when the callable returns False.
//
// The operation runs on a worker thread (with its TBB arena) while the calling thread, without
// the GIL, waits and wakes every 20 ms: it takes the GIL, runs Python's signal handlers
// (PyErr_CheckSignals, so Ctrl-C raises KeyboardInterrupt there) and calls `progress(done,
// total)` with the operation's latest counts. Either way of stopping sets a flag that the
// operation's progress hook returns (false: cancel), and the operation throws deep::Cancelled at
// its next check, returning nothing. So callbacks and signals are handled on the calling thread
// whatever threads the library reports progress from, within a fraction of a second. The
// callable is called only once the operation has reported its total (never with total 0).
//
// After the operation: a Python exception met while waiting (KeyboardInterrupt, or one the
// callback raised) is raised; a callback that returned False raises libdeep.Cancelled (a
// KeyboardInterrupt); else the result is returned (after one last progress(total, total)).
#pragma once

#include "bindings.h"

#include <deep/run_options.h>

#include <functional>

namespace pydeep {

/// The hook an operation calls with (done, total); false asks it to stop.
using ProgressHook = deep::ProgressCallback;

/// The docstring sentence of every operation that takes progress=.
#define PYDEEP_PROGRESS_DOC                                                                        \
    "progress: None or a callable (done, total), called on the calling thread about 50 times a "   \
    "second once the operation has reported its total, and once at the end; returning False "      \
    "stops the operation (libdeep.Cancelled), Ctrl-C too (KeyboardInterrupt), and nothing is "     \
    "returned. Runs without the GIL."

/// Registers libdeep.Cancelled (called from bindErrors).
void bindCancelled(py::module_& m);

/// Runs `work(hook)` as the header says. `progress` is None or a callable (done, total).
void runLongVoid(py::handle progress, const std::function<void(const ProgressHook&)>& work);

template <class R>
R runLong(py::handle progress, const std::function<R(const ProgressHook&)>& work) {
    R result{};
    runLongVoid(progress, [&](const ProgressHook& hook) { result = work(hook); });
    return result;
}

} // namespace pydeep
