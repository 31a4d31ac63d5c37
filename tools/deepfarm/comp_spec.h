// --comp SPEC: a small JSON pipeline of the toolkit's operations run on every frame after its
// merge (holdout, merge, collapse, defocus, flatten), over the frame's elements by name:
// "render" is the frame's merged deep render, others name files (a printf pattern over the frame
// number, or one file for every frame), and each step's output is a new element. A "python" step
// runs a script with the frame's inputs (docs/farm.md, "Comp"); its files are no element. The spec
// is checked whole before anything is submitted; comp.sh runs the steps of one frame.
#pragma once

#include "farm_plan.h"

#include <string>
#include <vector>

namespace deepfarm {

struct CompStep {
    std::string op;                  ///< holdout, merge, collapse, defocus, flatten, python
    std::vector<std::string> inputs; ///< element names: holdout's source then holdout; merge's
    std::vector<std::string> mattes; ///< merge's --matte inputs
    std::string output;              ///< the new element's name
    std::vector<std::string> args;   ///< the tool's options from the step (--preset recommended)
    std::string extension = "exr";   ///< flatten's format; deep steps write exr
    std::string script;              ///< python's script (absolute); its inputs are passed
};

struct CompSpec {
    std::string file; ///< the spec file, absolute
    /// Elements from files, in the spec's order: name and path (or printf pattern).
    std::vector<std::pair<std::string, std::string>> elements;
    std::vector<CompStep> steps;
};

/// Reads and checks a spec; every problem is a deep::Error "SPEC: WHERE: PROBLEM" naming the
/// file and the step or element (unknown op or key, a name used before it is made or made twice,
/// a flat image given to a deep step, bad values). Relative element paths are taken from the
/// spec's folder.
CompSpec readCompSpec(const std::string& file);

/// The file a step's output element gets for frame `label`, relative to OUT:
/// comp/NAME.LABEL.EXT (a python step's prefix: comp/NAME.LABEL).
std::string compOutput(const CompStep& step, const std::string& label);

/// comp.tsv: a line a frame, "LABEL<TAB>RENDER<TAB>ELEMENT..." (the files of the spec's elements
/// for that frame, absolute).
std::string compTable(const Plan& plan, const CompSpec& spec);

/// comp.sh: `comp.sh LABEL THREADS` locally, `comp.sh --array FILE OFFSET` as a Slurm array task
/// (the frame whose label starts line OFFSET + SLURM_ARRAY_TASK_ID + 1 of FILE: comp.tsv, or a
/// list of labels). Fails naming the frame when its
/// merge has no status 0; otherwise runs the steps in order, each tool's stderr to
/// logs/frame.LABEL.comp.log, and writes status/frame.LABEL.comp.rc.
std::string compScript(const Plan& plan, const CompSpec& spec, const std::string& binDir);

/// The tools the spec runs (exrdeepholdout, ...), each once.
std::vector<std::string> compTools(const CompSpec& spec);

} // namespace deepfarm
