#include "io_peers.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineInputFile.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfDeepTiledInputFile.h>
#include <OpenEXR/ImfDeepTiledOutputFile.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/openexr.h>
#include <OpenImageIO/imageio.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <zlib.h>

#include <atomic>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace bench {
namespace {

void check(exr_result_t r, const char* what) {
    if (r != EXR_ERR_SUCCESS)
        throw std::runtime_error(std::string(what) + ": " + exr_get_error_code_as_string(r));
}

// An OpenEXRCore read context on part 0 and the coordinates of its level-0 chunks.
struct CoreFile {
    exr_context_t ctx = nullptr;
    bool tiled = false;
    std::vector<std::pair<int, int>> chunks; // (tile x, tile y) or (0, first scanline)

    explicit CoreFile(const std::string& path) {
        exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
        check(exr_start_read(&ctx, path.c_str(), &init), "exr_start_read");
        exr_storage_t storage;
        check(exr_get_storage(ctx, 0, &storage), "exr_get_storage");
        tiled = storage == EXR_STORAGE_DEEP_TILED;
        if (!tiled && storage != EXR_STORAGE_DEEP_SCANLINE) throw std::runtime_error("not deep");
        exr_attr_box2i_t dw;
        check(exr_get_data_window(ctx, 0, &dw), "exr_get_data_window");
        if (tiled) {
            int32_t tw, th, lw, lh;
            check(exr_get_tile_sizes(ctx, 0, 0, 0, &tw, &th), "exr_get_tile_sizes");
            check(exr_get_level_sizes(ctx, 0, 0, 0, &lw, &lh), "exr_get_level_sizes");
            for (int ty = 0; ty < (lh + th - 1) / th; ++ty)
                for (int tx = 0; tx < (lw + tw - 1) / tw; ++tx) chunks.emplace_back(tx, ty);
        } else {
            int32_t lines;
            check(exr_get_scanlines_per_chunk(ctx, 0, &lines), "exr_get_scanlines_per_chunk");
            for (int y = dw.min.y; y <= dw.max.y; y += lines) chunks.emplace_back(0, y);
        }
    }
    ~CoreFile() { exr_finish(&ctx); }
    CoreFile(const CoreFile&) = delete;
    CoreFile& operator=(const CoreFile&) = delete;

    exr_chunk_info_t info(std::size_t i) const {
        exr_chunk_info_t ci;
        if (tiled)
            check(exr_read_tile_chunk_info(ctx, 0, chunks[i].first, chunks[i].second, 0, 0, &ci),
                  "exr_read_tile_chunk_info");
        else
            check(exr_read_scanline_chunk_info(ctx, 0, chunks[i].second, &ci),
                  "exr_read_scanline_chunk_info");
        return ci;
    }
};

// One decode pipeline a thread, reused across that thread's chunks.
struct Pipeline {
    exr_const_context_t ctx = nullptr;
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    bool ready = false;
    ~Pipeline() {
        if (ready) exr_decoding_destroy(ctx, &dec);
    }
    // Reads and decompresses a chunk; returns its sample count.
    std::uint64_t decode(exr_const_context_t c, const exr_chunk_info_t& ci, uint16_t flags) {
        if (!ready) {
            ctx = c;
            check(exr_decoding_initialize(ctx, 0, &ci, &dec), "exr_decoding_initialize");
            ready = true;
            check(exr_decoding_choose_default_routines(ctx, 0, &dec), "choose_default_routines");
        } else {
            check(exr_decoding_update(ctx, 0, &ci, &dec), "exr_decoding_update");
        }
        dec.unpack_and_convert_fn = nullptr; // decompress only
        // Cumulative counts, as stored (OpenEXRCore 3.1 mishandles individual counts when a
        // table is stored uncompressed): a line's last entry is its total.
        dec.decode_flags = flags;
        check(exr_decoding_run(ctx, 0, &dec), "exr_decoding_run");
        std::uint64_t total = 0;
        for (int y = 1; y <= ci.height; ++y)
            total +=
                std::uint64_t(dec.sample_count_table[std::size_t(y) * std::size_t(ci.width) - 1]);
        return total;
    }
};

template <typename Body>
void forChunks(std::size_t n, int threads, Body&& body) {
    tbb::task_arena arena(threads);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
        });
    });
}

// --- OpenEXR's loop ---

struct LoopChannel {
    std::string name;
    Imf::PixelType type;
    std::size_t size;
    std::vector<char> data;
    std::vector<char*> pointers;
};

template <typename File>
std::uint64_t readLoop(File& file, std::vector<unsigned int>& counts,
                       std::vector<LoopChannel>& channels, bool native) {
    const Imf::Header& h = file.header();
    const Imath::Box2i dw = h.dataWindow();
    const std::ptrdiff_t w = dw.max.x - dw.min.x + 1, rows = dw.max.y - dw.min.y + 1;
    const std::ptrdiff_t shift = -(std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * w);
    counts.assign(std::size_t(w * rows), 0);
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data() + shift),
                                         sizeof(unsigned int), sizeof(unsigned int) * w));
    channels.clear();
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
        LoopChannel c;
        c.name = it.name();
        c.type = native || it.channel().type == Imf::UINT ? it.channel().type : Imf::FLOAT;
        c.size = c.type == Imf::HALF ? 2 : 4;
        c.pointers.resize(counts.size());
        channels.push_back(std::move(c));
    }
    for (auto& c : channels)
        fb.insert(c.name, Imf::DeepSlice(c.type, reinterpret_cast<char*>(c.pointers.data() + shift),
                                         sizeof(char*), sizeof(char*) * w, c.size));
    file.setFrameBuffer(fb);
    if constexpr (std::is_same_v<File, Imf::DeepTiledInputFile>)
        file.readPixelSampleCounts(0, file.numXTiles(0) - 1, 0, file.numYTiles(0) - 1);
    else
        file.readPixelSampleCounts(dw.min.y, dw.max.y);
    const std::uint64_t total = std::accumulate(counts.begin(), counts.end(), std::uint64_t(0));
    for (auto& c : channels) {
        c.data.resize(total * c.size);
        std::uint64_t offset = 0;
        for (std::size_t p = 0; p < counts.size(); ++p) {
            c.pointers[p] = c.data.data() + offset * c.size;
            offset += counts[p];
        }
    }
    if constexpr (std::is_same_v<File, Imf::DeepTiledInputFile>)
        file.readTiles(0, file.numXTiles(0) - 1, 0, file.numYTiles(0) - 1);
    else
        file.readPixels(dw.min.y, dw.max.y);
    return total;
}

} // namespace

bool isDeepTiled(const std::string& path) {
    return CoreFile(path).tiled;
}

int allThreads() {
    const unsigned n = std::thread::hardware_concurrency();
    return n ? int(n) : 1;
}

void usePeerThreads(int threads) {
    Imf::setGlobalThreadCount(threads <= 1 ? 0 : threads);
    OIIO::attribute("threads", threads);
    OIIO::attribute("exr_threads", threads <= 1 ? -1 : threads);
}

FileStats fileStats(const std::string& path) {
    CoreFile f(path);
    FileStats s;
    s.tiled = f.tiled;
    exr_attr_box2i_t dw;
    check(exr_get_data_window(f.ctx, 0, &dw), "exr_get_data_window");
    s.width = dw.max.x - dw.min.x + 1;
    s.height = dw.max.y - dw.min.y + 1;
    s.chunks = int(f.chunks.size());
    Pipeline p;
    for (std::size_t i = 0; i < f.chunks.size(); ++i) {
        const exr_chunk_info_t ci = f.info(i);
        s.samples += p.decode(f.ctx, ci, EXR_DECODE_SAMPLE_DATA_ONLY);
        s.decodedBytes +=
            ci.unpacked_size + 4ull * std::uint64_t(ci.width) * std::uint64_t(ci.height);
    }
    return s;
}

std::uint64_t readOpenExrLoop(const std::string& path, bool tiled, int threads) {
    std::vector<unsigned int> counts;
    std::vector<LoopChannel> channels;
    const int pool = threads <= 1 ? 0 : threads;
    if (tiled) {
        Imf::DeepTiledInputFile file(path.c_str(), pool);
        return readLoop(file, counts, channels, false);
    }
    Imf::DeepScanLineInputFile file(path.c_str(), pool);
    return readLoop(file, counts, channels, false);
}

std::uint64_t readOiio(const std::string& path, int threads) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw std::runtime_error(OIIO::geterror());
    in->threads(threads);
    OIIO::DeepData dd;
    if (!in->read_native_deep_image(0, 0, dd)) throw std::runtime_error(in->geterror());
    const auto s = dd.all_samples();
    return std::accumulate(s.begin(), s.end(), std::uint64_t(0));
}

std::uint64_t decodeCore(const std::string& path, int threads) {
    CoreFile f(path);
    std::atomic<std::uint64_t> total{0};
    {
        tbb::enumerable_thread_specific<Pipeline> pipelines;
        forChunks(f.chunks.size(), threads,
                  [&](std::size_t i) { total += pipelines.local().decode(f.ctx, f.info(i), 0); });
    }
    return total;
}

std::uint64_t decodeZlib(const std::string& path, int threads) {
    CoreFile f(path);
    std::atomic<std::uint64_t> bytes{0};
    struct Buffers {
        std::vector<unsigned char> packed, table, out;
    };
    tbb::enumerable_thread_specific<Buffers> buffers;
    forChunks(f.chunks.size(), threads, [&](std::size_t i) {
        const exr_chunk_info_t ci = f.info(i);
        Buffers& b = buffers.local();
        b.packed.resize(ci.packed_size);
        b.table.resize(ci.sample_count_table_size);
        check(exr_read_deep_chunk(f.ctx, 0, &ci, b.packed.data(), b.table.data()),
              "read_deep_chunk");
        const uLongf rawTable = 4ul * uLongf(ci.width) * uLongf(ci.height);
        uLongf n = rawTable;
        // OpenEXR stores a block raw when compressing it did not make it smaller.
        if (ci.sample_count_table_size < rawTable) {
            b.out.resize(rawTable);
            if (uncompress(b.out.data(), &n, b.table.data(), uLong(b.table.size())) != Z_OK)
                throw std::runtime_error("zlib: bad count table");
        }
        bytes += n;
        n = uLongf(ci.unpacked_size);
        if (ci.packed_size < ci.unpacked_size) {
            b.out.resize(ci.unpacked_size);
            if (uncompress(b.out.data(), &n, b.packed.data(), uLong(b.packed.size())) != Z_OK)
                throw std::runtime_error("zlib: bad sample data");
        }
        bytes += n;
    });
    return bytes;
}

ExrNative loadExrNative(const std::string& path) {
    ExrNative image;
    std::vector<LoopChannel> channels;
    image.tiled = isDeepTiled(path);
    if (image.tiled) {
        Imf::DeepTiledInputFile file(path.c_str());
        readLoop(file, image.counts, channels, true);
        image.header = file.header();
    } else {
        Imf::DeepScanLineInputFile file(path.c_str());
        readLoop(file, image.counts, channels, true);
        image.header = file.header();
    }
    for (auto& c : channels) image.channels.push_back({c.name, c.type, c.size, std::move(c.data)});
    return image;
}

void writeOpenExrLoop(const ExrNative& image, const std::string& out, int threads) {
    Imf::Header h = image.header;
    h.compression() = Imf::ZIPS_COMPRESSION;
    h.erase("chunkCount");
    const Imath::Box2i dw = h.dataWindow();
    const std::ptrdiff_t w = dw.max.x - dw.min.x + 1;
    const std::ptrdiff_t shift = -(std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * w);
    // OpenEXR's API takes non-const pointers even for writing.
    auto* counts = const_cast<unsigned int*>(image.counts.data());
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts + shift),
                                         sizeof(unsigned int), sizeof(unsigned int) * w));
    std::vector<std::vector<char*>> pointers(image.channels.size());
    for (std::size_t c = 0; c < image.channels.size(); ++c) {
        const auto& ch = image.channels[c];
        auto& ptrs = pointers[c];
        ptrs.resize(image.counts.size());
        char* base = const_cast<char*>(ch.data.data());
        std::uint64_t offset = 0;
        for (std::size_t p = 0; p < ptrs.size(); ++p) {
            ptrs[p] = base + offset * ch.size;
            offset += image.counts[p];
        }
        fb.insert(ch.name, Imf::DeepSlice(ch.type, reinterpret_cast<char*>(ptrs.data() + shift),
                                          sizeof(char*), sizeof(char*) * w, ch.size));
    }
    const int pool = threads <= 1 ? 0 : threads;
    if (image.tiled) {
        Imf::DeepTiledOutputFile file(out.c_str(), h, pool);
        file.setFrameBuffer(fb);
        file.writeTiles(0, file.numXTiles(0) - 1, 0, file.numYTiles(0) - 1);
    } else {
        Imf::DeepScanLineOutputFile file(out.c_str(), h, pool);
        file.setFrameBuffer(fb);
        file.writePixels(dw.max.y - dw.min.y + 1);
    }
}

OiioDeep loadOiio(const std::string& path) {
    OiioDeep image;
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw std::runtime_error(OIIO::geterror());
    image.spec = in->spec();
    if (!in->read_native_deep_image(0, 0, image.data)) throw std::runtime_error(in->geterror());
    return image;
}

void writeOiio(const OiioDeep& image, const std::string& out, int threads) {
    auto o = OIIO::ImageOutput::create(out);
    if (!o) throw std::runtime_error(OIIO::geterror());
    o->threads(threads);
    OIIO::ImageSpec spec = image.spec;
    spec.attribute("compression", "zips");
    if (!o->open(out, spec) || !o->write_deep_image(image.data) || !o->close())
        throw std::runtime_error(o->geterror());
}

} // namespace bench
