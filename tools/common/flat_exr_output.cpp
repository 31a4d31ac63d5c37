// Flat EXR output through OpenEXR: float or half channels (Z stays float), ZIP compression.
#include "flat_exr.h"

#include <deep/error.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace deeptools {
namespace {

// OpenEXR writes the chunk offset table from the output file's destructor and drops any error
// there, and a small file sits entirely in a stream's buffer until it is closed: on a full disk
// that gave an empty file and success. This stream remembers a failure and is closed by hand.
class CheckedStream : public Imf::OStream {
public:
    explicit CheckedStream(const std::string& path)
        : Imf::OStream(path.c_str()), file_(std::fopen(path.c_str(), "wb")) {
        if (!file_) fail();
    }
    ~CheckedStream() override {
        if (file_) std::fclose(file_);
    }
    void write(const char c[], int n) override {
        if (std::fwrite(c, 1, std::size_t(n), file_) != std::size_t(n)) fail();
    }
    std::uint64_t tellp() override {
        const off_t at = ::ftello(file_);
        if (at < 0) fail();
        return std::uint64_t(at);
    }
    void seekp(std::uint64_t pos) override {
        if (::fseeko(file_, off_t(pos), SEEK_SET) != 0) fail();
    }
    /// Flushes and closes; throws the first failure.
    void close() {
        std::FILE* f = file_;
        file_ = nullptr;
        if (std::fflush(f) != 0 || std::ferror(f)) error_ = error_ ? error_ : errno;
        if (std::fclose(f) != 0) error_ = error_ ? error_ : errno;
        if (error_) throw std::runtime_error(std::string("cannot write: ") + std::strerror(error_));
    }

private:
    [[noreturn]] void fail() {
        if (!error_) error_ = errno ? errno : EIO;
        throw std::runtime_error(std::string("cannot write: ") + std::strerror(error_));
    }
    std::FILE* file_;
    int error_ = 0;
};

} // namespace

void writeFlatExr(const std::string& path, const deep::FlatImage& image, bool half) {
    try {
        const deep::Box2i& dw = image.dataWindow();
        Imf::Header header(image.displayWindow(), dw);
        header.compression() = Imf::ZIP_COMPRESSION;
        Imf::FrameBuffer fb;
        const std::size_t width = std::size_t(image.width());
        // OpenEXR converts types on input only: half channels are converted here first.
        std::vector<std::vector<Imath::half>> halves(std::size_t(image.channelCount()));
        for (int c = 0; c < image.channelCount(); ++c) {
            const std::string& name = image.channelNames()[std::size_t(c)];
            // Depth keeps float precision even in a half image.
            if (half && name != "Z") {
                std::vector<Imath::half>& h = halves[std::size_t(c)];
                h.assign(image.plane(c), image.plane(c) + image.pixelCount());
                header.channels().insert(name, Imf::Channel(Imf::HALF));
                fb.insert(name, Imf::Slice::Make(Imf::HALF, h.data(), dw, sizeof(Imath::half),
                                                 width * sizeof(Imath::half)));
            } else {
                header.channels().insert(name, Imf::Channel(Imf::FLOAT));
                fb.insert(name, Imf::Slice::Make(Imf::FLOAT, image.plane(c), dw, sizeof(float),
                                                 width * sizeof(float)));
            }
        }
        CheckedStream stream(path);
        {
            Imf::OutputFile out(stream, header);
            out.setFrameBuffer(fb);
            out.writePixels(image.height());
        }
        stream.close();
    } catch (const std::exception& e) {
        throw deep::Error(path + ": " + e.what());
    }
}

} // namespace deeptools
