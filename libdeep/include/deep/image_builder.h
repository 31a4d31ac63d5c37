// Building a new deep image whose sample counts are known only once its samples are made: rows
// are produced in blocks, in parallel, each into its own SampleBlock, and the blocks are
// assembled once (counts, then a parallel copy into the image's arrays). Every operation that
// makes such an image builds it this way; so can a program making images from sample lists.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace deep {

/// The samples of consecutive pixels (row order), column by column.
class SampleBlock {
public:
    SampleBlock() = default;
    /// A block for an image with these channels (one value column per channel, of its type).
    explicit SampleBlock(const std::vector<Channel>& channels);

    /// Appends a sample to the current pixel and returns its index in the block; its channel
    /// values are 0 until set through floatValues / uintValues. (Callers may instead push every
    /// column themselves; a value column shorter than the samples reads as 0.)
    std::size_t addSample(float zFront, float zBack, Mask mask, Flags flags);
    /// Appends every column of sample `i` of `image` (whose channels must be the block's).
    std::size_t addSample(const DeepImage& image, std::size_t i);
    /// Ends the current pixel: the samples added since the last endPixel() are its samples.
    void endPixel();
    /// Ends `n` pixels at once whose samples (`counts[i]` each, in order) were appended column by
    /// column since the last end; Error when the counts do not add up to those samples.
    void endPixels(const std::uint32_t* counts, std::size_t n);

    std::size_t sampleCount() const { return zFront.size(); }
    std::size_t pixelCount() const { return counts.size(); }
    /// Drops every sample and pixel, keeping the capacity.
    void clear();

    std::vector<std::uint32_t> counts; ///< samples of each ended pixel
    std::vector<float> zFront, zBack;
    std::vector<Mask> masks;
    std::vector<Flags> flags;
    std::vector<std::vector<float>> floatValues;        ///< per channel; empty for UINT channels
    std::vector<std::vector<std::uint32_t>> uintValues; ///< per channel; empty unless UINT

private:
    std::vector<bool> uint_; // per channel: a UINT channel
    std::size_t pixelStart_ = 0;
};

struct BuildOptions {
    int rowsPerBlock = 4; ///< rows a block (>= 1); the result does not depend on it
    int threads = 0;      ///< 0 = all cores; the result does not depend on it
    /// Called after each block (done and total in blocks); false cancels (throws Cancelled
    /// naming `operation`).
    ProgressCallback progress;
    std::string operation = "build"; ///< for errors: "<operation>: ..."
};

/// Produces the samples of rows [y0, y1) (absolute rows of the data window), every pixel of
/// each row in order, into `block` (empty, with the image's channels), ending each pixel.
using RowBlockProducer = std::function<void(int y0, int y1, SampleBlock& block)>;

/// A new image like `shape` (windows, channels, header and file facts; its samples are ignored)
/// holding what `produce` makes, called for every row block, in parallel. It has masks when
/// `shape` has or any sample has a non-zero mask or flags; hasZBack, state and everything else
/// are `shape`'s. Throws Error when a block does not end exactly the pixels of its rows.
DeepImage buildImage(const DeepImage& shape, const RowBlockProducer& produce,
                     const BuildOptions& options = {});

/// Assembles blocks that together hold every pixel of `shape`'s data window in row order (the
/// lower-level step of buildImage, for callers that make their blocks themselves).
DeepImage assembleImage(const DeepImage& shape, const std::vector<SampleBlock>& blocks,
                        const RunOptions& options = {});

/// Consecutive pixels of a block: its pixels [firstPixel, firstPixel + pixels), whose samples
/// start at its sample `firstSample`. A producer that makes many runs of pixels into one block
/// per thread hands those runs to assembleSlices, which copies each once, into the image.
struct BlockSlice {
    const SampleBlock* block = nullptr;
    std::size_t firstPixel = 0, pixels = 0, firstSample = 0;
};

/// Assembles slices that together hold every pixel of `shape`'s data window in row order, as
/// assembleImage does blocks (a block is the slice of all its pixels).
DeepImage assembleSlices(const DeepImage& shape, const std::vector<BlockSlice>& slices,
                         const RunOptions& options = {});
/// The same into `out`, whose arrays keep their capacity when it has `shape`'s channels (an
/// image assembled block after block allocates only when a block is larger than any before).
void assembleSlices(const DeepImage& shape, const std::vector<BlockSlice>& slices, DeepImage& out,
                    const RunOptions& options = {});

} // namespace deep
