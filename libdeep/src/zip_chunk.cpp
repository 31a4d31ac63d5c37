#include "zip_chunk.h"

#include <libdeflate.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <new>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

#if defined(__SSE2__)
namespace {
// Running sum of (byte + 128) mod 256 over 16 bytes, each lane plus `carry` (all lanes equal).
inline __m128i prefixBlock(const unsigned char* p, __m128i carry) {
    __m128i x = _mm_add_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)),
                             _mm_set1_epi8(char(0x80)));
    x = _mm_add_epi8(x, _mm_slli_si128(x, 1));
    x = _mm_add_epi8(x, _mm_slli_si128(x, 2));
    x = _mm_add_epi8(x, _mm_slli_si128(x, 4));
    x = _mm_add_epi8(x, _mm_slli_si128(x, 8));
    return _mm_add_epi8(x, carry);
}
// The last byte of `x` in every lane.
inline __m128i lastByte(__m128i x) {
    x = _mm_unpackhi_epi8(x, x);
    x = _mm_unpackhi_epi16(x, x);
    return _mm_shuffle_epi32(x, 0xff);
}
} // namespace
#endif

void unpredictZip(unsigned char* work, std::size_t n, unsigned char* out) {
    // The predictor is a running sum of (byte - 128) mod 256 over all n bytes, starting at 128
    // (so the first byte is itself), and the even-indexed bytes of the output are its first half.
    // Both halves are summed side by side and interleaved straight into `out`: the odd half
    // starts from the sum of the even half, taken first in a read-only pass.
    if (n == 0) return;
    const std::size_t half = (n + 1) / 2, pairs = n / 2;
    const unsigned char* even = work;
    const unsigned char* odd = work + half;
    std::uint64_t evenSum = 0;
    std::size_t i = 0;
#if defined(__SSE2__)
    const __m128i bias = _mm_set1_epi8(char(0x80)), zero = _mm_setzero_si128();
    __m128i acc = zero;
    for (; i + 16 <= half; i += 16)
        acc = _mm_add_epi64(
            acc,
            _mm_sad_epu8(
                _mm_xor_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(even + i)), bias),
                zero));
    evenSum = std::uint64_t(_mm_cvtsi128_si64(acc)) +
              std::uint64_t(_mm_cvtsi128_si64(_mm_unpackhi_epi64(acc, acc)));
#endif
    for (; i < half; ++i) evenSum += even[i] ^ 0x80u; // b ^ 128 == b - 128 mod 256
    unsigned char e = 0x80, o = static_cast<unsigned char>(0x80 + evenSum);
    std::size_t k = 0;
#if defined(__SSE2__)
    __m128i ce = _mm_set1_epi8(char(e)), co = _mm_set1_epi8(char(o));
    for (; k + 16 <= pairs; k += 16) {
        const __m128i ve = prefixBlock(even + k, ce), vo = prefixBlock(odd + k, co);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * k), _mm_unpacklo_epi8(ve, vo));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * k + 16), _mm_unpackhi_epi8(ve, vo));
        ce = lastByte(ve);
        co = lastByte(vo);
    }
    e = static_cast<unsigned char>(_mm_cvtsi128_si32(ce));
    o = static_cast<unsigned char>(_mm_cvtsi128_si32(co));
#endif
    for (; k < pairs; ++k) {
        e = static_cast<unsigned char>(e + even[k] - 128);
        o = static_cast<unsigned char>(o + odd[k] - 128);
        out[2 * k] = e;
        out[2 * k + 1] = o;
    }
    if (n % 2) out[n - 1] = static_cast<unsigned char>(e + even[pairs] - 128);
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
