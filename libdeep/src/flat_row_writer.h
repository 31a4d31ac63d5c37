// Internal: a flat OpenEXR file written a few rows at a time, in row order, each block of rows
// its own FlatImage, so that a streamed flatten writes each block as soon as it is done and never
// holds the whole flat image. The file's bytes are those of writeFlatImage() of the whole image
// (the same header, chunks and writer; writeFlatImage() is one block).
#pragma once

#include <deep/flat_image.h>
#include <deep/flat_io.h>

#include <memory>
#include <string>
#include <vector>

namespace deep::detail {

class FlatRowWriter {
public:
    /// Creates `path` for a flat image of these windows and channels.
    FlatRowWriter(const std::string& path, const Box2i& dataWindow, const Box2i& displayWindow,
                  const std::vector<std::string>& channelNames, const FlatWriteOptions& options);
    ~FlatRowWriter();
    FlatRowWriter(const FlatRowWriter&) = delete;
    FlatRowWriter& operator=(const FlatRowWriter&) = delete;

    /// Writes `rows`, an image of the file's columns and channels whose first row is the one
    /// after the rows written so far.
    void writeRows(const FlatImage& rows);
    /// Completes the file (every row written) and reports any write failure (as Error).
    void finish();

private:
    struct File;
    std::string path_;
    std::unique_ptr<File> file_;
};

} // namespace deep::detail
