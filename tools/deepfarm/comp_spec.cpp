#include "comp_spec.h"

#include "frame_range.h"
#include "job_scripts.h"

#include <deep/error.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>

namespace deepfarm {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

const std::map<std::string, std::string> kTools = {{"holdout", "exrdeepholdout"},
                                                   {"merge", "exrdeepmerge"},
                                                   {"collapse", "exrdeepcollapse"},
                                                   {"defocus", "exrdeepdefocus"},
                                                   {"flatten", "exrdeepflatten"}};

bool goodName(const std::string& s) {
    return !s.empty() && s.size() <= 64 &&
           s.find_first_not_of(
               "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") ==
               std::string::npos;
}

struct Checker {
    std::string file;
    [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
        throw deep::Error(file + ": " + where + ": " + problem);
    }
};

} // namespace

CompSpec readCompSpec(const std::string& path) {
    CompSpec spec;
    spec.file = fs::absolute(path).lexically_normal().string();
    const Checker c{spec.file};
    std::ifstream in(spec.file);
    if (!in) throw deep::Error(spec.file + ": cannot open the comp spec");
    const Json j = Json::parse(in, nullptr, false);
    if (j.is_discarded()) throw deep::Error(spec.file + ": not valid JSON");
    if (!j.is_object()) c.fail("top level", "expected an object with \"elements\" and \"steps\"");
    for (const auto& [key, value] : j.items())
        if (key != "elements" && key != "steps")
            c.fail(key, "unknown key (a spec has \"elements\" and \"steps\")");

    // Each element: deep (a file or an earlier deep step) or flat (a flatten's output).
    std::map<std::string, bool> deepElements = {{"render", true}};
    const fs::path folder = fs::path(spec.file).parent_path();
    if (j.contains("elements")) {
        if (!j["elements"].is_object())
            c.fail("elements", "expected an object of NAME: FILE (or printf pattern)");
        for (const auto& [name, value] : j["elements"].items()) {
            const std::string where = "elements." + name;
            if (!goodName(name)) c.fail(where, "a name is letters, digits, _ and -");
            if (name == "render") c.fail(where, "\"render\" is the frame's own render");
            if (!value.is_string() || value.get<std::string>().empty())
                c.fail(where, "expected a file name or a printf pattern (shot.%04d.exr)");
            std::string file = value.get<std::string>();
            if (file.find_first_of("\t\n") != std::string::npos)
                c.fail(where, "a path with a tab or newline");
            if (isPattern(file)) {
                try {
                    expandPattern(file, 1);
                } catch (const deep::Error& e) {
                    c.fail(where, e.what());
                }
            }
            file = (folder / file).lexically_normal().string();
            spec.elements.emplace_back(name, file);
            deepElements[name] = true;
        }
    }
    if (!j.contains("steps") || !j["steps"].is_array() || j["steps"].empty())
        c.fail("steps", "expected a list of at least one step");
    const Json& steps = j["steps"];
    for (std::size_t i = 0; i < steps.size(); ++i) {
        const Json& js = steps[i];
        const std::string where = "steps[" + std::to_string(i) + "]";
        if (!js.is_object()) c.fail(where, "expected an object with \"op\"");
        if (!js.contains("op") || !js["op"].is_string())
            c.fail(where, "no \"op\" (holdout, merge, collapse, defocus, flatten or python)");
        CompStep s;
        s.op = js["op"].get<std::string>();
        if (!kTools.count(s.op) && s.op != "python")
            c.fail(where + ".op", "unknown op \"" + s.op +
                                      "\" (holdout, merge, collapse, defocus, flatten or python)");
        std::vector<std::string> keys = {"op", "output"};
        auto name = [&](const std::string& key) {
            if (!js.contains(key) || !js[key].is_string())
                c.fail(where + "." + key, "expected an element name");
            const std::string n = js[key].get<std::string>();
            if (!deepElements.count(n))
                c.fail(where + "." + key, "no element \"" + n + "\" before this step");
            if (!deepElements[n])
                c.fail(where + "." + key, "\"" + n + "\" is a flat image (a flatten's output); " +
                                              s.op + " takes a deep one");
            return n;
        };
        auto names = [&](const std::string& key, bool required) {
            std::vector<std::string> out;
            if (!js.contains(key)) {
                if (required) c.fail(where + "." + key, "expected a list of element names");
                return out;
            }
            if (!js[key].is_array() || (required && js[key].empty()))
                c.fail(where + "." + key, "expected a list of element names");
            for (std::size_t k = 0; k < js[key].size(); ++k) {
                const std::string at = where + "." + key + "[" + std::to_string(k) + "]";
                if (!js[key][k].is_string()) c.fail(at, "expected an element name");
                const std::string n = js[key][k].get<std::string>();
                if (!deepElements.count(n)) c.fail(at, "no element \"" + n + "\" before this step");
                if (!deepElements[n])
                    c.fail(at, "\"" + n +
                                   "\" is a flat image (a flatten's output); merge takes "
                                   "deep ones");
                out.push_back(n);
            }
            return out;
        };
        auto positive = [&](const std::string& key, const std::string& option) {
            keys.push_back(key);
            if (!js.contains(key)) return;
            if (!js[key].is_number() || js[key].get<double>() <= 0)
                c.fail(where + "." + key, "expected a positive number");
            s.args.push_back(option);
            s.args.push_back(js[key].dump());
        };
        if (s.op == "holdout") {
            keys.insert(keys.end(), {"input", "holdout"});
            s.inputs = {name("input"), name("holdout")};
        } else if (s.op == "python") {
            keys.insert(keys.end(), {"script", "inputs"});
            if (!js.contains("script") || !js["script"].is_string() ||
                js["script"].get<std::string>().empty())
                c.fail(where + ".script", "expected the Python script's file");
            s.script = (folder / js["script"].get<std::string>()).lexically_normal().string();
            if (!fs::is_regular_file(s.script))
                c.fail(where + ".script", s.script + ": no such file");
            s.inputs = names("inputs", true);
            s.extension = "";
        } else if (s.op == "merge") {
            keys.insert(keys.end(), {"inputs", "matte"});
            s.inputs = names("inputs", true);
            s.mattes = names("matte", false);
        } else {
            keys.push_back("input");
            s.inputs = {name("input")};
        }
        if (s.op == "collapse") {
            keys.insert(keys.end(), {"preset", "max_samples"});
            const std::string preset = js.value("preset", std::string("exact"));
            if (preset != "exact" && preset != "recommended")
                c.fail(where + ".preset", "expected \"exact\" or \"recommended\"");
            s.args = {"--preset", preset};
            if (js.contains("max_samples")) {
                if (!js["max_samples"].is_number_unsigned())
                    c.fail(where + ".max_samples", "expected a whole number, 0 or more");
                s.args.insert(s.args.end(), {"--max-samples", js["max_samples"].dump()});
            }
        } else if (s.op == "defocus") {
            positive("focal_length", "--focal-length");
            positive("fstop", "--fstop");
            positive("focus_distance", "--focus-distance");
            positive("filmback", "--filmback");
            positive("max_radius", "--max-radius");
        } else if (s.op == "flatten") {
            keys.push_back("format");
            s.extension = js.value("format", std::string("exr"));
            if (s.extension != "exr" && s.extension != "png" && s.extension != "tif" &&
                s.extension != "jpg")
                c.fail(where + ".format", "expected exr, png, tif or jpg");
        }
        for (const auto& [key, value] : js.items())
            if (std::find(keys.begin(), keys.end(), key) == keys.end())
                c.fail(where + "." + key, "unknown key for " + s.op);
        if (!js.contains("output") || !js["output"].is_string())
            c.fail(where + ".output", "expected the name of the step's result");
        s.output = js["output"].get<std::string>();
        if (!goodName(s.output)) c.fail(where + ".output", "a name is letters, digits, _ and -");
        if (deepElements.count(s.output))
            c.fail(where + ".output", "\"" + s.output + "\" is already an element");
        deepElements[s.output] = s.op != "flatten" && s.op != "python";
        spec.steps.push_back(s);
    }
    return spec;
}

std::string compOutput(const CompStep& step, const std::string& label) {
    if (step.op == "python") return "comp/" + step.output + "." + label;
    return "comp/" + step.output + "." + label + "." + step.extension;
}

std::string compTable(const Plan& plan, const CompSpec& spec) {
    std::string text;
    for (const Frame& f : plan.frames) {
        text += f.label + "\t" + plan.out + "/" + framePath(f);
        for (const auto& [name, file] : spec.elements)
            text += "\t" + (isPattern(file) ? expandPattern(file, f.number) : file);
        text += "\n";
    }
    return text;
}

std::vector<std::string> compTools(const CompSpec& spec) {
    std::vector<std::string> tools;
    for (const CompStep& s : spec.steps) {
        if (s.op == "python") continue;
        const std::string& t = kTools.at(s.op);
        if (std::find(tools.begin(), tools.end(), t) == tools.end()) tools.push_back(t);
    }
    return tools;
}

namespace {

const char* const kCompScript = R"SH(#!/bin/bash
# Written by deepfarm from the comp spec @SPEC@: the comp steps of one frame, after its merge.
#   Slurm array task:  comp.sh --array FILE OFFSET   (the frame whose label starts line
#                      OFFSET + SLURM_ARRAY_TASK_ID + 1 of FILE: comp.tsv, or a resume's list)
#   local:             comp.sh LABEL THREADS
# Each tool's stderr goes to logs/frame.LABEL.comp.log, the status to status/frame.LABEL.comp.rc.
set -u
farm=@FARM@
bin=@BIN@
if [ "$1" = --array ]; then
  line=$(( $3 + ${SLURM_ARRAY_TASK_ID:?not a Slurm array task} + 1 )) threads=${SLURM_CPUS_PER_TASK:-1}
  frame=$(sed -n "${line}p" "$2" | cut -f1)
else frame=$1 threads=${2:-1}
fi
IFS=$'\t' read -r -a in <<< "$(awk -F'\t' -v f="$frame" '$1 == f' "$farm/comp.tsv")"
if [ "${#in[@]}" -lt 2 ]; then echo "deepfarm: frame ${frame:-?} is not in $farm/comp.tsv" >&2; exit 2; fi
name=frame.$frame
status=$farm/status/$name.comp.rc
start=$(date +%s.%N)
finish() {  # finish STATUS FILE
  echo "$1 $start $(date +%s.%N) $(hostname -s)" > "$2.tmp.$$" && mv -f "$2.tmp.$$" "$2"
  exit "$1"
}
rm -f "$status"
exec 2> "$farm/logs/$name.comp.log"
read -r rc rest < "$farm/status/$name.merge.rc" 2> /dev/null || rc=none
if [ "$rc" != 0 ]; then echo "deepfarm: frame $frame: not merged (merge status $rc): no comp" >&2; finish 1 "$status"; fi
mkdir -p "$farm/comp"
@PYTHON@@STEPS@finish 0 "$status"
)SH";

// The interpreter is $DEEPFARM_PYTHON (python3 by default); the libdeep module is looked for
// beside the tools: a build's BUILD/python (tools in BUILD/bin) or an install's
// PREFIX/lib/python3.*/site-packages, ahead of PYTHONPATH.
const char* const kPythonSetup = R"SH(python=${DEEPFARM_PYTHON:-python3}
for dir in "$bin/../python" "$bin"/../lib/python3*/site-packages; do
  if [ -d "$dir/libdeep" ]; then export PYTHONPATH=$(cd "$dir" && pwd)${PYTHONPATH:+:$PYTHONPATH}; break; fi
done
)SH";

} // namespace

std::string compScript(const Plan& plan, const CompSpec& spec, const std::string& binDir) {
    // Element name -> its file in the script: ${in[K]} for files, comp/NAME.$frame.EXT for steps.
    std::map<std::string, std::string> ref = {{"render", "\"${in[1]}\""}};
    for (std::size_t k = 0; k < spec.elements.size(); ++k)
        ref[spec.elements[k].first] = "\"${in[" + std::to_string(k + 2) + "]}\"";
    std::string steps;
    for (std::size_t i = 0; i < spec.steps.size(); ++i) {
        const CompStep& s = spec.steps[i];
        if (s.op == "python") {
            // SCRIPT --prefix OUT/comp/NAME.LABEL --frame LABEL --threads N ELEMENT=FILE...
            std::string line = "echo \"deepfarm: frame $frame: step " + std::to_string(i) +
                               ": python " + shellQuote(s.script) + " -> " + s.output +
                               "\" >&2\n\"$python\" " + shellQuote(s.script) +
                               " --prefix \"$farm/comp/" + s.output +
                               ".$frame\" --frame \"$frame\" --threads \"$threads\"";
            for (const std::string& n : s.inputs) line += " " + n + "=" + ref.at(n);
            steps += line + " >&2 || finish $? \"$status\"\n";
            continue;
        }
        const std::string out = "\"$farm/comp/" + s.output + ".$frame." + s.extension + "\"";
        std::string line = "echo \"deepfarm: frame $frame: step " + std::to_string(i) + ": " +
                           s.op + " -> " + s.output + "\" >&2\n\"$bin/" + kTools.at(s.op) + "\"";
        for (const std::string& n : s.inputs) line += " " + ref.at(n);
        for (const std::string& n : s.mattes) line += " --matte " + ref.at(n);
        line += " -o " + out;
        if (s.op == "defocus") line += " --deep";
        for (const std::string& a : s.args) line += " " + shellQuote(a);
        line += " --threads \"$threads\" --force";
        if (s.op != "flatten" && s.op != "collapse") line += " --quiet";
        if (s.op == "collapse") line += " >&2"; // it prints its counts on stdout
        steps += line + " || finish $? \"$status\"\n";
        ref[s.output] = out;
    }
    const bool python = std::any_of(spec.steps.begin(), spec.steps.end(),
                                    [](const CompStep& s) { return s.op == "python"; });
    std::string text = substitute(kCompScript, "@STEPS@", steps);
    text = substitute(text, "@PYTHON@", python ? kPythonSetup : "");
    text = substitute(text, "@SPEC@", spec.file);
    text = substitute(text, "@FARM@", shellQuote(plan.out));
    return substitute(text, "@BIN@", shellQuote(binDir));
}

} // namespace deepfarm
