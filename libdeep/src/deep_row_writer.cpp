// DeepRowWriter: scanline files of one-line chunks (NO_COMPRESSION, ZIPS) through
// ScanlineChunkWriter (libdeflate, lines encoded in parallel); tiled files and the other
// compressions through OpenEXR's C++ deep writers, fed band by band from each block so the
// pointer tables OpenEXR needs stay small, with OpenEXR's thread pool encoding a band's lines.
#include "exr_plan.h"
#include "image_rows.h"
#include "op_support.h"
#include "scanline_chunk_writer.h"

#include <deep/deep_stream.h>
#include <deep/error.h>

#include <Imath/half.h>
#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfDeepTiledOutputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <cstring>
#include <fstream>

namespace deep {

namespace {

// Overwrites the value of the single-part header's deepImageState attribute (one byte) in place.
// Every attribute is "name\0type\0" + int32 size + value, from byte 8 to an empty name.
void patchState(const std::string& path, DeepState state) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    if (!f) throw Error(path + ": cannot reopen the file to write its deepImageState");
    f.seekg(8);
    auto readString = [&](std::string& s) {
        s.clear();
        for (char ch; f.get(ch) && ch != '\0';) {
            s.push_back(ch);
            if (s.size() > 255) return false;
        }
        return bool(f);
    };
    for (std::string name, type; readString(name) && !name.empty();) {
        std::int32_t size = 0;
        if (!readString(type) || !f.read(reinterpret_cast<char*>(&size), 4) || size < 0) break;
        if (name == "deepImageState" && type == "deepImageState" && size == 1) {
            const std::streamoff at = f.tellg();
            f.seekp(at);
            const char v = char(int(state));
            f.write(&v, 1);
            f.flush();
            if (!f) break;
            return;
        }
        f.seekg(size, std::ios::cur);
    }
    throw Error(path + ": could not find the deepImageState attribute to write the measured state");
}

} // namespace

struct DeepRowWriter::Impl {
    std::string path;
    Box2i dw, display;
    WriteOptions options;
    int threads = 1;
    int nextRow = 0;
    bool opened = false, finished = false, patch = false, decreasing = false;
    detail::ChannelPlan plan;
    bool masks = false;
    std::vector<Channel> channels;
    Imf::ChannelList list;
    std::unique_ptr<Imf::DeepScanLineOutputFile> scanlines;
    std::unique_ptr<Imf::DeepTiledOutputFile> tiles;
    std::unique_ptr<detail::ScanlineChunkWriter> chunks;
    StateReport state;
    std::size_t heldMasks = 0; // samples whose mask or flags are lost (hasMasks() false)
    // Reused from block to block.
    std::vector<float> flagValues;
    std::vector<std::vector<Imath::half>> halfCopies;
    std::vector<std::uint32_t> counts;
    std::vector<detail::LineSource> sources;

    void open(const DeepImage& first, bool whole);
    void write(const DeepImage& block);
    void writeChunks(const DeepImage& block);
};

void DeepRowWriter::Impl::open(const DeepImage& image, bool whole) {
    detail::useExrThreads(options.threads);
    Imf::Header header = image.header();
    header.dataWindow() = dw;
    header.displayWindow() = display;
    header.setType(options.tiled ? Imf::DEEPTILE : Imf::DEEPSCANLINE);
    detail::eraseAttribute(header, "chunkCount");
    Imf::Compression compression = detail::exrCompression(options.compression);
    if (options.keepCompression) {
        const Imf::Compression c = image.header().compression();
        if (c == Imf::NO_COMPRESSION || c == Imf::RLE_COMPRESSION || c == Imf::ZIPS_COMPRESSION)
            compression = c;
    }
    header.compression() = compression;
    if (options.zipLevel >= 0) header.zipCompressionLevel() = std::clamp(options.zipLevel, 1, 9);
    if (options.tiled) {
        header.setTileDescription(Imf::TileDescription(
            unsigned(options.tileWidth), unsigned(options.tileHeight), Imf::ONE_LEVEL));
        if (header.lineOrder() == Imf::DECREASING_Y) header.lineOrder() = Imf::INCREASING_Y;
    } else {
        detail::eraseAttribute(header, "tiles");
        if (header.lineOrder() == Imf::RANDOM_Y) header.lineOrder() = Imf::INCREASING_Y;
        // Lines come in blocks top to bottom; only a whole image can be written bottom up.
        if (header.lineOrder() == Imf::DECREASING_Y && !whole)
            header.lineOrder() = Imf::INCREASING_Y;
    }
    decreasing = !options.tiled && header.lineOrder() == Imf::DECREASING_Y;
    // The state written is the one measured, so the attribute is never a false claim: measured
    // now for a whole image, else patched in by finish().
    patch = !whole;
    if (whole) state = measureState(image, {options.threads, {}});
    const DeepState known = whole ? state.state : DeepState::Messy;
    header.insert("deepImageState", Imf::DeepImageStateAttribute(Imf::DeepImageState(int(known))));

    plan.hasZ = image.hasZ();
    plan.hasZBack = image.hasZ() && (image.hasZBack() || detail::anyVolume(image));
    masks = image.hasMasks() || options.writeMasks;
    if (masks) {
        plan.mask1 = detail::kMaskNew1;
        plan.mask2 = detail::kMaskNew2;
        plan.flags = detail::kFlagsNew;
    }
    Imf::ChannelList& l = header.channels();
    l = Imf::ChannelList();
    const Imf::PixelType zType = Imf::PixelType(int(image.depthType()));
    if (plan.hasZ) l.insert("Z", Imf::Channel(zType));
    if (plan.hasZBack) l.insert("ZBack", Imf::Channel(zType));
    for (const Channel& c : image.channels()) {
        if (c.name == "Z" || c.name == "ZBack" ||
            (masks && (c.name == detail::kMaskNew1 || c.name == detail::kMaskNew2 ||
                       c.name == detail::kFlagsNew)))
            throw Error(path + ": channel " + c.name + " clashes with a reserved channel name");
        l.insert(c.name, Imf::Channel(Imf::PixelType(int(c.type))));
    }
    if (masks) {
        l.insert(detail::kMaskNew1, Imf::Channel(Imf::FLOAT));
        l.insert(detail::kMaskNew2, Imf::Channel(Imf::FLOAT));
        l.insert(detail::kFlagsNew, Imf::Channel(Imf::FLOAT));
    }
    list = l;
    channels = image.channels();
    threads = detail::resolveThreads(options.threads);
    if (options.tiled)
        tiles = std::make_unique<Imf::DeepTiledOutputFile>(path.c_str(), header, threads);
    else if (detail::ScanlineChunkWriter::handles(header))
        chunks = std::make_unique<detail::ScanlineChunkWriter>(path, header);
    else
        scanlines = std::make_unique<Imf::DeepScanLineOutputFile>(path.c_str(), header, threads);
    opened = true;
}

void DeepRowWriter::Impl::write(const DeepImage& image) {
    const Box2i& bw = image.dataWindow();
    if (!masks) {
        // Masks and flags in memory that hasMasks() says are not there: they are lost.
        for (std::size_t k = 0; k < image.sampleCount(); ++k)
            heldMasks += (image.masks()[k] != kMaskEmpty && image.masks()[k] != kMaskFull) ||
                         image.flags()[k] != kFlagsNone;
    }
    if (!plan.hasZBack && plan.hasZ && detail::anyVolume(image))
        throw Error(path + ": rows " + std::to_string(bw.min.y) + " to " +
                    std::to_string(bw.max.y) +
                    " hold volume samples (ZBack > Z), but the first rows had none and the file "
                    "has no ZBack channel");
    if (patch) {
        const StateReport r = measureState(image, {options.threads, {}});
        state.unsortedPixels += r.unsortedPixels;
        state.overlappingPixels += r.overlappingPixels;
    }

    if (chunks) {
        writeChunks(image);
        return;
    }
    // The writer only reads through these pointers; OpenEXR's API is not const-correct.
    DeepImage& src = const_cast<DeepImage&>(image);
    std::vector<detail::SliceTarget> targets = detail::sliceTargets(src, plan);
    // Flags are written as integer-valued floats from a copy, never in place.
    if (masks) {
        char* m = reinterpret_cast<char*>(src.masks());
        targets.push_back({detail::kMaskNew1, Imf::FLOAT, m, 8});
        targets.push_back({detail::kMaskNew2, Imf::FLOAT, m + 4, 8});
        flagValues.resize(image.sampleCount());
        for (std::size_t i = 0; i < flagValues.size(); ++i) flagValues[i] = float(image.flags()[i]);
        targets.push_back(
            {detail::kFlagsNew, Imf::FLOAT, reinterpret_cast<char*>(flagValues.data()), 4});
    }
    // Deep writers do not convert pixel types: HALF channels are written from half copies.
    std::size_t halves = 0;
    for (auto& t : targets) {
        const Imf::Channel* ch = list.findChannel(t.name);
        if (!ch || ch->type != Imf::HALF || t.type != Imf::FLOAT) continue;
        const float* v = reinterpret_cast<const float*>(t.base);
        if (halfCopies.size() <= halves) halfCopies.emplace_back();
        auto& h = halfCopies[halves++];
        h.resize(image.sampleCount());
        for (std::size_t i = 0; i < h.size(); ++i) h[i] = Imath::half(v[i]);
        t.type = Imf::HALF;
        t.base = reinterpret_cast<char*>(h.data());
        t.stride = sizeof(Imath::half);
    }
    counts.resize(image.pixelCount());
    for (std::size_t p = 0; p < counts.size(); ++p) counts[p] = image.sampleCount(p);
    detail::BandBuffer band(image, counts.data(), targets.size());
    if (tiles) {
        const int tileRows = tiles->tileYSize();
        for (int y0 = bw.min.y; y0 <= bw.max.y; y0 += tileRows) {
            const int ty = (y0 - dw.min.y) / tileRows;
            const int y1 = std::min(dw.max.y, y0 + tileRows - 1);
            tiles->setFrameBuffer(band.make(y0, y1, targets));
            tiles->writeTiles(0, tiles->numXTiles(0) - 1, ty, ty, 0, 0);
        }
    } else {
        const int rows = image.height();
        for (int done = 0; done < rows;) {
            const int n = std::min(detail::kBandRows, rows - done);
            const int y0 = decreasing ? bw.max.y - done - n + 1 : bw.min.y + done;
            scanlines->setFrameBuffer(band.make(y0, y0 + n - 1, targets));
            scanlines->writePixels(n);
            done += n;
        }
    }
}

// Each file channel (the list's name order) read from the block's arrays, converted as stored.
void DeepRowWriter::Impl::writeChunks(const DeepImage& image) {
    using detail::LineSource;
    sources.clear();
    for (auto it = list.begin(); it != list.end(); ++it) {
        const std::string name = it.name();
        const bool half = it.channel().type == Imf::HALF;
        const LineSource::Kind floatKind = half ? LineSource::FloatToHalf : LineSource::Copy32;
        const char* m = reinterpret_cast<const char*>(image.masks());
        if (name == "Z")
            sources.push_back({floatKind, reinterpret_cast<const char*>(image.zFront()), 4});
        else if (name == "ZBack")
            sources.push_back({floatKind, reinterpret_cast<const char*>(image.zBack()), 4});
        else if (masks && name == detail::kMaskNew1)
            sources.push_back({LineSource::Copy32, m, 8});
        else if (masks && name == detail::kMaskNew2)
            sources.push_back({LineSource::Copy32, m + 4, 8});
        else if (masks && name == detail::kFlagsNew)
            sources.push_back(
                {LineSource::UintToFloat, reinterpret_cast<const char*>(image.flags()), 4});
        else {
            const int c = image.findChannel(name);
            if (image.channels()[std::size_t(c)].type == ChannelType::Uint)
                sources.push_back(
                    {LineSource::Copy32, reinterpret_cast<const char*>(image.uintData(c)), 4});
            else
                sources.push_back(
                    {floatKind, reinterpret_cast<const char*>(image.channelData(c)), 4});
        }
    }
    const Box2i& bw = image.dataWindow();
    auto run = [&] {
        chunks->writeLines(bw.min.y, bw.max.y, image.width(), image.offsets().data(), sources);
    };
    // Inside an arena (a streamed operation's pipeline) its threads encode; otherwise
    // WriteOptions::threads of them.
    if (options.threads > 0 &&
        tbb::this_task_arena::current_thread_index() == tbb::task_arena::not_initialized)
        tbb::task_arena(options.threads).execute(run);
    else
        run();
}

DeepRowWriter::DeepRowWriter(const std::string& path, const Box2i& dataWindow,
                             const Box2i& displayWindow, const WriteOptions& options)
    : impl_(std::make_unique<Impl>()) {
    Impl& im = *impl_;
    im.path = path;
    im.dw = dataWindow;
    im.display = displayWindow;
    im.options = options;
    im.nextRow = dataWindow.min.y;
    if (dataWindow.isEmpty())
        throw Error(path + ": cannot write an image with an empty data window");
    if (options.tiled && (options.tileWidth <= 0 || options.tileHeight <= 0))
        throw Error(path + ": tile size must be positive");
}

DeepRowWriter::~DeepRowWriter() = default;

int DeepRowWriter::rowsWritten() const {
    return impl_->nextRow - impl_->dw.min.y;
}

void DeepRowWriter::writeRows(const DeepImage& block) {
    Impl& im = *impl_;
    detail::failuresAsError(im.path + ": ", " while writing", [&] {
        const Box2i& bw = block.dataWindow();
        if (im.finished) throw Error(im.path + ": rows written after finish()");
        if (bw.isEmpty() || bw.min.x != im.dw.min.x || bw.max.x != im.dw.max.x ||
            bw.min.y != im.nextRow || bw.max.y > im.dw.max.y)
            throw Error(im.path + ": the next block must be rows " + std::to_string(im.nextRow) +
                        " on, across x " + std::to_string(im.dw.min.x) + " to " +
                        std::to_string(im.dw.max.x));
        if (im.options.tiled && bw.max.y != im.dw.max.y &&
            (bw.max.y - im.dw.min.y + 1) % im.options.tileHeight != 0)
            throw Error(im.path + ": a block of a tiled file must end on the tile grid");
        if (!im.opened) {
            im.open(block, bw.min.y == im.dw.min.y && bw.max.y == im.dw.max.y);
        } else {
            if (!detail::sameChannels(block.channels(), im.channels) ||
                block.hasZ() != im.plan.hasZ)
                throw Error(im.path + ": rows " + std::to_string(bw.min.y) +
                            " on have other channels than the first rows");
        }
        im.write(block);
        im.nextRow = bw.max.y + 1;
    });
}

StateReport DeepRowWriter::finish() {
    Impl& im = *impl_;
    return detail::failuresAsError(im.path + ": ", " while writing", [&] {
        if (im.finished) return im.state;
        if (im.nextRow != im.dw.max.y + 1)
            throw Error(im.path + ": only " + std::to_string(im.nextRow - im.dw.min.y) + " of " +
                        std::to_string(im.dw.max.y - im.dw.min.y + 1) + " rows were written");
        im.scanlines.reset(); // closing writes the chunk offsets
        if (im.chunks) im.chunks->close();
        im.chunks.reset();
        im.tiles.reset();
        im.finished = true;
        if (im.patch) {
            im.state.state = strongestState(im.state.unsortedPixels, im.state.overlappingPixels);
            patchState(im.path, im.state.state);
        }
        if (im.heldMasks)
            logWarning(im.path + ": " + std::to_string(im.heldMasks) +
                       " sample(s) hold a subpixel mask or flags, but the image is marked legacy "
                       "(hasMasks() is false): written without them (set hasMasks or "
                       "WriteOptions::writeMasks)");
        return im.state;
    });
}

} // namespace deep
