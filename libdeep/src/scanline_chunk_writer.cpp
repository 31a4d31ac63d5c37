#include "scanline_chunk_writer.h"

#include "zip_chunk.h"

#include <deep/error.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfVersion.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstring>

namespace deep::detail {

namespace {

// OpenEXR files are little-endian, as the machines this builds for.
static_assert(sizeof(float) == 4 && sizeof(Imath::half) == 2);

template <class T>
void put(std::vector<unsigned char>& out, std::size_t& at, T v) {
    std::memcpy(out.data() + at, &v, sizeof v);
    at += sizeof v;
}

// Names over 31 bytes need the long-names flag in the version field.
bool longNames(const Imf::Header& h) {
    for (auto it = h.begin(); it != h.end(); ++it)
        if (std::strlen(it.name()) > 31 || std::strlen(it.attribute().typeName()) > 31) return true;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it)
        if (std::strlen(it.name()) > 31) return true;
    return false;
}

} // namespace

bool ScanlineChunkWriter::handles(const Imf::Header& h) {
    return (h.compression() == Imf::NO_COMPRESSION || h.compression() == Imf::ZIPS_COMPRESSION) &&
           h.lineOrder() == Imf::INCREASING_Y && !h.hasTileDescription();
}

ScanlineChunkWriter::ScanlineChunkWriter(const std::string& path, Imf::Header header)
    : path_(path) {
    header.setType(Imf::DEEPSCANLINE);
    minY_ = nextY_ = header.dataWindow().min.y;
    maxY_ = header.dataWindow().max.y;
    header.setChunkCount(maxY_ - minY_ + 1);
    header.sanityCheck();
    zip_ = header.compression() == Imf::ZIPS_COMPRESSION;
    level_ = header.zipCompressionLevel();
    if (level_ < 1 || level_ > 9) level_ = 4;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
        fileBytes_.push_back(it.channel().type == Imf::HALF ? 2 : 4);
    chunkOffsets_.assign(std::size_t(maxY_ - minY_ + 1), 0);

    file_.open(path, std::ios::binary | std::ios::out | std::ios::trunc);
    if (!file_) throw Error(path + ": cannot open the file for writing");
    Imf::StdOFStream os(file_, path.c_str());
    int version = Imf::EXR_VERSION | Imf::NON_IMAGE_FLAG;
    if (longNames(header)) version |= Imf::LONG_NAMES_FLAG;
    const std::int32_t magic = Imf::MAGIC, v = version;
    file_.write(reinterpret_cast<const char*>(&magic), 4);
    file_.write(reinterpret_cast<const char*>(&v), 4);
    header.writeTo(os);
    tableAt_ = std::uint64_t(file_.tellp());
    const std::vector<char> zeros(chunkOffsets_.size() * 8, 0);
    file_.write(zeros.data(), std::streamsize(zeros.size()));
    position_ = tableAt_ + zeros.size();
    if (!file_) throw Error(path + ": cannot write the header");
}

ScanlineChunkWriter::~ScanlineChunkWriter() = default;

void ScanlineChunkWriter::serialize(Scratch& s, std::size_t first, std::size_t n,
                                    const std::vector<LineSource>& sources) const {
    std::size_t bytes = 0;
    for (std::size_t b : fileBytes_) bytes += b * n;
    s.raw.resize(bytes);
    std::size_t at = 0;
    for (const LineSource& src : sources) {
        const char* p = src.base + first * src.stride;
        switch (src.kind) {
        case LineSource::Copy32:
            if (src.stride == 4) {
                if (n) std::memcpy(s.raw.data() + at, p, n * 4);
                at += n * 4;
            } else {
                for (std::size_t i = 0; i < n; ++i, p += src.stride) {
                    std::memcpy(s.raw.data() + at, p, 4);
                    at += 4;
                }
            }
            break;
        case LineSource::FloatToHalf:
            for (std::size_t i = 0; i < n; ++i, p += src.stride) {
                float f;
                std::memcpy(&f, p, 4);
                put(s.raw, at, Imath::half(f).bits());
            }
            break;
        case LineSource::UintToFloat:
            for (std::size_t i = 0; i < n; ++i, p += src.stride) {
                std::uint32_t u;
                std::memcpy(&u, p, 4);
                put(s.raw, at, float(u));
            }
            break;
        }
    }
}

void ScanlineChunkWriter::encode(int y, Scratch& s, std::vector<unsigned char>& out, int width,
                                 const std::uint64_t* offsets,
                                 const std::vector<LineSource>& sources) const {
    // Sample count table: per pixel, the samples of the line up to and including it.
    s.table.resize(std::size_t(width) * 4);
    std::size_t at = 0;
    for (int x = 0; x < width; ++x) put(s.table, at, std::int32_t(offsets[x + 1] - offsets[0]));
    // Sample data: channel after channel, each the line's samples in pixel order.
    const std::size_t first = offsets[0], n = offsets[width] - first;
    serialize(s, first, n, sources);
    const std::size_t rawBytes = s.raw.size(), tableBytes = s.table.size();
    // Compressed in place; a part that does not shrink is stored raw, as OpenEXR stores it.
    std::size_t table = zip_ ? compressZip(s.table.data(), tableBytes, level_, s.work) : 0;
    if (zip_ && !table) {
        at = 0;
        for (int x = 0; x < width; ++x) put(s.table, at, std::int32_t(offsets[x + 1] - offsets[0]));
    }
    std::size_t data = zip_ ? compressZip(s.raw.data(), rawBytes, level_, s.work) : 0;
    if (zip_ && !data) serialize(s, first, n, sources);
    if (!table) table = tableBytes;
    if (!data) data = rawBytes;
    out.resize(28 + table + data);
    at = 0;
    put(out, at, std::int32_t(y));
    put(out, at, std::uint64_t(table));
    put(out, at, std::uint64_t(data));
    put(out, at, std::uint64_t(rawBytes));
    std::memcpy(out.data() + at, s.table.data(), table);
    if (data) std::memcpy(out.data() + at + table, s.raw.data(), data);
}

void ScanlineChunkWriter::writeLines(int y0, int y1, int width, const std::uint64_t* offsets,
                                     const std::vector<LineSource>& sources) {
    if (closed_ || y0 != nextY_ || y1 < y0 || y1 > maxY_)
        throw Error(path_ + ": lines written out of order");
    if (sources.size() != fileBytes_.size())
        throw Error(path_ + ": a block does not hold the file's channels");
    const std::size_t lines = std::size_t(y1 - y0 + 1);
    if (chunks_.size() < lines) chunks_.resize(lines);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, lines), [&](const auto& r) {
        std::unique_ptr<Scratch> s;
        {
            const std::lock_guard<std::mutex> lock(idleMutex_);
            if (!idle_.empty()) {
                s = std::move(idle_.back());
                idle_.pop_back();
            }
        }
        if (!s) s = std::make_unique<Scratch>();
        for (std::size_t l = r.begin(); l < r.end(); ++l)
            encode(y0 + int(l), *s, chunks_[l], width, offsets + l * std::size_t(width), sources);
        const std::lock_guard<std::mutex> lock(idleMutex_);
        idle_.push_back(std::move(s));
    });
    for (std::size_t l = 0; l < lines; ++l) {
        const auto& c = chunks_[l];
        chunkOffsets_[std::size_t(y0 + int(l) - minY_)] = position_;
        file_.write(reinterpret_cast<const char*>(c.data()), std::streamsize(c.size()));
        position_ += c.size();
    }
    if (!file_)
        throw Error(path_ + ": cannot write lines " + std::to_string(y0) + " to " +
                    std::to_string(y1) + " (disk full?)");
    nextY_ = y1 + 1;
}

void ScanlineChunkWriter::close() {
    if (closed_) return;
    closed_ = true;
    if (nextY_ != maxY_ + 1) throw Error(path_ + ": not every line was written");
    file_.seekp(std::streamoff(tableAt_));
    file_.write(reinterpret_cast<const char*>(chunkOffsets_.data()),
                std::streamsize(chunkOffsets_.size() * 8));
    file_.close();
    if (!file_) throw Error(path_ + ": cannot write the offset table");
}

} // namespace deep::detail
