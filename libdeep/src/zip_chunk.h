// Internal: OpenEXR's ZIP/ZIPS chunk decompression for OpenEXRCore's decode pipeline, through
// libdeflate instead of zlib (2-3x faster inflate of the same zlib streams, same bytes out), and
// the compression of a chunk the deep writer stores (libdeflate's zlib streams, which zlib and
// OpenEXR inflate).
#pragma once

#include <OpenEXR/openexr.h>

#include <cstddef>
#include <vector>

namespace deep::detail {

/// A decompress_fn for exr_decode_pipeline_t of a ZIPS or ZIP deep part: the compressed count
/// table into sample_count_table (unless the table is stored raw), then, unless
/// EXR_DECODE_SAMPLE_DATA_ONLY is set, the sample data into unpacked_buffer (unless stored raw).
/// A stream that does not inflate to exactly the size the chunk declares is EXR_ERR_CORRUPT_CHUNK.
exr_result_t decompressZipChunk(exr_decode_pipeline_t* decode);

/// Undoes OpenEXR's ZIP preprocessing of `n` inflated bytes in `work` into `out`: the byte
/// predictor (each byte stored as the difference to its predecessor plus 128), then the split of
/// even- and odd-indexed bytes into two halves. `work` is left as it was; `out` must not overlap
/// it.
void unpredictZip(unsigned char* work, std::size_t n, unsigned char* out);

/// OpenEXR's ZIP preprocessing of `n` bytes of `in` into `out` (the inverse of unpredictZip).
void predictZip(const unsigned char* in, std::size_t n, unsigned char* out);

/// OpenEXR's ZIP compression of the `n` bytes at `data`, in place, at zlib level `level` (1-9,
/// libdeflate's levels of the same numbers): preprocessing into `work` (scratch, reused between
/// calls), then a zlib stream back into `data`. Returns the stream's size, which is below `n`, or
/// 0 when it would not be smaller (the chunk then stores the bytes raw, as OpenEXR does); `data`
/// is then overwritten.
std::size_t compressZip(unsigned char* data, std::size_t n, int level,
                        std::vector<unsigned char>& work);

} // namespace deep::detail
