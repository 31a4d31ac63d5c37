// Internal: an OpenEXR output stream over a file that reports every write failure.
//
// OpenEXR writes the chunk offset table from the output file's destructor and drops any error
// there, and a small file sits entirely in a stream's buffer until it is closed: on a full disk
// that gave an empty file and success. This stream remembers the first failure, and close(),
// called by hand once the output file is destroyed, flushes and throws it.
#pragma once

#include <OpenEXR/ImfIO.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace deep::detail {

class CheckedStream : public Imf::OStream {
public:
    /// Creates or truncates `path`; throws std::runtime_error ("cannot write: reason").
    explicit CheckedStream(const std::string& path);
    ~CheckedStream() override;
    CheckedStream(const CheckedStream&) = delete;
    CheckedStream& operator=(const CheckedStream&) = delete;

    void write(const char c[], int n) override;
    std::uint64_t tellp() override;
    void seekp(std::uint64_t pos) override;
    /// Flushes and closes; throws std::runtime_error with the first failure.
    void close();

private:
    [[noreturn]] void fail();
    std::FILE* file_;
    int error_ = 0;
};

} // namespace deep::detail
