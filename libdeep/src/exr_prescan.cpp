// The header walk follows the OpenEXR file layout: magic number, version word, then one header
// (single part) or a list of headers ended by an empty one (multi-part), each a list of
// attributes "name\0type\0" + int32 size + value ended by an empty name, then each part's chunk
// offset table (one uint64 a chunk).
#include "exr_prescan.h"

#include <deep/error.h>
#include <deep/exr_io.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace deep::detail {
namespace {

constexpr std::uint32_t kMagic = 20000630;
constexpr std::uint32_t kTiledFlag = 0x200, kLongNamesFlag = 0x400, kMultiPartFlag = 0x1000;

class Reader {
public:
    Reader(std::ifstream& in, std::uint64_t size, const std::string& path)
        : in_(in), size_(size), path_(path) {}

    std::uint64_t left() const { return size_ - at_; }

    [[noreturn]] void fail(const std::string& reason) const {
        throw Error(path_ + ": damaged header: " + reason);
    }

    void read(void* dst, std::uint64_t n, const char* what) {
        if (n > left()) fail(std::string("the file ends inside ") + what);
        in_.read(static_cast<char*>(dst), std::streamsize(n));
        if (!in_) fail(std::string("cannot read ") + what);
        at_ += n;
    }
    void skip(std::uint64_t n, const char* what) {
        if (n > left()) fail(std::string("the file ends inside ") + what);
        in_.seekg(std::streamoff(n), std::ios::cur);
        at_ += n;
    }
    template <typename T>
    T value(const char* what) {
        unsigned char b[sizeof(T)];
        read(b, sizeof b, what);
        std::uint64_t v = 0; // little-endian in the file
        for (std::size_t i = 0; i < sizeof b; ++i) v |= std::uint64_t(b[i]) << (8 * i);
        T t;
        if constexpr (sizeof(T) == 8) {
            t = T(v);
        } else {
            const auto narrow = std::uint32_t(v);
            std::memcpy(&t, &narrow, sizeof t);
        }
        return t;
    }
    // A NUL-terminated name of at most `max` characters.
    std::string name(std::size_t max, const char* what) {
        std::string s;
        for (;;) {
            char c;
            read(&c, 1, what);
            if (c == '\0') return s;
            if (s.size() == max)
                fail(std::string(what) + " longer than " + std::to_string(max) + " characters");
            s.push_back(c);
        }
    }

private:
    std::ifstream& in_;
    std::uint64_t size_, at_ = 0;
    const std::string& path_;
};

// What the offset table of one part needs from its header.
struct PartFacts {
    bool hasWindow = false, hasTiles = false, hasCompression = false, hasChunkCount = false;
    std::int32_t window[4] = {0, 0, 0, 0}; // xMin, yMin, xMax, yMax
    std::uint32_t tileX = 0, tileY = 0;
    int compression = 0;
    std::int32_t chunkCount = 0;
    std::string type;
};

// The value size of OpenEXR 3.1's fixed-size attribute types (which read that many bytes whatever
// the size field says), or -1 for the others.
int fixedSize(const std::string& type) {
    static const struct {
        const char* name;
        int bytes;
    } kTypes[] = {{"box2i", 16},
                  {"box2f", 16},
                  {"compression", 1},
                  {"chromaticities", 32},
                  {"deepImageState", 1},
                  {"double", 8},
                  {"envmap", 1},
                  {"float", 4},
                  {"int", 4},
                  {"keycode", 28},
                  {"lineOrder", 1},
                  {"m33f", 36},
                  {"m33d", 72},
                  {"m44f", 64},
                  {"m44d", 128},
                  {"rational", 8},
                  {"tiledesc", 9},
                  {"timecode", 8},
                  {"v2i", 8},
                  {"v2f", 8},
                  {"v2d", 16},
                  {"v3i", 12},
                  {"v3f", 12},
                  {"v3d", 24}};
    for (const auto& t : kTypes)
        if (type == t.name) return t.bytes;
    return -1;
}

// Checks one attribute's value against its declared size, reading what the offset table needs.
// OpenEXR's C++ reader trusts the size field only for some types (string, opaque...) and reads
// others by their own structure; a value whose structure and size field disagree would put
// OpenEXR and this walk at different places in the file, so it is refused here.
void attribute(Reader& r, const std::string& name, const std::string& type, std::int32_t size,
               std::size_t maxName, PartFacts& part) {
    const std::string what = "attribute '" + name + "'";
    if (size < 0) r.fail(what + " has a negative size");
    if (std::uint64_t(size) > r.left())
        r.fail(what + " claims " + std::to_string(size) + " bytes, more than the " +
               std::to_string(r.left()) + " left in the file");
    const std::uint64_t n = std::uint64_t(size);
    const int fixed = fixedSize(type);
    if (fixed >= 0 && n != std::uint64_t(fixed))
        r.fail(what + " of type " + type + " has " + std::to_string(n) + " bytes, not " +
               std::to_string(fixed));
    if (type == "chlist") {
        // Entries "name\0" + 16 bytes, ended by an empty name, filling the size exactly.
        std::uint64_t used = 0;
        for (;;) {
            if (used >= n) r.fail(what + ": channel list longer than its size");
            const std::uint64_t before = r.left();
            const std::string channel = r.name(maxName < 255 ? 255 : maxName, "a channel name");
            used += before - r.left();
            if (channel.empty()) break;
            if (n - used < 16) r.fail(what + ": channel list longer than its size");
            r.skip(16, "a channel list");
            used += 16;
        }
        if (used != n) r.fail(what + ": channel list shorter than its size");
    } else if (type == "preview") {
        // OpenEXR allocates width * height pixels before reading them.
        if (n < 8) r.fail(what + ": a preview of " + std::to_string(n) + " bytes");
        const auto w = r.value<std::uint32_t>("a preview"), h = r.value<std::uint32_t>("a preview");
        if (std::uint64_t(w) * h * 4 != n - 8)
            r.fail(what + ": a " + std::to_string(w) + "x" + std::to_string(h) + " preview in " +
                   std::to_string(n) + " bytes");
        r.skip(n - 8, "a preview");
    } else if (type == "stringvector") {
        // Each string has its own length, allocated before it is read.
        std::uint64_t used = 0;
        while (used < n) {
            if (n - used < 4) r.fail(what + ": a string length cut short");
            const auto len = r.value<std::int32_t>("a string vector");
            used += 4;
            if (len < 0 || std::uint64_t(len) > n - used)
                r.fail(what + ": a string longer than the attribute");
            r.skip(std::uint64_t(len), "a string vector");
            used += std::uint64_t(len);
        }
    } else if (type == "floatvector" && n % 4 != 0) {
        r.fail(what + ": a float vector of " + std::to_string(n) + " bytes");
    } else if (name == "dataWindow" && type == "box2i") {
        for (auto& v : part.window) v = r.value<std::int32_t>("dataWindow");
        part.hasWindow = true;
    } else if (name == "tiles" && type == "tiledesc") {
        part.tileX = r.value<std::uint32_t>("tiles");
        part.tileY = r.value<std::uint32_t>("tiles");
        r.skip(1, "tiles");
        part.hasTiles = true;
    } else if (name == "compression" && type == "compression") {
        unsigned char c;
        r.read(&c, 1, "compression");
        part.compression = c;
        part.hasCompression = true;
    } else if (name == "chunkCount" && type == "int") {
        part.chunkCount = r.value<std::int32_t>("chunkCount");
        part.hasChunkCount = true;
    } else if (name == "type" && type == "string" && n <= 64) {
        part.type.resize(n);
        r.read(part.type.data(), n, "type");
    } else {
        r.skip(n, what.c_str()); // string, floatvector, idmanifest, unknown (opaque): size bytes
    }
}

int linesPerChunk(int compression) {
    switch (compression) {
    case 0:
    case 1:
    case 2:
        return 1; // NONE, RLE, ZIPS
    case 3:
    case 5:
        return 16; // ZIP, PXR24
    case 4:
    case 6:
    case 7:
    case 8:
        return 32; // PIZ, B44, B44A, DWAA
    case 9:
        return 256; // DWAB
    default:
        return 0; // unknown: OpenEXR refuses it
    }
}

// The least number of chunks the part's offset table holds (level 0 only for mip/rip-mapped parts);
// 0 when the header is too broken to say, which OpenEXR then reports itself.
std::uint64_t minimumChunks(const PartFacts& p, bool multiPart, bool tiledFlag) {
    if (multiPart) return p.hasChunkCount && p.chunkCount > 0 ? std::uint64_t(p.chunkCount) : 0;
    if (!p.hasWindow) return 0;
    const std::int64_t w = std::int64_t(p.window[2]) - p.window[0] + 1;
    const std::int64_t h = std::int64_t(p.window[3]) - p.window[1] + 1;
    if (w <= 0 || h <= 0) return 0;
    const bool tiled = p.type.empty() ? tiledFlag : p.type == "tiledimage" || p.type == "deeptile";
    if (tiled) {
        if (!p.hasTiles || p.tileX == 0 || p.tileY == 0) return 0;
        return std::uint64_t((w + p.tileX - 1) / p.tileX) *
               std::uint64_t((h + p.tileY - 1) / p.tileY);
    }
    const int lines = p.hasCompression ? linesPerChunk(p.compression) : 1;
    return lines ? std::uint64_t((h + lines - 1) / lines) : 0;
}

} // namespace

void prescanExrFile(const std::string& path) {
    requireRegularFile(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) return; // OpenEXR names the reason (no such file, permission)
    in.seekg(0, std::ios::end);
    const std::streamoff end = in.tellg();
    in.seekg(0, std::ios::beg);
    if (end < 8) return;
    Reader r(in, std::uint64_t(end), path);
    if (r.value<std::uint32_t>("the magic number") != kMagic) return; // not EXR: OpenEXR says so
    const std::uint32_t version = r.value<std::uint32_t>("the version");
    const bool multiPart = version & kMultiPartFlag;
    const std::size_t maxName = version & kLongNamesFlag ? 255 : 31;

    std::uint64_t chunks = 0;
    for (int part = 0;; ++part) {
        PartFacts facts;
        int attributes = 0;
        for (;; ++attributes) {
            const std::string name = r.name(maxName, "an attribute name");
            if (name.empty()) break;
            const std::string type = r.name(maxName, "an attribute type name");
            attribute(r, name, type, r.value<std::int32_t>("an attribute size"), maxName, facts);
        }
        // A multi-part file ends its headers with an empty one.
        if (multiPart && attributes == 0) break;
        chunks += minimumChunks(facts, multiPart, version & kTiledFlag);
        if (!multiPart) break;
    }
    if (chunks > r.left() / 8)
        r.fail("the offset tables need " + std::to_string(chunks) + " entries (" +
               std::to_string(chunks * 8) + " bytes), more than the " + std::to_string(r.left()) +
               " bytes left in the file");
}

} // namespace deep::detail
