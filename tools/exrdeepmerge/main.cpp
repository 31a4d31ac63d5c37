// exrdeepmerge: every sample of every input in one deep image, optionally with some inputs marked
// matte first (the paper's deferred holdout).
#include "atomic_output.h"
#include "cli.h"
#include "heap_policy.h"
#include "value_warning.h"

#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/merge.h>
#include <deep/stream_ops.h>

#include <memory>
#include <string>
#include <vector>

namespace {

struct Input {
    std::string path;
    bool matte = false;
};

} // namespace

int main(int argc, char** argv) {
    deeptools::mapLargeBlocksAlone();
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
    int zipLevel = -1;
    app.add_option("--zip-level", zipLevel,
                   "zlib level of the output's ZIPS compression: 1 fastest ... 9 smallest "
                   "(default OpenEXR's; docs/streaming.md measures the trade)")
        ->check(CLI::Range(1, 9));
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

        // Streamed: the inputs are read in lock-step, a few blocks of rows at a time.
        std::vector<std::unique_ptr<deep::DeepRowReader>> readers;
        std::vector<deep::MergeFileInput> streamed;
        for (const Input& in : inputs) {
            readers.push_back(std::make_unique<deep::DeepRowReader>(
                in.path, deeptools::readOptions(part, common.threads)));
            streamed.push_back({readers.back().get(), in.matte});
        }
        deep::MergeOptions mo;
        mo.tidy = tidy;
        mo.limits = limits;
        deeptools::Progress progress("exrdeepmerge", 0, common.quiet);
        progress.showRate("rows", deeptools::fileMegabytes(paths));
        deep::StreamOptions so;
        so.threads = common.threads;
        so.progress = deeptools::trimmingHeap(progress.callback());
        so.countValues = true;
        deep::WriteOptions wo;
        wo.threads = common.threads;
        wo.zipLevel = zipLevel;
        deeptools::writeAtomically(output, [&](const std::string& temp) {
            const deep::StreamReport report = deep::mergeFiles(streamed, temp, mo, wo, so);
            progress.finish();
            for (std::size_t k = 0; k < inputs.size(); ++k) {
                deeptools::warnHostileValues(
                    "exrdeepmerge", inputs[k].path, report.values[k],
                    tidy ? "repaired by --tidy as flatten reads them (docs/robustness.md)"
                         : "kept bit for bit (docs/robustness.md)");
            }
        });
        return 0;
    });
}
