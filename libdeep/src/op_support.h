// Private helpers shared by the image operations (crop, merge, flag and coverage edits).
#pragma once

#include <deep/deep_image.h>
#include <deep/error.h>
#include <deep/run_options.h>

#include <Imath/half.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <utility>

namespace deep::detail {

/// Runs body(tbb::blocked_range<std::size_t>) over [0, n) in parallel; `threads` 0 = the current
/// arena (all cores unless a caller limited it), else an arena of that many threads. The result of
/// every operation built on it depends on the data only, never on how the range was cut.
template <typename Body>
void parallelFor(std::size_t n, int threads, std::size_t grain, Body&& body) {
    auto run = [&] { tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain), body); };
    if (threads > 0)
        tbb::task_arena(threads).execute(run);
    else
        run();
}

/// An operation's progress: units counted from worker threads, the callback called one call at a
/// time. Once it returns false, step() returns false (the caller stops its loop) and
/// throwIfCancelled() throws Cancelled.
class ProgressReporter {
public:
    ProgressReporter(const ProgressCallback& callback, std::size_t total)
        : callback_(callback), total_(total) {}
    bool step(std::size_t n = 1) {
        if (cancelled_.load(std::memory_order_relaxed)) return false;
        const std::size_t done = done_ += n;
        if (!callback_) return true;
        std::lock_guard<std::mutex> lock(mutex_);
        if (!cancelled_ && !callback_(done, total_)) cancelled_ = true;
        return !cancelled_;
    }
    bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }
    void throwIfCancelled(const std::string& operation) const {
        if (cancelled()) throw Cancelled(operation);
    }

private:
    const ProgressCallback& callback_;
    std::size_t total_;
    std::atomic<std::size_t> done_{0};
    std::atomic<bool> cancelled_{false};
    std::mutex mutex_;
};

/// The smallest box holding both (an empty box adds nothing).
inline Box2i unionOf(const Box2i& a, const Box2i& b) {
    if (a.isEmpty()) return b;
    if (b.isEmpty()) return a;
    Box2i u = a;
    u.extendBy(b);
    return u;
}

/// Runs f() and returns what it returns; any other exception than Error comes back as Error
/// "<prefix><what()>", std::bad_alloc as "<prefix>out of memory<during>", so that every failure on
/// a file is one Error naming it.
template <typename F>
decltype(auto) failuresAsError(const std::string& prefix, const char* during, F&& f) {
    try {
        return f();
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw Error(prefix + "out of memory" + during);
    } catch (const std::exception& e) {
        throw Error(prefix + e.what());
    }
}

/// A pixel over a WorkLimits bound (work_limits.h): throws "<op>pixel (x, y): N samples overlap
/// and <what>", `what` from piecesOverLimit or stepsOverLimit.
[[noreturn]] inline void throwOverWorkLimit(const std::string& op, int x, int y, std::size_t count,
                                            const std::string& what) {
    throw Error(op + "pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                "): " + std::to_string(count) + " samples overlap and " + what);
}
inline std::string piecesOverLimit(std::uint64_t limit, const char* per = "") {
    return "would be cut into more than " + std::to_string(limit) + " pieces" + per +
           ", the per-pixel work limit (WorkLimits::maxPiecesPerPixel)";
}
inline std::string stepsOverLimit(std::uint64_t limit) {
    return "need more than " + std::to_string(limit) +
           " compositing steps, the per-pixel work limit (WorkLimits::maxStepsPerPixel)";
}

/// A computed value as a channel of type `t` holds it: HALF channels hold only half values (what
/// the file will store), so memory and file agree bit for bit.
inline float storedValue(ChannelType t, float v) {
    return t == ChannelType::Half ? float(Imath::half(v)) : v;
}

/// An image with `src`'s channels, display window, header and file facts (Z, ZBack, depth type,
/// masks, state) over `dataWindow`, every pixel empty.
inline DeepImage emptyLike(const DeepImage& src, const Box2i& dataWindow,
                           const std::vector<Channel>& channels) {
    DeepImage out(dataWindow, src.displayWindow(), channels);
    out.header() = src.header();
    out.setHasZ(src.hasZ());
    out.setHasZBack(src.hasZBack());
    out.setDepthType(src.depthType());
    out.setHasMasks(src.hasMasks());
    out.setState(src.state());
    return out;
}

/// The same with `src`'s own channels.
inline DeepImage emptyLike(const DeepImage& src, const Box2i& dataWindow) {
    return emptyLike(src, dataWindow, src.channels());
}

} // namespace deep::detail
