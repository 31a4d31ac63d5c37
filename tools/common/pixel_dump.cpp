#include "pixel_dump.h"

#include <deep/crop.h>
#include <deep/error.h>
#include <deep/flatten.h>

#include <algorithm>
#include <cstdio>
#include <numeric>
#include <vector>

namespace deeptools {

namespace {

std::string windowText(const deep::Box2i& w) {
    return "(" + std::to_string(w.min.x) + " " + std::to_string(w.min.y) + ") - (" +
           std::to_string(w.max.x) + " " + std::to_string(w.max.y) + ")";
}

std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

std::string text(const PixelJson& v) {
    if (v.is_null()) return "inf";
    if (v.is_number_float()) return number(v.get<double>());
    return v.dump();
}

PixelJson flattenPixel(const deep::DeepImage& crop, bool legacy, int threads) {
    deep::FlattenOptions fo;
    fo.filter = deep::PixelFilter::Box;
    fo.legacy = legacy;
    fo.threads = threads;
    const deep::FlatImage flat = deep::flatten(crop, fo);
    PixelJson values = PixelJson::object();
    const auto& dw = flat.dataWindow();
    for (int c = 0; c < flat.channelCount(); ++c)
        values[flat.channelNames()[std::size_t(c)]] = flat.at(c, dw.min.x, dw.min.y);
    return values;
}

} // namespace

Imath::V2i parsePixel(const std::string& t) {
    int x = 0, y = 0, used = 0;
    if (std::sscanf(t.c_str(), "%d,%d%n", &x, &y, &used) != 2 || used != int(t.size()))
        throw deep::Error("--pixel: expected X,Y (two integers), got \"" + t + "\"");
    return {x, y};
}

std::array<std::string, 8> maskRows(deep::Mask mask) {
    std::array<std::string, 8> rows;
    for (int row = 0; row < 8; ++row) {
        const int sy = 7 - row;
        for (int sx = 0; sx < 8; ++sx)
            rows[std::size_t(row)] +=
                deep::coversSubpixel(mask, deep::subpixelIndex(sx, sy)) ? '#' : '.';
    }
    return rows;
}

std::string flagNames(deep::Flags f) {
    std::string s = deep::isHardSurface(f) ? "hard-surface" : "volumetric";
    if (deep::isMatte(f)) s += " matte";
    if (deep::isAdditive(f)) s += " additive";
    if (deep::partialCount(f)) s += " partial=" + std::to_string(deep::partialCount(f));
    if (f & ~deep::kFlagsKnown) {
        char buf[16];
        std::snprintf(buf, sizeof buf, "0x%x", unsigned(f & ~deep::kFlagsKnown));
        s += std::string(" unknown=") + buf;
    }
    return s;
}

PixelJson pixelDump(const deep::DeepImage& image, int x, int y, int threads) {
    if (!image.contains(x, y))
        throw deep::Error("pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                          ") is outside the data window " + windowText(image.dataWindow()));
    const deep::SampleRange r = image.samples(x, y);
    std::vector<std::size_t> order(r.count);
    std::iota(order.begin(), order.end(), r.begin);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const float za = image.zFront()[a], zb = image.zFront()[b];
        if (za != zb) return za < zb;
        return image.zBack()[a] < image.zBack()[b];
    });
    const int alpha = image.findChannel("A");
    PixelJson samples = PixelJson::array();
    for (std::size_t i : order) {
        const deep::Mask m = image.masks()[i];
        const deep::Flags f = image.flags()[i];
        PixelJson chans = PixelJson::object(), ids = PixelJson::object();
        for (int c = 0; c < image.channelCount(); ++c) {
            const deep::Channel& ch = image.channels()[std::size_t(c)];
            if (ch.role == deep::ChannelRole::Id)
                ids[ch.name] = image.uintData(c)[i];
            else
                chans[ch.name] = image.channelData(c)[i];
        }
        char hex[24];
        std::snprintf(hex, sizeof hex, "0x%016llx", static_cast<unsigned long long>(m));
        samples.push_back(
            {{"file_index", i - r.begin},
             {"Z", image.zFront()[i]},
             {"ZBack", image.zBack()[i]},
             {"alpha", alpha >= 0 ? PixelJson(image.channelData(alpha)[i]) : PixelJson()},
             {"channels", chans},
             {"id", ids},
             {"flags", f},
             {"flag_names", flagNames(f)},
             {"hard_surface", deep::isHardSurface(f)},
             {"matte", deep::isMatte(f)},
             {"additive", deep::isAdditive(f)},
             {"partial_count", deep::partialCount(f)},
             {"mask", hex},
             {"legacy_mask", m == deep::kMaskEmpty},
             {"coverage", deep::coverage(m)},
             {"mask_rows", maskRows(m)}});
    }
    const deep::DeepImage crop = deep::cropBox(image, deep::Box2i({x, y}, {x, y}), {threads, {}});
    const auto& dw = image.dataWindow();
    return {{"x", x},
            {"y", y},
            {"data_window", {{"min", {dw.min.x, dw.min.y}}, {"max", {dw.max.x, dw.max.y}}}},
            {"mask_rows_order", "top row first (sy = 7 .. 0), as the image shows it"},
            {"sample_count", r.count},
            {"samples", samples},
            {"flattened", flattenPixel(crop, false, threads)},
            {"flattened_legacy", flattenPixel(crop, true, threads)}};
}

std::string pixelText(const PixelJson& d) {
    std::string out = "pixel (" + text(d["x"]) + ", " + text(d["y"]) +
                      "): " + text(d["sample_count"]) + " sample" +
                      (d["sample_count"] == 1 ? "" : "s") +
                      " in depth order; masks top row first, as the image shows it (# covered)\n";
    int n = 0;
    for (const PixelJson& s : d["samples"]) {
        out += "  sample " + std::to_string(n++) + " (file order " + text(s["file_index"]) +
               "): Z " + text(s["Z"]) + "  ZBack " + text(s["ZBack"]);
        for (const auto& [name, v] : s["channels"].items()) out += "  " + name + " " + text(v);
        for (const auto& [name, v] : s["id"].items()) out += "  " + name + " " + text(v);
        char bits[16];
        std::snprintf(bits, sizeof bits, "0x%04x", s["flags"].get<unsigned>());
        out += "\n    flags " + std::string(bits) + " " + s["flag_names"].get<std::string>() +
               "  mask " + s["mask"].get<std::string>() +
               (s["legacy_mask"].get<bool>() ? " (legacy: whole pixel)" : "") + "  coverage " +
               text(s["coverage"]) + "\n";
        for (const PixelJson& row : s["mask_rows"]) out += "      " + row.get<std::string>() + "\n";
    }
    for (const char* key : {"flattened", "flattened_legacy"}) {
        out += std::string("  ") + (key[9] ? "flattened, legacy:" : "flattened:        ");
        for (const auto& [name, v] : d[key].items()) out += "  " + name + " " + text(v);
        out += "\n";
    }
    return out;
}

} // namespace deeptools
