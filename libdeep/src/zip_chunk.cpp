#include "zip_chunk.h"

#include <libdeflate.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <new>

namespace deep::detail {
namespace {

struct DecompressorDeleter {
    void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

// One decompressor a thread: it holds ~32 KB of tables and is not thread-safe.
libdeflate_decompressor* threadDecompressor() {
    thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> d(
        libdeflate_alloc_decompressor());
    return d.get();
}

// The pipeline's buffers: a size of 0 marks a pointer borrowed from another buffer.
exr_result_t scratch(exr_decode_pipeline_t* d, std::size_t need, unsigned char** out) {
    if (!d->scratch_buffer_1 || d->scratch_alloc_size_1 < need) {
        if (d->scratch_buffer_1 && d->scratch_alloc_size_1 > 0)
            d->free_fn(EXR_TRANSCODE_BUFFER_SCRATCH1, d->scratch_buffer_1);
        d->scratch_buffer_1 = d->alloc_fn(EXR_TRANSCODE_BUFFER_SCRATCH1, need ? need : 1);
        d->scratch_alloc_size_1 = d->scratch_buffer_1 ? need : 0;
        if (!d->scratch_buffer_1) return EXR_ERR_OUT_OF_MEMORY;
    }
    *out = static_cast<unsigned char*>(d->scratch_buffer_1);
    return EXR_ERR_SUCCESS;
}

// Inflates `in` into `out`, which must come out exactly `outSize` bytes (ZIP preprocessing undone).
exr_result_t inflateExact(exr_decode_pipeline_t* d, const void* in, std::size_t inSize, void* out,
                          std::size_t outSize) {
    libdeflate_decompressor* z = threadDecompressor();
    if (!z) return EXR_ERR_OUT_OF_MEMORY;
    unsigned char* work = nullptr;
    if (exr_result_t rv = scratch(d, outSize, &work); rv != EXR_ERR_SUCCESS) return rv;
    std::size_t got = 0;
    if (libdeflate_zlib_decompress(z, in, inSize, work, outSize, &got) != LIBDEFLATE_SUCCESS ||
        got != outSize)
        return EXR_ERR_CORRUPT_CHUNK;
    unpredictZip(work, outSize, static_cast<unsigned char*>(out));
    return EXR_ERR_SUCCESS;
}

} // namespace

namespace {
// Bytewise a + b (mod 256 in each byte) of eight bytes in a word: no carry crosses a byte.
inline std::uint64_t addBytes(std::uint64_t a, std::uint64_t b) {
    constexpr std::uint64_t low7 = 0x7f7f7f7f7f7f7f7full, high = 0x8080808080808080ull;
    return ((a & low7) + (b & low7)) ^ ((a ^ b) & high);
}
} // namespace

void unpredictZip(unsigned char* work, std::size_t n, unsigned char* out) {
    // The predictor is a running sum of (byte - 128) mod 256: eight bytes at a time, a prefix sum
    // inside the word in three steps, plus the previous word's last byte.
    constexpr std::uint64_t ones = 0x0101010101010101ull;
    unsigned char prev = 0;
    std::size_t i = 0;
    if (n) {
        prev = work[0];
        i = 1;
    }
    for (; i + 8 <= n; i += 8) {
        std::uint64_t x;
        std::memcpy(&x, work + i, 8);
        x = addBytes(x, 0x8080808080808080ull); // -128 == +128 mod 256
        x = addBytes(x, x << 8);
        x = addBytes(x, x << 16);
        x = addBytes(x, x << 32);
        x = addBytes(x, ones * prev);
        std::memcpy(work + i, &x, 8);
        prev = static_cast<unsigned char>(x >> 56);
    }
    for (; i < n; ++i) prev = work[i] = static_cast<unsigned char>(prev + work[i] - 128);
    const unsigned char* even = work;
    const unsigned char* odd = work + (n + 1) / 2;
    for (std::size_t k = 0; k < n / 2; ++k) {
        out[2 * k] = even[k];
        out[2 * k + 1] = odd[k];
    }
    if (n % 2) out[n - 1] = even[n / 2];
}

void predictZip(const unsigned char* in, std::size_t n, unsigned char* out) {
    const std::size_t half = (n + 1) / 2;
    for (std::size_t k = 0; k < n / 2; ++k) {
        out[k] = in[2 * k];
        out[half + k] = in[2 * k + 1];
    }
    if (n % 2) out[n / 2] = in[n - 1];
    // Each byte becomes its difference to its predecessor plus 128, back to front.
    for (std::size_t i = n; i-- > 1;)
        out[i] = static_cast<unsigned char>(out[i] - out[i - 1] + 128);
}

namespace {
struct CompressorDeleter {
    void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// One compressor a thread and level (each holds several hundred KB of match-finder state).
libdeflate_compressor* threadCompressor(int level) {
    thread_local std::unique_ptr<libdeflate_compressor, CompressorDeleter> c;
    thread_local int cLevel = -1;
    if (!c || cLevel != level) {
        c.reset(libdeflate_alloc_compressor(level));
        cLevel = level;
    }
    return c.get();
}
} // namespace

std::size_t compressZip(unsigned char* data, std::size_t n, int level,
                        std::vector<unsigned char>& work) {
    if (n < 2) return 0;
    libdeflate_compressor* z = threadCompressor(level);
    if (!z) throw std::bad_alloc();
    if (work.size() < n) work.resize(n);
    predictZip(data, n, work.data());
    // Anything that does not fit below n bytes is stored raw.
    return libdeflate_zlib_compress(z, work.data(), n, data, n - 1);
}

exr_result_t decompressZipChunk(exr_decode_pipeline_t* d) {
    const bool deep =
        d->chunk.type == EXR_STORAGE_DEEP_SCANLINE || d->chunk.type == EXR_STORAGE_DEEP_TILED;
    if (deep) {
        const std::size_t table = std::size_t(d->chunk.width) * std::size_t(d->chunk.height) * 4;
        // A table no larger compressed than raw is stored raw; the pipeline then points
        // sample_count_table at the packed one.
        if (d->chunk.sample_count_table_size != table) {
            if (!d->sample_count_table || d->sample_count_alloc_size < table)
                return EXR_ERR_OUT_OF_MEMORY;
            if (exr_result_t rv =
                    inflateExact(d, d->packed_sample_count_table, d->chunk.sample_count_table_size,
                                 d->sample_count_table, table);
                rv != EXR_ERR_SUCCESS)
                return rv;
        }
        if (d->decode_flags & EXR_DECODE_SAMPLE_DATA_ONLY) return EXR_ERR_SUCCESS;
    }
    if (d->chunk.packed_size == d->chunk.unpacked_size || d->chunk.unpacked_size == 0)
        return EXR_ERR_SUCCESS; // stored raw: unpacked_buffer is the packed one
    if (!d->unpacked_buffer || !d->packed_buffer) return EXR_ERR_OUT_OF_MEMORY;
    return inflateExact(d, d->packed_buffer, d->chunk.packed_size, d->unpacked_buffer,
                        d->chunk.unpacked_size);
}

} // namespace deep::detail
