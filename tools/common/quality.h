// --quality draft|preview|final: one option standing for several knobs. A preset only fills the
// options the command line left out, so explicit options always win.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace deeptools {

/// The preset names, fastest first; "final" is every tool's default setting or better.
inline const std::vector<std::string>& qualityNames() {
    static const std::vector<std::string> names{"draft", "preview", "final"};
    return names;
}

/// Adds --quality (one of qualityNames()) to `app`, storing the name in `quality`.
inline CLI::Option* addQualityOption(CLI::App& app, std::string& quality, const std::string& what) {
    return app.add_option("--quality", quality, "Preset: draft, preview or final (" + what + ")")
        ->check(CLI::IsMember(qualityNames()));
}

/// Sets `value` to `preset` unless `option` (e.g. "--samples") was given on the command line.
template <class T, class U>
void presetUnlessGiven(const CLI::App& app, const char* option, T& value, const U& preset) {
    if (app.count(option) == 0) value = T(preset);
}

} // namespace deeptools
