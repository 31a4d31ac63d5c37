// Reading and writing deep OpenEXR files a block of rows at a time, so that memory holds a few
// blocks of samples instead of the whole image (docs/streaming.md).
//
// A DeepRowReader opens one deep part and yields any rows as a DeepImage whose data window is
// those rows across the part's width; a DeepRowWriter takes such blocks, top to bottom, and writes
// one single-part file. readDeepImage() and writeDeepImage() (exr_io.h) are the one-block case of
// these two, so a file read or written in blocks has the same bits as one read or written whole.
// Operations on blocks are the library's whole-image operations: a pixel's result depends only on
// that pixel (or, for a filtered flatten, on its neighbours within the filter's reach), so
// stream_ops.h runs them block by block with the same results.
#pragma once

#include <deep/deep_image.h>
#include <deep/deep_state.h>
#include <deep/exr_io.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace deep {

/// One deep part of a file, read a block of rows at a time. Opening reads the header and every
/// chunk's sample counts and checks them against ReadOptions::limits as readDeepImage does (so a
/// part that readDeepImage refuses is refused here too), but for `maxBytes`, which bounds what is
/// held: each readRows() block (a frame of 18 GB decoded streams in blocks; readDeepImage, one
/// block of the whole image, still refuses it). No sample data is decoded until asked.
/// Every failure throws Error "path: part N: reason".
class DeepRowReader {
public:
    explicit DeepRowReader(const std::string& path, const ReadOptions& options = {});
    ~DeepRowReader();
    DeepRowReader(const DeepRowReader&) = delete;
    DeepRowReader& operator=(const DeepRowReader&) = delete;

    const std::string& path() const;
    int partIndex() const;
    const Box2i& dataWindow() const;
    const Box2i& displayWindow() const;
    /// The part's channels, header and flags (hasZ, hasZBack, hasMasks, depth type, the state the
    /// header claims) on an image with an empty data window: what every block carries.
    const DeepImage& shape() const;

    /// Samples in rows [y0, y1] (clipped to the data window; 0 when they miss it).
    std::uint64_t sampleCount(int y0, int y1) const;
    std::uint64_t sampleCount() const;
    /// Sample counts of every pixel, row by row over the data window.
    const std::uint32_t* counts() const;
    /// Rows one chunk of the file holds: 1 for a deep scanline part, the tile height for a tiled
    /// part. Blocks that start and end on this grid decode no chunk twice.
    int chunkRows() const;

    /// Reads rows [y0, y1] (inside the data window) into `block`, which becomes the image of those
    /// rows across the width of the data window, with shape()'s channels, header and flags and the
    /// file's display window. Its arrays are reused (see DeepImage::resetForOverwrite). Values the
    /// file does not hold read as readDeepImage gives them (Z, masks and flags 0, ZBack = Z).
    /// Chunks are decoded in parallel on ReadOptions::threads threads. One call at a time.
    void readRows(int y0, int y1, DeepImage& block);

    /// Samples read so far whose flags value was not an integer in [0, 65535] (set to 0, legacy
    /// volumetric); readDeepImage warns about them, block readers say so once at the end.
    std::size_t repairedFlags() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// A single-part deep file written a block of rows at a time, top to bottom. The file's channels,
/// masks, Z and ZBack are chosen from the first block as writeDeepImage chooses them from a whole
/// image (ZBack when the block has it or holds a volume sample); later blocks must have the same
/// channels. deepImageState is measured over every block: written directly when the first block
/// is the whole image, else patched into the header once the last block is written. A scanline
/// file with DECREASING_Y line order is written INCREASING_Y unless it comes in one block; a tiled
/// file needs blocks that start on the tile grid. Failures throw Error naming `path`. The file is
/// complete only after finish(): write to a temporary name and rename it into place.
class DeepRowWriter {
public:
    DeepRowWriter(const std::string& path, const Box2i& dataWindow, const Box2i& displayWindow,
                  const WriteOptions& options = {});
    ~DeepRowWriter();
    DeepRowWriter(const DeepRowWriter&) = delete;
    DeepRowWriter& operator=(const DeepRowWriter&) = delete;

    /// Appends `block`: the rows right below the previous block's (the first block starts at the
    /// data window's top row), across the data window's whole width.
    void writeRows(const DeepImage& block);
    /// Rows written so far.
    int rowsWritten() const;
    /// Closes the file: every row must have been written. Returns the state measured over all of
    /// them (the one the header now holds).
    StateReport finish();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace deep
