// exrdeepinfo's description of one deep part as JSON (the schema is in docs/exrdeepinfo.md). The
// text output is printed from the same object, so both always agree.
#pragma once

#include <deep/exr_io.h>
#include <deep/image_stats.h>

#include <OpenEXR/ImfChannelList.h>
#include <nlohmann/json.hpp>

#include <string>

namespace exrdeepinfo {

using Json = nlohmann::ordered_json;

inline const char* compressionName(Imf::Compression c) {
    static const char* names[] = {"none",  "rle", "zips", "zip",  "piz",
                                  "pxr24", "b44", "b44a", "dwaa", "dwab"};
    return c >= 0 && c < 10 ? names[c] : "unknown";
}

inline Json box(const deep::Box2i& b) {
    return {{"min", {b.min.x, b.min.y}}, {"max", {b.max.x, b.max.y}}};
}

// Every channel of the file, with the role libdeep gives it.
inline Json channels(const deep::DeepImage& image) {
    Json list = Json::array();
    for (auto it = image.header().channels().begin(); it != image.header().channels().end(); ++it) {
        const std::string name = it.name();
        Json c = {{"name", name},
                  {"type", deep::toString(deep::ChannelType(int(it.channel().type)))}};
        c["role"] = deep::fileChannelRole(image, name);
        const int i = image.findChannel(name);
        if (i >= 0 && image.channels()[std::size_t(i)].alpha >= 0)
            c["alpha"] = image.channels()[std::size_t(image.channels()[std::size_t(i)].alpha)].name;
        list.push_back(c);
    }
    return list;
}

inline Json describe(const std::string& file, const Json& parts, const deep::PartInfo& part,
                     int threads) {
    deep::ReadOptions ro;
    ro.part = part.index;
    ro.threads = threads;
    const deep::DeepImage image = deep::readDeepImage(file, ro);
    const deep::ImageStats s = deep::computeStats(image, {threads, {}});
    const bool sorted = s.measured.unsortedPixels == 0,
               disjoint = s.measured.overlappingPixels == 0;
    return {{"file", file},
            {"part", part.index},
            {"part_name", part.name},
            {"type", part.type},
            {"parts", parts},
            {"data_window", box(image.dataWindow())},
            {"display_window", box(image.displayWindow())},
            {"compression", compressionName(image.header().compression())},
            {"channels", channels(image)},
            {"pixels", s.pixels},
            {"samples", s.samples},
            {"pixels_with_samples", s.pixelsWithSamples},
            {"max_samples_per_pixel", s.maxSamplesPerPixel},
            {"mean_samples_per_pixel", s.meanSamplesPerPixel},
            {"mean_samples_per_nonempty_pixel", s.meanSamplesPerNonEmptyPixel},
            {"has_masks", s.hasMasks},
            {"hard_surface", s.hardSurface},
            {"volumetric", s.volumetric},
            {"matte", s.matte},
            {"additive", s.additive},
            {"partial_count", s.partialCount},
            {"unknown_flags", s.unknownFlags},
            {"point_samples", s.pointSamples},
            {"volume_samples", s.volumeSamples},
            {"bad_depth", s.badDepth},
            {"mask_coverage", s.maskCoverage},
            {"legacy_masks", s.legacyMasks()},
            {"full_masks", s.fullMasks()},
            {"tidy", sorted && disjoint},
            {"sorted", sorted},
            {"non_overlapping", disjoint},
            {"unsorted_pixels", s.measured.unsortedPixels},
            {"overlapping_pixels", s.measured.overlappingPixels},
            {"state_measured", deep::toString(s.measured.state)},
            {"state_claimed", deep::toString(s.claimed)},
            {"state_attribute", image.header().find("deepImageState") != image.header().end()}};
}

} // namespace exrdeepinfo
