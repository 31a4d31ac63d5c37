// Deep pixel data through OpenEXRCore's decode pipeline, used for its read and decompress stages
// only (RLE by OpenEXRCore, ZIP/ZIPS by libdeflate in zip_chunk.cpp); the unpacking into libdeep's
// arrays is done here, one contiguous run a line and channel. The count tables are decompressed
// once: the second pass hands the pipeline the counts it already has as an uncompressed table.
#include "exr_core_reader.h"

#include "sample_unpack.h"
#include "zip_chunk.h"

#include <deep/error.h>

#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepTiledInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/openexr.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "exr_core_reader unpacks OpenEXR's little-endian sample data without swapping"
#endif

namespace deep::detail {
namespace {

// OpenEXRCore reports through a callback, on the thread that made the failing call. The first
// message of a failing call is the specific one; later ones only say which stage failed.
thread_local std::string tlsCoreError;

void recordCoreError(exr_const_context_t, exr_result_t, const char* message) {
    if (tlsCoreError.empty()) tlsCoreError = message ? message : "";
}

void* allocBuffer(exr_transcoding_pipeline_buffer_id_t, size_t bytes) {
    return std::malloc(bytes);
}
void freeBuffer(exr_transcoding_pipeline_buffer_id_t, void* p) {
    std::free(p);
}

// One decode pipeline a thread, its buffers reused from chunk to chunk.
struct Pipeline {
    exr_const_context_t ctx = nullptr;
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    bool ready = false;
    Pipeline() = default;
    Pipeline(const Pipeline&) = delete;
    Pipeline& operator=(const Pipeline&) = delete;
    ~Pipeline() {
        if (ready) exr_decoding_destroy(ctx, &dec);
    }
};

// What the second pass's read stage needs to rebuild a chunk's count table.
struct KnownCounts {
    const std::uint64_t* offsets; // of the chunk's first pixel, a row of the data window apart
    std::size_t rowStride;        // data window width
};

// Buffers as the pipeline keeps them: a size of 0 marks a borrowed pointer, never freed.
exr_result_t ensureBuffer(exr_decode_pipeline_t* d, exr_transcoding_pipeline_buffer_id_t id,
                          void** buffer, size_t* size, size_t need) {
    if (*buffer && *size >= need) return EXR_ERR_SUCCESS;
    if (*buffer && *size > 0) d->free_fn(id, *buffer);
    *buffer = d->alloc_fn(id, need ? need : 1);
    *size = *buffer ? need : 0;
    return *buffer ? EXR_ERR_SUCCESS : EXR_ERR_OUT_OF_MEMORY;
}

// Read stage of the second pass: the sample data from the file, and the count table from the
// counts of the first pass, as the cumulative-per-line table a raw (uncompressed) one is.
exr_result_t readWithKnownCounts(exr_decode_pipeline_t* d) {
    const auto* known = static_cast<const KnownCounts*>(d->decoding_user_data);
    if (d->unpacked_buffer == d->packed_buffer && d->unpacked_alloc_size == 0)
        d->unpacked_buffer = nullptr; // borrowed from the previous chunk's packed buffer
    exr_result_t rv = ensureBuffer(d, EXR_TRANSCODE_BUFFER_PACKED, &d->packed_buffer,
                                   &d->packed_alloc_size, d->chunk.packed_size);
    if (rv != EXR_ERR_SUCCESS) return rv;
    rv = exr_read_chunk(d->context, d->part_index, &d->chunk, d->packed_buffer);
    if (rv != EXR_ERR_SUCCESS) return rv;
    const std::size_t w = std::size_t(d->chunk.width), h = std::size_t(d->chunk.height);
    rv = ensureBuffer(d, EXR_TRANSCODE_BUFFER_PACKED_SAMPLES, &d->packed_sample_count_table,
                      &d->packed_sample_count_alloc_size, w * h * sizeof(std::int32_t));
    if (rv != EXR_ERR_SUCCESS) return rv;
    auto* table = static_cast<std::int32_t*>(d->packed_sample_count_table);
    for (std::size_t y = 0; y < h; ++y) {
        const std::uint64_t* row = known->offsets + y * known->rowStride;
        for (std::size_t x = 0; x < w; ++x) {
            const std::uint64_t upTo = row[x + 1] - row[0];
            if (upTo > std::uint64_t(std::numeric_limits<std::int32_t>::max()))
                return EXR_ERR_INVALID_SAMPLE_DATA;
            table[y * w + x] = std::int32_t(upTo);
        }
    }
    d->chunk.sample_count_table_size = w * h * sizeof(std::int32_t);
    return EXR_ERR_SUCCESS;
}

template <typename Body>
void forEachChunk(std::size_t n, int threads, Body&& body) {
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
        });
    });
}

// How one file channel's run (or, for the two halves of a mask, two channels' runs one after the
// other) goes into its array.
struct Unpack {
    enum Kind { Half, HalfStrided, Words, WordsStrided, WordPair, WordPairSwapped } kind;
    char* base;
    std::size_t stride;
    std::size_t bytes; // of a sample in the file, both channels of a pair together
};

// Two 32-bit channels side by side in file order whose targets are the halves of one 64-bit word
// are assembled in one pass (a mask's two words).
std::vector<Unpack> planUnpacks(const std::vector<SampleTarget>& targets,
                                const std::vector<int>& bytes) {
    std::vector<Unpack> plan;
    for (std::size_t c = 0; c < targets.size(); ++c) {
        const SampleTarget& t = targets[c];
        if (bytes[c] == 2) {
            plan.push_back(
                {t.stride == 4 ? Unpack::Half : Unpack::HalfStrided, t.base, t.stride, 2});
            continue;
        }
        if (t.stride == 8 && c + 1 < targets.size() && bytes[c + 1] == 4 &&
            targets[c + 1].stride == 8 &&
            (targets[c + 1].base == t.base + 4 || t.base == targets[c + 1].base + 4) &&
            reinterpret_cast<std::uintptr_t>(std::min(t.base, targets[c + 1].base)) % 8 == 0) {
            const bool swapped = t.base > targets[c + 1].base;
            plan.push_back({swapped ? Unpack::WordPairSwapped : Unpack::WordPair,
                            std::min(t.base, targets[c + 1].base), 8, 8});
            ++c;
            continue;
        }
        plan.push_back({t.stride == 4 ? Unpack::Words : Unpack::WordsStrided, t.base, t.stride, 4});
    }
    return plan;
}

} // namespace

struct CoreDeepPart::Impl {
    std::string path, label;
    exr_context_t ctx = nullptr;
    int part = 0;
    Imath::Box2i dw;
    std::size_t width = 0;
    bool tiled = false;
    exr_compression_t compression = EXR_COMPRESSION_NONE;
    std::uint64_t fileSize = 0;              // 0 when unknown
    std::vector<std::pair<int, int>> coords; // (tile x, tile y), or (0, first line)
    int tileWidth = 0, tileHeight = 0;
    int lines = 1;                       // scanlines a chunk
    std::vector<exr_chunk_info_t> infos; // read by the first pass
    std::vector<int> bytes;              // a sample of each channel, in the file
    std::size_t bytesPerSample = 0;
    std::mutex cxxMutex; // the C++ reader for the count tables OpenEXRCore 3.1 misreads
    std::unique_ptr<Imf::MultiPartInputFile> cxxFile;
    std::unique_ptr<Imf::DeepTiledInputPart> cxxPart;

    ~Impl() {
        if (ctx) exr_finish(&ctx);
    }

    std::string chunkName(std::size_t i) const {
        if (tiled)
            return "tile (" + std::to_string(coords[i].first) + ", " +
                   std::to_string(coords[i].second) + "): ";
        return "scanline " + std::to_string(coords[i].second) + ": ";
    }
    [[noreturn]] void fail(const std::string& where, const std::string& reason) const {
        throw Error(label + where + reason);
    }
    void check(exr_result_t rv, const std::string& where) const {
        if (rv == EXR_ERR_SUCCESS) return;
        std::string reason = tlsCoreError.empty() ? exr_get_error_code_as_string(rv) : tlsCoreError;
        tlsCoreError.clear();
        fail(where, reason);
    }

    void start(Pipeline& p, const exr_chunk_info_t& ci, const std::string& where) const {
        if (!p.ready) {
            check(exr_decoding_initialize(ctx, part, &ci, &p.dec), where);
            p.ctx = ctx;
            p.ready = true;
            p.dec.alloc_fn = &allocBuffer;
            p.dec.free_fn = &freeBuffer;
            // Only the read and decompress stages are used. A version that refuses to pick an
            // unpacker for channels without destinations has picked those two already.
            (void)exr_decoding_choose_default_routines(ctx, part, &p.dec);
            tlsCoreError.clear();
            if (!p.dec.read_fn || (compression != EXR_COMPRESSION_NONE && !p.dec.decompress_fn))
                fail(where, "OpenEXRCore has no decoder for this part");
            if (compression == EXR_COMPRESSION_ZIPS || compression == EXR_COMPRESSION_ZIP)
                p.dec.decompress_fn = &decompressZipChunk;
        } else {
            check(exr_decoding_update(ctx, part, &ci, &p.dec), where);
        }
        p.dec.unpack_and_convert_fn = nullptr;
        p.dec.realloc_nonimage_data_fn = nullptr;
    }

    exr_chunk_info_t readInfo(std::size_t i) const {
        exr_chunk_info_t ci;
        const std::string where = chunkName(i);
        if (tiled)
            check(exr_read_tile_chunk_info(ctx, part, coords[i].first, coords[i].second, 0, 0, &ci),
                  where);
        else
            check(exr_read_scanline_chunk_info(ctx, part, coords[i].second, &ci), where);
        // The geometry comes from the header; the sizes come from the file and are not trusted.
        // Every chunk must be exactly its part of the grid: together they cover the window.
        const std::int64_t x0 = originX(i), y0 = originY(i);
        const std::int64_t w = std::min<std::int64_t>(tiled ? tileWidth : std::int64_t(width),
                                                      std::int64_t(dw.max.x) - x0 + 1);
        const std::int64_t h =
            std::min<std::int64_t>(tiled ? tileHeight : lines, std::int64_t(dw.max.y) - y0 + 1);
        if (ci.width != w || ci.height != h || (!tiled && ci.start_y != y0))
            fail(where, "chunk does not match the data window");
        const std::uint64_t rawTable = 4ull * std::uint64_t(ci.width) * std::uint64_t(ci.height);
        const std::uint64_t wholeTile =
            tiled ? 4ull * std::uint64_t(tileWidth) * std::uint64_t(tileHeight) : rawTable;
        if (compression == EXR_COMPRESSION_NONE
                ? ci.sample_count_table_size < rawTable || ci.sample_count_table_size > wholeTile
                : ci.sample_count_table_size == 0 || ci.sample_count_table_size > wholeTile)
            fail(where, "sample count table of " + std::to_string(ci.sample_count_table_size) +
                            " bytes for " + std::to_string(rawTable / 4) + " pixels");
        if (fileSize && (ci.packed_size > fileSize || ci.sample_count_table_size > fileSize))
            fail(where, "chunk claims more bytes than the file holds");
        return ci;
    }

    // OpenEXR's C++ tiled writer and reader call a count table compressed when it is smaller
    // than a whole tile's; OpenEXRCore 3.1 compares with the edge tile's own size, and takes a
    // compressed table of exactly that size for an uncompressed one. Those few tables are read
    // through the C++ API.
    bool coreMisreadsTable(const exr_chunk_info_t& ci) const {
        const std::uint64_t rawTable = 4ull * std::uint64_t(ci.width) * std::uint64_t(ci.height);
        return tiled && compression != EXR_COMPRESSION_NONE &&
               ci.sample_count_table_size == rawTable &&
               rawTable < 4ull * std::uint64_t(tileWidth) * std::uint64_t(tileHeight);
    }
    void readTileCountsCxx(std::size_t i, std::uint32_t* counts) {
        std::lock_guard<std::mutex> lock(cxxMutex);
        if (!cxxPart) {
            cxxFile = std::make_unique<Imf::MultiPartInputFile>(path.c_str(), 0);
            cxxPart = std::make_unique<Imf::DeepTiledInputPart>(*cxxFile, part);
        }
        const std::ptrdiff_t shift =
            -(std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(width));
        Imf::DeepFrameBuffer fb;
        fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts + shift),
                                             sizeof(std::uint32_t), sizeof(std::uint32_t) * width));
        cxxPart->setFrameBuffer(fb);
        cxxPart->readPixelSampleCounts(coords[i].first, coords[i].second, 0, 0);
    }

    // A chunk's first pixel (OpenEXRCore 3.1 gives tile indices, not pixels, in start_x/y).
    std::int64_t originX(std::size_t i) const {
        return tiled ? std::int64_t(dw.min.x) + std::int64_t(coords[i].first) * tileWidth
                     : dw.min.x;
    }
    std::int64_t originY(std::size_t i) const {
        return tiled ? std::int64_t(dw.min.y) + std::int64_t(coords[i].second) * tileHeight
                     : coords[i].second;
    }
    std::size_t firstPixel(std::size_t i) const {
        return std::size_t(originY(i) - dw.min.y) * width + std::size_t(originX(i) - dw.min.x);
    }
};

CoreDeepPart::CoreDeepPart(const std::string& path, int part, const Imath::Box2i& dataWindow,
                           std::string label)
    : impl_(std::make_unique<Impl>()) {
    Impl& im = *impl_;
    im.path = path;
    im.label = std::move(label);
    im.part = part;
    im.dw = dataWindow;
    im.width = std::size_t(std::int64_t(dataWindow.max.x) - dataWindow.min.x + 1);
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = &recordCoreError;
    tlsCoreError.clear();
    im.check(exr_start_read(&im.ctx, path.c_str(), &init), "");

    exr_storage_t storage;
    im.check(exr_get_storage(im.ctx, part, &storage), "");
    if (storage != EXR_STORAGE_DEEP_SCANLINE && storage != EXR_STORAGE_DEEP_TILED)
        im.fail("", "not a deep part");
    im.tiled = storage == EXR_STORAGE_DEEP_TILED;
    exr_attr_box2i_t cdw;
    im.check(exr_get_data_window(im.ctx, part, &cdw), "");
    if (cdw.min.x != dataWindow.min.x || cdw.min.y != dataWindow.min.y ||
        cdw.max.x != dataWindow.max.x || cdw.max.y != dataWindow.max.y)
        im.fail("", "OpenEXR and OpenEXRCore read different data windows");
    im.check(exr_get_compression(im.ctx, part, &im.compression), "");
    if (im.compression != EXR_COMPRESSION_NONE && im.compression != EXR_COMPRESSION_RLE &&
        im.compression != EXR_COMPRESSION_ZIPS)
        im.fail("", "deep data must be uncompressed, RLE or ZIPS compressed");

    const exr_attr_chlist_t* list = nullptr;
    im.check(exr_get_channels(im.ctx, part, &list), "");
    for (int c = 0; c < list->num_channels; ++c) {
        const exr_attr_chlist_entry_t& e = list->entries[c];
        if (e.x_sampling != 1 || e.y_sampling != 1) im.fail("", "subsampled channel");
        const int bytes = e.pixel_type == EXR_PIXEL_HALF ? 2 : 4;
        channels_.push_back({std::string(e.name.str, std::size_t(e.name.length)),
                             CoreChannelType(int(e.pixel_type))});
        im.bytes.push_back(bytes);
        im.bytesPerSample += std::size_t(bytes);
    }

    if (im.tiled) {
        uint32_t tw = 0, th = 0;
        int32_t lw = 0, lh = 0;
        exr_tile_level_mode_t levels;
        exr_tile_round_mode_t round;
        im.check(exr_get_tile_descriptor(im.ctx, part, &tw, &th, &levels, &round), "");
        im.check(exr_get_level_sizes(im.ctx, part, 0, 0, &lw, &lh), "");
        if (tw > uint32_t(std::numeric_limits<int>::max()) ||
            th > uint32_t(std::numeric_limits<int>::max()))
            im.fail("", "bad tile description");
        im.tileWidth = int(tw);
        im.tileHeight = int(th);
        if (im.tileWidth <= 0 || im.tileHeight <= 0 || std::size_t(lw) != im.width ||
            std::int64_t(lh) != std::int64_t(dataWindow.max.y) - dataWindow.min.y + 1)
            im.fail("", "bad tile description");
        const std::int64_t nx = (std::int64_t(lw) + im.tileWidth - 1) / im.tileWidth;
        const std::int64_t ny = (std::int64_t(lh) + im.tileHeight - 1) / im.tileHeight;
        for (std::int64_t ty = 0; ty < ny; ++ty)
            for (std::int64_t tx = 0; tx < nx; ++tx) im.coords.emplace_back(int(tx), int(ty));
    } else {
        int32_t lines = 0;
        im.check(exr_get_scanlines_per_chunk(im.ctx, part, &lines), "");
        if (lines <= 0) im.fail("", "bad scanlines per chunk");
        im.lines = lines;
        for (std::int64_t y = dataWindow.min.y; y <= dataWindow.max.y; y += lines)
            im.coords.emplace_back(0, int(y));
    }
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    im.fileSize = ec ? 0 : std::uint64_t(size);
}

CoreDeepPart::~CoreDeepPart() = default;

void CoreDeepPart::readCounts(std::uint32_t* counts, int threads) {
    Impl& im = *impl_;
    im.infos.assign(im.coords.size(), exr_chunk_info_t{});
    struct Local {
        Pipeline pipeline;
        std::vector<std::int32_t> raw; // an uncompressed table, read directly
    };
    tbb::enumerable_thread_specific<Local> locals;
    forEachChunk(im.coords.size(), threads, [&](std::size_t i) {
        tlsCoreError.clear();
        const std::string where = im.chunkName(i);
        const exr_chunk_info_t ci = im.readInfo(i);
        im.infos[i] = ci;
        if (im.coreMisreadsTable(ci)) {
            im.readTileCountsCxx(i, counts);
            return;
        }
        Local& local = locals.local();
        const std::int32_t* table = nullptr;
        if (im.compression == EXR_COMPRESSION_NONE) {
            // OpenEXR's tiled writer stores a whole tile's table for an edge tile too; the
            // chunk's own pixels come first.
            local.raw.resize((ci.sample_count_table_size + 3) / 4);
            im.check(exr_read_deep_chunk(im.ctx, im.part, &ci, nullptr, local.raw.data()), where);
            table = local.raw.data();
        } else {
            Pipeline& p = local.pipeline;
            im.start(p, ci, where);
            // Cumulative, as stored: individual counts are not asked for, OpenEXRCore 3.1 gets
            // them wrong for some tables.
            p.dec.decode_flags = EXR_DECODE_SAMPLE_DATA_ONLY;
            im.check(exr_decoding_run(im.ctx, im.part, &p.dec), where);
            table = p.dec.sample_count_table;
        }
        const std::size_t w = std::size_t(ci.width);
        std::uint32_t* dst = counts + im.firstPixel(i);
        for (int y = 0; y < ci.height; ++y, dst += im.width, table += w) {
            std::int32_t before = 0;
            for (std::size_t x = 0; x < w; ++x) {
                if (table[x] < before) im.fail(where, "sample count table decreases");
                dst[x] = std::uint32_t(table[x] - before);
                before = table[x];
            }
        }
    });
}

int CoreDeepPart::chunkRows() const {
    return impl_->tiled ? impl_->tileHeight : impl_->lines;
}

CoreDeepPart::ChunkSpan CoreDeepPart::chunksForRows(int y0, int y1) const {
    const Impl& im = *impl_;
    ChunkSpan span;
    if (y1 < y0) return span;
    const std::int64_t rows = chunkRows();
    const std::int64_t first = (std::int64_t(y0) - im.dw.min.y) / rows;
    const std::int64_t last = (std::int64_t(y1) - im.dw.min.y) / rows;
    const std::size_t perRow =
        im.tiled ? std::size_t((std::int64_t(im.width) + im.tileWidth - 1) / im.tileWidth) : 1;
    span.begin = std::size_t(first) * perRow;
    span.end = std::min(im.coords.size(), std::size_t(last + 1) * perRow);
    span.y0 = int(im.dw.min.y + first * rows);
    span.y1 = int(std::min<std::int64_t>(im.dw.max.y, im.dw.min.y + (last + 1) * rows - 1));
    return span;
}

void CoreDeepPart::readSamples(const ChunkSpan& span, const std::uint64_t* offsets,
                               const std::vector<SampleTarget>& targets, int threads) {
    Impl& im = *impl_;
    if (targets.size() != channels_.size()) im.fail("", "internal error: one target a channel");
    const std::size_t spanFirstPixel = std::size_t(span.y0 - im.dw.min.y) * im.width;
    const std::vector<Unpack> unpacks = planUnpacks(targets, im.bytes);
    tbb::enumerable_thread_specific<Pipeline> pipelines;
    forEachChunk(span.end - span.begin, threads, [&](std::size_t chunk) {
        const std::size_t i = span.begin + chunk;
        const exr_chunk_info_t& ci = im.infos[i];
        const std::string where = im.chunkName(i);
        const std::uint64_t* first = offsets + (im.firstPixel(i) - spanFirstPixel);
        std::uint64_t samples = 0;
        for (int y = 0; y < ci.height; ++y) {
            const std::uint64_t* row = first + std::size_t(y) * im.width;
            samples += row[ci.width] - row[0];
        }
        if (samples == 0) return;
        const std::uint64_t need = samples * im.bytesPerSample;
        if (ci.unpacked_size != need)
            im.fail(where, "chunk holds " + std::to_string(ci.unpacked_size) +
                               " bytes of samples, its sample counts need " + std::to_string(need));
        if (im.compression == EXR_COMPRESSION_NONE && ci.packed_size != ci.unpacked_size)
            im.fail(where, "uncompressed chunk of the wrong size");
        tlsCoreError.clear();
        Pipeline& p = pipelines.local();
        im.start(p, ci, where);
        KnownCounts known{first, im.width};
        p.dec.decoding_user_data = &known;
        p.dec.read_fn = &readWithKnownCounts;
        p.dec.decode_flags = 0;
        im.check(exr_decoding_run(im.ctx, im.part, &p.dec), where);

        // Unpack: for each line of the chunk, each channel's samples of that line in a run.
        const auto* src = static_cast<const unsigned char*>(p.dec.unpacked_buffer);
        for (int y = 0; y < ci.height; ++y) {
            const std::uint64_t* row = first + std::size_t(y) * im.width;
            const std::size_t begin = std::size_t(row[0]);
            const std::size_t n = std::size_t(row[ci.width] - row[0]);
            for (const Unpack& u : unpacks) {
                char* dst = u.base + begin * u.stride;
                switch (u.kind) {
                case Unpack::Half:
                    unpackHalf(src, n, reinterpret_cast<float*>(dst));
                    break;
                case Unpack::HalfStrided:
                    unpackHalfStrided(src, n, dst, u.stride);
                    break;
                case Unpack::Words:
                    std::memcpy(dst, src, 4 * n);
                    break;
                case Unpack::WordsStrided:
                    for (std::size_t k = 0; k < n; ++k)
                        std::memcpy(dst + k * u.stride, src + 4 * k, 4);
                    break;
                case Unpack::WordPair:
                case Unpack::WordPairSwapped: {
                    const unsigned char* second = src + 4 * n;
                    const bool swapped = u.kind == Unpack::WordPairSwapped;
                    unpackWordPair(swapped ? second : src, swapped ? src : second, n,
                                   reinterpret_cast<std::uint64_t*>(dst));
                    break;
                }
                }
                src += n * u.bytes;
            }
        }
    });
}

} // namespace deep::detail
