// Internal: a flat OpenEXR file written from a FlatImage a few rows at a time, in row order, so
// that a streamed flatten writes each block of rows as soon as it is done. The file's bytes are
// those of writeFlatImage() of the finished image (the same header, chunks and writer).
#pragma once

#include <deep/flat_image.h>
#include <deep/flat_io.h>

#include <memory>
#include <string>

namespace deep::detail {

class FlatRowWriter {
public:
    /// Creates `path` for `image`'s windows and channels; the image must outlive the writer.
    FlatRowWriter(const std::string& path, const FlatImage& image, const FlatWriteOptions& options);
    ~FlatRowWriter();
    FlatRowWriter(const FlatRowWriter&) = delete;
    FlatRowWriter& operator=(const FlatRowWriter&) = delete;

    /// Writes the image's rows up to `lastRow` (absolute) that are not written yet.
    void writeRows(int lastRow);
    /// Writes the rest, completes the file and reports any write failure (as Error).
    void finish();

private:
    struct File;
    std::string path_;
    std::unique_ptr<File> file_;
};

} // namespace deep::detail
