#include "row_pipeline.h"

#include "exr_plan.h"
#include "image_rows.h"

#include <deep/error.h>

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>

namespace deep::detail {

namespace {

constexpr std::size_t kSlots = 3; // reading, working, consuming

// Plans blocks of output rows holding about `target` samples of all inputs each, ending on the
// chunk grid of the input with the tallest chunks (so it decodes no chunk twice).
class BlockPlanner {
public:
    BlockPlanner(const std::vector<DeepRowReader*>& inputs, int y1, int halo)
        : inputs_(inputs), y1_(y1), halo_(halo) {
        for (const DeepRowReader* r : inputs)
            if (r->chunkRows() > step_) {
                step_ = r->chunkRows();
                origin_ = r->dataWindow().min.y;
            }
    }

    RowBlock next(int begin, std::uint64_t target) const {
        // Whole chunk rows are added until the block holds `target` samples.
        int end = begin - 1;
        std::uint64_t samples = 0;
        while (end < y1_) {
            const long long from = (long long)end + 1;
            const long long d = from - origin_; // floor division: rows above the origin too
            const long long row = d >= 0 ? d / step_ : -((-d + step_ - 1) / step_);
            const long long to = std::min<long long>(origin_ + (row + 1) * step_ - 1, y1_);
            const std::uint64_t add = samplesIn(int(from), int(to));
            if (end >= begin && samples + add > target) break;
            samples += add;
            end = int(to);
            if (samples >= target) break;
        }
        RowBlock b;
        b.y0 = begin;
        b.y1 = end;
        b.samples = samplesIn(begin - halo_, end + halo_);
        return b;
    }

private:
    std::uint64_t samplesIn(int a, int b) const {
        std::uint64_t n = 0;
        for (const DeepRowReader* r : inputs_) n += r->sampleCount(a, b);
        return n;
    }
    const std::vector<DeepRowReader*>& inputs_;
    int y1_, halo_;
    int step_ = 1, origin_ = 0;
};

} // namespace

void runRowPipeline(const std::vector<DeepRowReader*>& inputs, int y0, int y1, int halo,
                    const StreamOptions& options, const char* operation,
                    const std::string& workLabel, const std::function<void(RowSlot&)>& work,
                    const std::function<void(RowSlot&)>& consume, StreamReport* report) {
    // Blocks are planned as they are read: an operation whose result holds more samples than its
    // inputs (a holdout cutting at the holdout's depths, per subpixel group) gets smaller input
    // blocks, so that a block's result, not only its input, stays near the target.
    const BlockPlanner planner(inputs, y1, halo);
    const std::uint64_t target = std::max<std::uint64_t>(options.blockSamples, 1);
    std::atomic<std::uint64_t> samplesIn{0}, samplesOut{0};
    std::size_t blockCount = 0;
    std::uint64_t largest = 0;
    int nextRow = y0;
    std::vector<RowSlot> slots(kSlots);
    for (RowSlot& s : slots) {
        s.blocks.resize(inputs.size());
        s.inputs.resize(inputs.size());
        for (const DeepRowReader* r : inputs) s.empty.push_back(r->shape());
    }
    std::vector<ValueCounts> values(inputs.size());
    const std::size_t totalRows = std::size_t(std::max(0, y1 - y0 + 1));
    std::size_t rowsDone = 0;

    auto run = [&] {
        tbb::parallel_pipeline(
            kSlots,
            tbb::make_filter<void, RowSlot*>(
                tbb::filter_mode::serial_in_order,
                [&](tbb::flow_control& fc) -> RowSlot* {
                    if (nextRow > y1) {
                        fc.stop();
                        return nullptr;
                    }
                    const std::uint64_t in = samplesIn.load(), out = samplesOut.load();
                    // Until a result is known, blocks an eighth of the target: the first three
                    // are read before the first is worked on.
                    const double growth = in == 0 ? 8.0 : out > in ? double(out) / double(in) : 1.0;
                    RowSlot& s = slots[blockCount++ % kSlots];
                    s.rows = planner.next(nextRow, std::max<std::uint64_t>(
                                                       1, std::uint64_t(double(target) / growth)));
                    nextRow = s.rows.y1 + 1;
                    largest = std::max(largest, s.rows.samples);
                    for (std::size_t k = 0; k < inputs.size(); ++k) {
                        const Box2i& w = inputs[k]->dataWindow();
                        const int a = std::max(s.rows.y0 - halo, w.min.y);
                        const int b = std::min(s.rows.y1 + halo, w.max.y);
                        if (a > b) {
                            s.inputs[k] = &s.empty[k];
                            continue;
                        }
                        inputs[k]->readRows(a, b, s.blocks[k]);
                        s.inputs[k] = &s.blocks[k];
                        if (options.countValues) {
                            // Halo rows are counted by the block that outputs them.
                            const int ca = std::max(s.rows.y0, w.min.y);
                            const int cb = std::min(s.rows.y1, w.max.y);
                            if (ca > cb) continue;
                            const DeepImage* counted = &s.blocks[k];
                            if (ca != a || cb != b) {
                                copyRows(s.blocks[k], ca, cb, s.result);
                                counted = &s.result;
                            }
                            values[k] += countValues(*counted, {0, {}});
                        }
                    }
                    return &s;
                }) &
                tbb::make_filter<RowSlot*, RowSlot*>(
                    tbb::filter_mode::serial_in_order,
                    [&](RowSlot* s) {
                        try {
                            s->result.resetForOverwrite(Box2i(), nullptr);
                            work(*s);
                            samplesIn += std::max<std::uint64_t>(s->rows.samples, 1);
                            samplesOut += s->result.sampleCount();
                        } catch (const Cancelled&) {
                            throw;
                        } catch (const Error& e) {
                            throw Error(workLabel + e.what());
                        }
                        return s;
                    }) &
                tbb::make_filter<RowSlot*, void>(
                    tbb::filter_mode::serial_in_order, [&](RowSlot* s) {
                        if (consume) consume(*s);
                        rowsDone += std::size_t(s->rows.y1 - s->rows.y0 + 1);
                        if (options.progress && !options.progress(rowsDone, totalRows))
                            throw Cancelled(operation);
                    }));
    };
    if (options.threads > 0)
        tbb::task_arena(options.threads).execute(run);
    else
        run();

    for (const DeepRowReader* r : inputs)
        if (const std::size_t bad = r->repairedFlags())
            logWarning(partLabel(r->path(), r->partIndex()) + std::to_string(bad) +
                       " sample(s) had a flags value that is not "
                       "an integer in [0, 65535]; set to 0 (legacy volumetric)");
    if (report) {
        report->values = values;
        report->repairedFlags.clear();
        report->samplesRead = 0;
        for (const DeepRowReader* r : inputs) {
            report->repairedFlags.push_back(r->repairedFlags());
            report->samplesRead += r->sampleCount(y0, y1);
        }
        report->blocks = blockCount;
        report->largestBlockSamples = largest;
    }
}

} // namespace deep::detail
