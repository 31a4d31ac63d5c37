#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/flatten_difference.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace deep {

std::vector<std::string> appendFlattenDifferences(const DeepImage& a, const DeepImage& b,
                                                  const FlattenDifferenceOptions& options,
                                                  std::vector<double>& errors) {
    if (a.dataWindow() != b.dataWindow())
        throw Error("flattenDifference: the images have different data windows");
    FlattenOptions o;
    o.depth = false;
    o.threads = options.threads;
    o.channels = options.channels;
    // The stats are not reported: a measure is no place to warn about its inputs' values (the
    // caller does, with value_check.h), and the warning would come twice.
    FlattenStats ignored;
    const FlatImage fa = flatten(a, o, &ignored);
    o.channels = fa.channelNames();
    const FlatImage fb = flatten(b, o, &ignored);
    const std::size_t first = errors.size(), pixels = fa.pixelCount();
    errors.resize(first + pixels, 0.0);
    double* error = errors.data() + first;
    for (int c = 0; c < fa.channelCount(); ++c)
        for (std::size_t p = 0; p < pixels; ++p)
            error[p] =
                std::max(error[p], std::fabs(double(fa.plane(c)[p]) - double(fb.plane(c)[p])));
    return fa.channelNames();
}

FlattenDifference summarizeFlattenDifferences(std::vector<double>& errors,
                                              std::vector<std::string> channels) {
    FlattenDifference d;
    d.channels = std::move(channels);
    d.pixels = errors.size();
    double sum = 0.0;
    for (double e : errors) {
        d.max = std::max(d.max, e);
        sum += e;
        d.differingPixels += e != 0.0;
    }
    if (d.pixels) {
        d.mean = sum / double(d.pixels);
        const std::size_t rank = std::size_t(std::ceil(0.99 * double(d.pixels))) - 1;
        std::nth_element(errors.begin(), errors.begin() + std::ptrdiff_t(rank), errors.end());
        d.p99 = errors[rank];
    }
    return d;
}

FlattenDifference flattenDifference(const DeepImage& a, const DeepImage& b,
                                    const FlattenDifferenceOptions& options) {
    std::vector<double> errors;
    std::vector<std::string> channels = appendFlattenDifferences(a, b, options, errors);
    return summarizeFlattenDifferences(errors, std::move(channels));
}

} // namespace deep
