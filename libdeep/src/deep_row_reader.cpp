// DeepRowReader: the header through OpenEXR's C++ API (no pixel data read through it, its claims
// checked against the file's size first), every chunk's counts once at open, then the rows asked
// for through OpenEXRCore (exr_core_reader.h), straight into the block's arrays.
#include "exr_core_reader.h"
#include "exr_plan.h"
#include "exr_prescan.h"
#include "image_rows.h"
#include "op_support.h"

#include <deep/deep_stream.h>
#include <deep/error.h>

#include <algorithm>
#include <cstring>

namespace deep {

struct DeepRowReader::Impl {
    std::string path, label;
    int part = 0;
    int threads = 1;
    Box2i dw;
    std::size_t width = 0;
    detail::ChannelPlan plan;
    std::size_t headerChannels = 0;
    std::unique_ptr<detail::CoreDeepPart> core;
    std::unique_ptr<std::uint32_t[], detail::FreeDeleter> counts;
    std::vector<std::uint64_t> rowStart; // samples before each row, height + 1 values
    DeepImage shape;
    ReadLimits limits;
    DeepImage scratch; // whole chunk rows, when a block cuts through a row of tiles
    std::size_t repairedFlags = 0;

    std::size_t rowIndex(int y) const { return std::size_t(std::int64_t(y) - dw.min.y); }

    // Makes `image` the rows [y0, y1] with shape's metadata, values unset.
    void prepare(DeepImage& image, int y0, int y1) const {
        detail::takeShape(shape, image);
        const Box2i rows(Imath::V2i(dw.min.x, y0), Imath::V2i(dw.max.x, y1));
        image.resetForOverwrite(rows, counts.get() + rowIndex(y0) * width);
    }

    // Decodes whole chunk rows [span.y0, span.y1] into `image`.
    void decode(const detail::CoreDeepPart::ChunkSpan& span, DeepImage& image) {
        prepare(image, span.y0, span.y1);
        const std::size_t n = image.sampleCount();
        // What the file does not hold reads as 0 (the decoder writes everything else).
        if (!plan.hasZ) std::fill(image.zFront(), image.zFront() + n, 0.0f);
        if (plan.mask1.empty()) std::fill(image.masks(), image.masks() + n, kMaskEmpty);
        if (plan.flags.empty()) std::fill(image.flags(), image.flags() + n, kFlagsNone);
        if (n)
            core->readSamples(
                span, image.offsets().data(),
                detail::coreTargets(image, plan, core->channels(), headerChannels, label), threads);
        if (!plan.hasZBack) std::copy(image.zFront(), image.zFront() + n, image.zBack());
        if (!plan.flags.empty()) detail::fixUpFlags(image, plan.flagsType, repairedFlags);
    }
};

DeepRowReader::DeepRowReader(const std::string& path, const ReadOptions& options)
    : impl_(std::make_unique<Impl>()) {
    Impl& im = *impl_;
    im.path = path;
    int partIndex = options.part;
    try {
        detail::prescanExrFile(path);
        Imf::MultiPartInputFile file(path.c_str(), 0);
        detail::OpenPart part = detail::selectPart(file, path, options);
        partIndex = part.index;
        im.part = part.index;
        im.label = detail::partLabel(path, part.index);
        const Imf::Header& header = part.header;
        im.dw = header.dataWindow();
        detail::checkWindow(im.dw, options.limits, im.label);
        im.width = std::size_t(std::int64_t(im.dw.max.x) - im.dw.min.x + 1);
        const std::size_t height = std::size_t(std::int64_t(im.dw.max.y) - im.dw.min.y + 1);
        im.plan = detail::planChannels(header.channels(), im.label);
        for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
            ++im.headerChannels;

        // Counts first, checked against the limits before anything else is allocated. Not
        // zeroed: the chunks tile the window, and the threads decoding them touch the pages first.
        im.core = std::make_unique<detail::CoreDeepPart>(path, part.index, im.dw, im.label);
        im.threads = detail::resolveThreads(options.threads);
        const std::size_t pixels = im.width * height;
        im.counts = detail::countBuffer(pixels);
        im.core->readCounts(im.counts.get(), im.threads);
        // The byte limit applies to what is held: a block of rows (readRows), not the file.
        detail::checkCounts(im.counts.get(), pixels, im.plan, options.limits, im.label, false);
        im.limits = options.limits;
        im.rowStart.resize(height + 1);
        im.rowStart[0] = 0;
        for (std::size_t y = 0; y < height; ++y) {
            std::uint64_t sum = 0;
            const std::uint32_t* row = im.counts.get() + y * im.width;
            for (std::size_t x = 0; x < im.width; ++x) sum += row[x];
            im.rowStart[y + 1] = im.rowStart[y] + sum;
        }

        const Box2i none(Imath::V2i(0, 0), Imath::V2i(-1, -1));
        im.shape = DeepImage(none, header.displayWindow(), im.plan.channels);
        im.shape.header() = header;
        im.shape.setHasZ(im.plan.hasZ);
        im.shape.setHasZBack(im.plan.hasZBack);
        im.shape.setDepthType(ChannelType(int(im.plan.zType)));
        im.shape.setHasMasks(!im.plan.mask1.empty() || !im.plan.flags.empty());
        im.shape.setState(detail::stateFromHeader(header));
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw Error(detail::partLabel(path, partIndex) + "out of memory");
    } catch (const std::exception& e) {
        throw Error(detail::partLabel(path, partIndex) + e.what());
    }
}

DeepRowReader::~DeepRowReader() = default;

const std::string& DeepRowReader::path() const {
    return impl_->path;
}
int DeepRowReader::partIndex() const {
    return impl_->part;
}
const Box2i& DeepRowReader::dataWindow() const {
    return impl_->dw;
}
const Box2i& DeepRowReader::displayWindow() const {
    return impl_->shape.displayWindow();
}
const DeepImage& DeepRowReader::shape() const {
    return impl_->shape;
}
const std::uint32_t* DeepRowReader::counts() const {
    return impl_->counts.get();
}
int DeepRowReader::chunkRows() const {
    return impl_->core->chunkRows();
}
std::size_t DeepRowReader::repairedFlags() const {
    return impl_->repairedFlags;
}

std::uint64_t DeepRowReader::sampleCount() const {
    return impl_->rowStart.back();
}

std::uint64_t DeepRowReader::sampleCount(int y0, int y1) const {
    const Impl& im = *impl_;
    y0 = std::max(y0, im.dw.min.y);
    y1 = std::min(y1, im.dw.max.y);
    if (y1 < y0) return 0;
    return im.rowStart[im.rowIndex(y1) + 1] - im.rowStart[im.rowIndex(y0)];
}

void DeepRowReader::readRows(int y0, int y1, DeepImage& block) {
    Impl& im = *impl_;
    if (y0 > y1 || y0 < im.dw.min.y || y1 > im.dw.max.y)
        throw Error(im.label + "rows " + std::to_string(y0) + " to " + std::to_string(y1) +
                    " are not rows of the data window");
    detail::failuresAsError(im.label, " while reading", [&] {
        const detail::CoreDeepPart::ChunkSpan span = im.core->chunksForRows(y0, y1);
        detail::checkBytes(
            sampleCount(span.y0, span.y1), im.width * std::size_t(span.y1 - span.y0 + 1), im.plan,
            im.limits, im.label,
            "rows " + std::to_string(span.y0) + " to " + std::to_string(span.y1) + ":");
        if (span.y0 == y0 && span.y1 == y1) {
            im.decode(span, block);
            return;
        }
        // The block cuts through a row of tiles: decode whole tiles, keep the rows asked for.
        im.decode(span, im.scratch);
        detail::copyRows(im.scratch, y0, y1, block);
    });
}

} // namespace deep
