#include "checked_stream.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace deep::detail {

CheckedStream::CheckedStream(const std::string& path)
    : Imf::OStream(path.c_str()), file_(std::fopen(path.c_str(), "wb")) {
    if (!file_) fail();
}

CheckedStream::~CheckedStream() {
    if (file_) std::fclose(file_);
}

void CheckedStream::write(const char c[], int n) {
    if (std::fwrite(c, 1, std::size_t(n), file_) != std::size_t(n)) fail();
}

std::uint64_t CheckedStream::tellp() {
    const off_t at = ::ftello(file_);
    if (at < 0) fail();
    return std::uint64_t(at);
}

void CheckedStream::seekp(std::uint64_t pos) {
    if (::fseeko(file_, off_t(pos), SEEK_SET) != 0) fail();
}

void CheckedStream::close() {
    std::FILE* f = file_;
    file_ = nullptr;
    if (std::fflush(f) != 0 || std::ferror(f)) error_ = error_ ? error_ : errno;
    if (std::fclose(f) != 0) error_ = error_ ? error_ : errno;
    if (error_) throw std::runtime_error(std::string("cannot write: ") + std::strerror(error_));
}

void CheckedStream::fail() {
    if (!error_) error_ = errno ? errno : EIO;
    throw std::runtime_error(std::string("cannot write: ") + std::strerror(error_));
}

} // namespace deep::detail
