// Summary figures: stats (computeStats), measure_state, count_values, and info (what
// `exrdeepinfo --json` prints for each deep part of a file, key for key).
#include "bindings.h"
#include "stats_class.h"

#include <deep/deep_state.h>
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/image_stats.h>
#include <deep/value_check.h>

#include <OpenEXR/ImfChannelList.h>

namespace pydeep {

namespace {

const char* compressionName(Imf::Compression c) {
    static const char* names[] = {"none",  "rle", "zips", "zip",  "piz",
                                  "pxr24", "b44", "b44a", "dwaa", "dwab"};
    return c >= 0 && c < 10 ? names[c] : "unknown";
}

py::dict box(const deep::Box2i& b) {
    py::dict d;
    py::list lo, hi;
    lo.append(b.min.x), lo.append(b.min.y), hi.append(b.max.x), hi.append(b.max.y);
    d["min"] = lo;
    d["max"] = hi;
    return d;
}

// Every channel of the file's header, with the role libdeep gives it (as exrdeepinfo).
py::list fileChannels(const deep::DeepImage& image) {
    py::list list;
    for (auto it = image.header().channels().begin(); it != image.header().channels().end(); ++it) {
        const std::string name = it.name();
        py::dict c;
        c["name"] = name;
        c["type"] = deep::toString(deep::ChannelType(int(it.channel().type)));
        c["role"] = deep::fileChannelRole(image, name);
        const int i = image.findChannel(name);
        if (i >= 0 && image.channels()[std::size_t(i)].alpha >= 0)
            c["alpha"] = image.channels()[std::size_t(image.channels()[std::size_t(i)].alpha)].name;
        list.append(c);
    }
    return list;
}

py::dict describe(const std::string& file, const py::list& parts, const deep::PartInfo& part,
                  int threads) {
    deep::ReadOptions ro;
    ro.part = part.index;
    ro.threads = threads;
    deep::DeepImage image;
    deep::ImageStats s;
    {
        py::gil_scoped_release release;
        image = deep::readDeepImage(file, ro);
        s = deep::computeStats(image, {threads, {}});
    }
    const bool sorted = s.measured.unsortedPixels == 0,
               disjoint = s.measured.overlappingPixels == 0;
    py::dict d;
    d["file"] = file;
    d["part"] = part.index;
    d["part_name"] = part.name;
    d["type"] = part.type;
    d["parts"] = parts;
    d["data_window"] = box(image.dataWindow());
    d["display_window"] = box(image.displayWindow());
    d["compression"] = compressionName(image.header().compression());
    d["channels"] = fileChannels(image);
    d["pixels"] = s.pixels;
    d["samples"] = s.samples;
    d["pixels_with_samples"] = s.pixelsWithSamples;
    d["max_samples_per_pixel"] = s.maxSamplesPerPixel;
    d["mean_samples_per_pixel"] = s.meanSamplesPerPixel;
    d["mean_samples_per_nonempty_pixel"] = s.meanSamplesPerNonEmptyPixel;
    d["has_masks"] = s.hasMasks;
    d["hard_surface"] = s.hardSurface;
    d["volumetric"] = s.volumetric;
    d["matte"] = s.matte;
    d["additive"] = s.additive;
    d["partial_count"] = s.partialCount;
    d["unknown_flags"] = s.unknownFlags;
    d["point_samples"] = s.pointSamples;
    d["volume_samples"] = s.volumeSamples;
    d["bad_depth"] = s.badDepth;
    d["mask_coverage"] =
        py::cast(std::vector<std::uint64_t>(s.maskCoverage.begin(), s.maskCoverage.end()));
    d["legacy_masks"] = s.legacyMasks();
    d["full_masks"] = s.fullMasks();
    d["tidy"] = sorted && disjoint;
    d["sorted"] = sorted;
    d["non_overlapping"] = disjoint;
    d["unsorted_pixels"] = s.measured.unsortedPixels;
    d["overlapping_pixels"] = s.measured.overlappingPixels;
    d["state_measured"] = deep::toString(s.measured.state);
    d["state_claimed"] = deep::toString(s.claimed);
    d["state_attribute"] = image.header().find("deepImageState") != image.header().end();
    return d;
}

// The deep parts `part` chooses (None: every deep part), described; the same choice and errors
// as exrdeepinfo.
py::list info(py::object path, py::object part, int threads) {
    const std::string file = pathArg(path);
    std::vector<deep::PartInfo> parts;
    {
        py::gil_scoped_release release;
        parts = deep::listParts(file);
    }
    py::list list;
    for (const deep::PartInfo& p : parts) {
        py::dict d;
        d["index"] = p.index;
        d["name"] = p.name;
        d["type"] = p.type;
        d["deep"] = p.deep;
        list.append(d);
    }
    std::string partArg;
    if (py::isinstance<py::int_>(part) && !py::isinstance<py::bool_>(part))
        partArg = std::to_string(part.cast<int>());
    else if (py::isinstance<py::str>(part))
        partArg = part.cast<std::string>();
    else if (!part.is_none())
        argError("part", "expected None, a part index (int) or a name (str)");
    const bool byIndex = py::isinstance<py::int_>(part);
    std::vector<deep::PartInfo> chosen;
    for (const deep::PartInfo& p : parts)
        if (part.is_none() ? p.deep
            : byIndex      ? std::to_string(p.index) == partArg
                           : p.name == partArg)
            chosen.push_back(p);
    if (chosen.empty())
        throw deep::Error(
            file + (part.is_none() ? ": not a deep image (no deep part)" : ": no part " + partArg));
    if (!chosen[0].deep)
        throw deep::Error(file + ": part " + partArg + " is not a deep image (type " +
                          chosen[0].type + ")");
    py::list out;
    for (const deep::PartInfo& p : chosen) out.append(describe(file, list, p, threads));
    return out;
}

} // namespace

void bindStats(py::module_& m) {
    StatsClass<deep::StateReport>(m, "StateReport",
                                  "What a deep image's sample order actually is "
                                  "(C++ deep::StateReport).")
        .field("unsorted_pixels", &deep::StateReport::unsortedPixels,
               "pixels whose samples are not in (Z, ZBack) order")
        .field("overlapping_pixels", &deep::StateReport::overlappingPixels,
               "pixels with two samples whose depth ranges overlap or coincide")
        .computed(
            "state", [](const deep::StateReport& r) { return deep::toString(r.state); },
            "the strongest true claim: 'messy', 'sorted', 'non-overlapping' or 'tidy'")
        .finish();

    StatsClass<deep::ImageStats>(m, "ImageStats",
                                 "Summary figures of a deep image as exrdeepinfo prints them "
                                 "(C++ deep::ImageStats).")
        .field("pixels", &deep::ImageStats::pixels, "data window area")
        .field("samples", &deep::ImageStats::samples)
        .field("pixels_with_samples", &deep::ImageStats::pixelsWithSamples)
        .field("max_samples_per_pixel", &deep::ImageStats::maxSamplesPerPixel)
        .field("mean_samples_per_pixel", &deep::ImageStats::meanSamplesPerPixel)
        .field("mean_samples_per_non_empty_pixel", &deep::ImageStats::meanSamplesPerNonEmptyPixel)
        .field("has_masks", &deep::ImageStats::hasMasks)
        .field("hard_surface", &deep::ImageStats::hardSurface, "flag 0x01")
        .field("volumetric", &deep::ImageStats::volumetric, "without flag 0x01")
        .field("matte", &deep::ImageStats::matte, "flag 0x02")
        .field("additive", &deep::ImageStats::additive, "flag 0x04")
        .field("partial_count", &deep::ImageStats::partialCount, "a non-zero count in 0xFF00")
        .field("unknown_flags", &deep::ImageStats::unknownFlags)
        .field("point_samples", &deep::ImageStats::pointSamples, "zback == z")
        .field("volume_samples", &deep::ImageStats::volumeSamples, "zback > z")
        .field("bad_depth", &deep::ImageStats::badDepth, "NaN depth or zback < z")
        .computed(
            "mask_coverage",
            [](const deep::ImageStats& s) {
                return std::vector<std::uint64_t>(s.maskCoverage.begin(), s.maskCoverage.end());
            },
            "samples by number of mask bits set (index 0: mask 0, legacy)")
        .computed("legacy_masks", &deep::ImageStats::legacyMasks)
        .computed("full_masks", &deep::ImageStats::fullMasks)
        .field("measured", &deep::ImageStats::measured, "StateReport: what the samples are")
        .computed(
            "claimed", [](const deep::ImageStats& s) { return deep::toString(s.claimed); },
            "what the image says (its state)")
        .finish();

    StatsClass<deep::ValueCounts>(m, "ValueCounts",
                                  "Numerically hostile values of a deep image, per kind "
                                  "(C++ deep::ValueCounts).")
        .field("samples", &deep::ValueCounts::samples)
        .field("non_finite", &deep::ValueCounts::nonFinite, "NaN or infinite colour/alpha values")
        .field("alpha_negative", &deep::ValueCounts::alphaNegative)
        .field("alpha_above_one", &deep::ValueCounts::alphaAboveOne)
        .field("nan_depth", &deep::ValueCounts::nanDepth)
        .field("reversed_depth", &deep::ValueCounts::reversedDepth, "zback < z")
        .field("infinite_depth", &deep::ValueCounts::infiniteDepth)
        .field("negative_depth", &deep::ValueCounts::negativeDepth, "finite z < 0 (legal)")
        .field("denormal", &deep::ValueCounts::denormal)
        .computed("any_repaired", &deep::ValueCounts::anyRepaired)
        .finish()
        .def("describe", &deep::ValueCounts::describe);

    m.def(
        "stats",
        [](const ImagePtr& image, int threads) {
            py::gil_scoped_release release;
            return deep::computeStats(*image, {threads, {}});
        },
        py::arg("image"), py::kw_only(), py::arg("threads") = 0,
        "Every figure of ImageStats (sample counts, flags, mask coverage, depth kinds, sample "
        "order). threads: 0 = all cores; the result does not depend on it.");
    m.def(
        "measure_state",
        [](const ImagePtr& image, int threads) {
            py::gil_scoped_release release;
            return deep::measureState(*image, {threads, {}});
        },
        py::arg("image"), py::kw_only(), py::arg("threads") = 0,
        "The sample order the samples actually have (StateReport).");
    m.def(
        "count_values",
        [](const ImagePtr& image, int threads) {
            py::gil_scoped_release release;
            return deep::countValues(*image, {threads, {}});
        },
        py::arg("image"), py::kw_only(), py::arg("threads") = 0,
        "Counts NaN/infinite values, alphas outside [0, 1] and bad depths (ValueCounts).");
    m.def("info", &info, py::arg("path"), py::arg("part") = py::none(), py::kw_only(),
          py::arg("threads") = 0,
          "What `exrdeepinfo --json` prints, as a list of dicts (one a deep part described, the "
          "same keys and values; docs/exrdeepinfo.md). part: None (every deep part), an index "
          "or a name. Raises Error as exrdeepinfo fails.");
}

} // namespace pydeep
