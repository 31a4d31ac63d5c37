#include "value_warning.h"

#include <deep/value_check.h>

#include <cstdio>

namespace deeptools {

bool warnHostileValues(const std::string& tool, const std::string& file,
                       const deep::DeepImage& image, const std::string& treatment, int threads,
                       bool quiet) {
    return warnHostileValues(tool, file, deep::countValues(image, {threads, {}}), treatment, quiet);
}

bool warnHostileValues(const std::string& tool, const std::string& file,
                       const deep::ValueCounts& v, const std::string& treatment, bool quiet) {
    if (!v.anyRepaired() || quiet) return false;
    std::fprintf(stderr, "%s: warning: %s: %s; %s\n", tool.c_str(), file.c_str(),
                 v.describe().c_str(), treatment.c_str());
    return true;
}

} // namespace deeptools
