// exrdeepmerge: every sample of every input in one deep image, optionally with some inputs marked
// matte first (the paper's deferred holdout).
#include "atomic_output.h"
#include "cli.h"
#include "value_warning.h"

#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flag_edit.h>
#include <deep/merge.h>
#include <deep/tidy.h>

#include <string>
#include <vector>

namespace {

struct Input {
    std::string path;
    bool matte = false;
};

} // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "Merges deep OpenEXR images. Every sample of every input is kept with its subpixel "
        "mask and flags; each pixel's samples are sorted by depth (ties by a fixed order on "
        "all their bits), so the result does not depend on the order of the inputs, except "
        "for header attributes, which come from the first input. Channels are the union of "
        "the inputs' channels; a channel an input lacks is 0 in its samples. An input given "
        "as --matte FILE is marked matte before the merge: flattening the result then cuts "
        "the other inputs out wherever it lies in front of them, and shows nothing of its own.",
        "exrdeepmerge"};
    deeptools::setUpApp(app, "exrdeepmerge fg.exr --matte bg.exr -o merged.exr");
    deeptools::CommonOptions common;
    std::vector<std::string> plain, mattes;
    std::string output, part;
    bool tidy = false;
    CLI::Option* plainOpt = app.add_option("inputs", plain, "Deep EXR inputs");
    CLI::Option* matteOpt =
        app.add_option("--matte", mattes,
                       "The next input: its samples are all marked matte (repeatable)")
            ->allow_extra_args(false);
    app.add_option("-o,--output", output, "Output deep EXR")->required();
    app.add_option("--part", part, "Part index or name to read from every input (default 0)");
    app.add_flag("--tidy", tidy, "Make the result tidy: overlaps split, sorted, non-overlapping");
    deep::WorkLimits limits;
    deeptools::addWorkLimitOptions(app, limits);
    deeptools::addCommonOptions(app, common, true, true);

    return deeptools::runTool(app, argc, argv, &common, [&] {
        // The inputs in command-line order: the first one gives the header.
        std::vector<Input> inputs;
        std::size_t nextPlain = 0, nextMatte = 0;
        for (const CLI::Option* opt : app.parse_order()) {
            if (opt == plainOpt && nextPlain < plain.size())
                inputs.push_back({plain[nextPlain++], false});
            if (opt == matteOpt && nextMatte < mattes.size())
                inputs.push_back({mattes[nextMatte++], true});
        }
        if (inputs.empty()) throw deep::Error("no inputs given (see --help)");
        std::vector<std::string> paths;
        for (const Input& in : inputs) paths.push_back(in.path);
        deeptools::checkOutput(output, paths, common.force);

        std::vector<deep::DeepImage> images;
        images.reserve(inputs.size());
        for (const Input& in : inputs) {
            images.push_back(
                deep::readDeepImage(in.path, deeptools::readOptions(part, common.threads)));
            deeptools::warnHostileValues(
                "exrdeepmerge", in.path, images.back(),
                tidy ? "repaired by --tidy as flatten reads them (docs/robustness.md)"
                     : "kept bit for bit (docs/robustness.md)",
                common.threads);
            if (in.matte) deep::setMatte(images.back(), true, {{}, common.threads});
        }
        std::vector<const deep::DeepImage*> pointers;
        for (const deep::DeepImage& im : images) pointers.push_back(&im);
        deep::MergeOptions mo;
        mo.threads = common.threads;
        deeptools::Progress progress(tidy ? "exrdeepmerge (merge)" : "exrdeepmerge", 0,
                                     common.quiet);
        mo.progress = progress.callback();
        deep::DeepImage merged = deep::merge(pointers, mo);
        progress.finish();
        if (tidy) {
            // What tidy repaired is already reported per input above.
            deeptools::Progress tidying("exrdeepmerge (tidy)", 0, common.quiet);
            deep::TidyOptions t;
            t.threads = common.threads;
            t.limits = limits;
            t.progress = tidying.callback();
            deep::TidyStats ts;
            merged = deeptools::namingFile("the merge of the inputs",
                                           [&] { return deep::tidy(merged, t, &ts); });
        }

        deep::WriteOptions wo;
        wo.threads = common.threads;
        deeptools::writeAtomically(
            output, [&](const std::string& temp) { deep::writeDeepImage(temp, merged, wo); });
        return 0;
    });
}
