#include "comp_spec.h"

#include "farm_status.h"
#include "resume.h"
#include "slurm.h"
#include "test_support.h"

#include <gtest/gtest.h>

namespace deepfarm {
namespace {

using testing::errorOf;
using testing::readText;
using testing::submittedPlan;
using testing::TestFolder;
using testing::writeText;

class Comp : public ::testing::Test {
protected:
    CompSpec spec(const std::string& json) {
        writeText(dir / "spec.json", json);
        return readCompSpec(dir / "spec.json");
    }
    std::string error(const std::string& json) {
        return errorOf([&] { spec(json); });
    }
    Plan planOf(int frames) {
        Plan p = submittedPlan(dir / "out", frames, 4, 2, 1, 1);
        p.comp = dir / "spec.json";
        return p;
    }
    TestFolder dir;
};

TEST_F(Comp, ReadsTheStepsAndTheirToolOptions) {
    const CompSpec s = spec(R"({"elements": {"set": "set/f.%04d.exr", "plate": "/abs/plate.exr"},
        "steps": [{"op": "holdout", "input": "render", "holdout": "set", "output": "held"},
                  {"op": "merge", "inputs": ["held", "set"], "matte": ["plate"], "output": "m"},
                  {"op": "collapse", "input": "m", "preset": "recommended", "max_samples": 8,
                   "output": "c"},
                  {"op": "defocus", "input": "c", "fstop": 2.8, "focus_distance": 6, "output": "d"},
                  {"op": "flatten", "input": "d", "format": "png", "output": "final"}]})");
    EXPECT_EQ(s.file, dir / "spec.json");
    ASSERT_EQ(s.elements.size(), 2u);
    EXPECT_EQ(s.elements[0], (std::pair<std::string, std::string>{"set", dir / "set/f.%04d.exr"}));
    EXPECT_EQ(s.elements[1].second, "/abs/plate.exr");
    ASSERT_EQ(s.steps.size(), 5u);
    EXPECT_EQ(s.steps[0].inputs, (std::vector<std::string>{"render", "set"}));
    EXPECT_EQ(s.steps[1].mattes, (std::vector<std::string>{"plate"}));
    EXPECT_EQ(s.steps[2].args,
              (std::vector<std::string>{"--preset", "recommended", "--max-samples", "8"}));
    EXPECT_EQ(s.steps[3].args,
              (std::vector<std::string>{"--fstop", "2.8", "--focus-distance", "6"}));
    EXPECT_EQ(compOutput(s.steps[4], "0007"), "comp/final.0007.png");
    EXPECT_EQ(compOutput(s.steps[3], "0007"), "comp/d.0007.exr");
    EXPECT_EQ(compTools(s),
              (std::vector<std::string>{"exrdeepholdout", "exrdeepmerge", "exrdeepcollapse",
                                        "exrdeepdefocus", "exrdeepflatten"}));
}

TEST_F(Comp, OneLineErrorsNameTheFileAndTheProblem) {
    const std::string f = dir / "spec.json";
    EXPECT_EQ(error("[1]"), f + ": top level: expected an object with \"elements\" and \"steps\"");
    EXPECT_EQ(error(R"({"steps": [], "x": 1})"),
              f + ": x: unknown key (a spec has \"elements\" and \"steps\")");
    EXPECT_EQ(error(R"({"steps": []})"), f + ": steps: expected a list of at least one step");
    EXPECT_EQ(error(R"({"elements": {"render": "a.exr"}, "steps": [{}]})"),
              f + ": elements.render: \"render\" is the frame's own render");
    EXPECT_EQ(error(R"({"elements": {"a b": "a.exr"}, "steps": [{}]})"),
              f + ": elements.a b: a name is letters, digits, _ and -");
    EXPECT_EQ(error(R"({"elements": {"a": "a.%s.exr"}, "steps": [{}]})").substr(0, f.size() + 12),
              f + ": elements.a");
    EXPECT_EQ(error(R"({"steps": [{"input": "render"}]})"),
              f + ": steps[0]: no \"op\" (holdout, merge, collapse, defocus, flatten or python)");
    EXPECT_EQ(error(R"({"steps": [{"op": "merge", "inputs": [], "output": "m"}]})"),
              f + ": steps[0].inputs: expected a list of element names");
    EXPECT_EQ(error(R"({"steps": [{"op": "merge", "inputs": ["render", "x"], "output": "m"}]})"),
              f + ": steps[0].inputs[1]: no element \"x\" before this step");
    EXPECT_EQ(error(R"({"steps": [{"op": "collapse", "input": "render", "preset": "max",
                        "output": "c"}]})"),
              f + ": steps[0].preset: expected \"exact\" or \"recommended\"");
    EXPECT_EQ(error(R"({"steps": [{"op": "flatten", "input": "render", "format": "gif",
                        "output": "c"}]})"),
              f + ": steps[0].format: expected exr, png, tif or jpg");
    EXPECT_EQ(error(R"({"steps": [{"op": "flatten", "input": "render"}]})"),
              f + ": steps[0].output: expected the name of the step's result");
    EXPECT_EQ(error(R"({"steps": [{"op": "collapse", "input": "render", "output": "render"}]})"),
              f + ": steps[0].output: \"render\" is already an element");
    EXPECT_EQ(errorOf([&] { readCompSpec(dir / "none.json"); }),
              dir / "none.json" + ": cannot open the comp spec");
}

TEST_F(Comp, TableAndScript) {
    const CompSpec s = spec(R"({"elements": {"set": "set/f.%04d.exr", "plate": "/p.exr"},
        "steps": [{"op": "holdout", "input": "render", "holdout": "set", "output": "held"},
                  {"op": "merge", "inputs": ["held"], "matte": ["plate"], "output": "m"},
                  {"op": "flatten", "input": "m", "output": "flat"}]})");
    const Plan p = planOf(2);
    EXPECT_EQ(compTable(p, s), "0001\t" + p.out + "/frame.0001.exr\t" + dir / "set/f.0001.exr" +
                                   "\t/p.exr\n0002\t" + p.out + "/frame.0002.exr\t" +
                                   dir / "set/f.0002.exr" + "\t/p.exr\n");
    const std::string script = compScript(p, s, "/opt/bin");
    EXPECT_NE(
        script.find("\"$bin/exrdeepholdout\" \"${in[1]}\" \"${in[2]}\" -o "
                    "\"$farm/comp/held.$frame.exr\" --threads \"$threads\" --force --quiet || "
                    "finish $? \"$status\"\n"),
        std::string::npos)
        << script;
    EXPECT_NE(script.find("\"$bin/exrdeepmerge\" \"$farm/comp/held.$frame.exr\" --matte "
                          "\"${in[3]}\" -o \"$farm/comp/m.$frame.exr\""),
              std::string::npos);
    EXPECT_NE(script.find("\"$bin/exrdeepflatten\" \"$farm/comp/m.$frame.exr\" -o "
                          "\"$farm/comp/flat.$frame.exr\" --threads \"$threads\" --force || "),
              std::string::npos);
    EXPECT_NE(script.find("bin='/opt/bin'"), std::string::npos);
}

TEST_F(Comp, PythonStepRunsTheScriptWithTheFramesInputs) {
    writeText(dir / "comp.py", "");
    const CompSpec s = spec(R"({"elements": {"set": "set/f.%04d.exr"},
        "steps": [{"op": "collapse", "input": "render", "output": "c"},
                  {"op": "python", "script": "comp.py", "inputs": ["c", "set"], "output": "py"}]})");
    ASSERT_EQ(s.steps.size(), 2u);
    EXPECT_EQ(s.steps[1].script, dir / "comp.py");
    EXPECT_EQ(s.steps[1].inputs, (std::vector<std::string>{"c", "set"}));
    EXPECT_EQ(compOutput(s.steps[1], "0003"), "comp/py.0003");
    EXPECT_EQ(compTools(s), std::vector<std::string>{"exrdeepcollapse"});
    const std::string script = compScript(planOf(1), s, "/opt/bin");
    EXPECT_NE(script.find("\"$python\" '" + dir / "comp.py" +
                          "' --prefix \"$farm/comp/py.$frame\" --frame \"$frame\" --threads "
                          "\"$threads\" c=\"$farm/comp/c.$frame.exr\" set=\"${in[2]}\" >&2 || "
                          "finish $? \"$status\"\n"),
              std::string::npos)
        << script;
    EXPECT_NE(script.find("python=${DEEPFARM_PYTHON:-python3}"), std::string::npos);
    // No python step, no interpreter lines.
    EXPECT_EQ(compScript(planOf(1), spec(R"({"steps": [{"op": "collapse", "input": "render",
        "output": "c"}]})"),
                         "/opt/bin")
                  .find("DEEPFARM_PYTHON"),
              std::string::npos);
    const std::string f = dir / "spec.json";
    EXPECT_EQ(error(R"({"steps": [{"op": "python", "script": "none.py", "inputs": ["render"],
        "output": "p"}]})"),
              f + ": steps[0].script: " + dir / "none.py" + ": no such file");
    EXPECT_EQ(error(R"({"steps": [{"op": "python", "inputs": ["render"], "output": "p"}]})"),
              f + ": steps[0].script: expected the Python script's file");
    EXPECT_EQ(error(R"({"steps": [{"op": "python", "script": "comp.py", "inputs": ["render"],
        "output": "p"}, {"op": "flatten", "input": "p", "output": "f"}]})"),
              f + ": steps[1].input: \"p\" is a flat image (a flatten's output); flatten takes "
                  "a deep one");
}

TEST_F(Comp, ArraysDependOnTheirFramesMerges) {
    testing::FakeSlurm slurm;
    Plan p = planOf(3);
    submitComp(p, {0, 1, 2}, SlurmOptions{}, 2, "");
    EXPECT_EQ(p.frames[0].compJob, "101");
    EXPECT_EQ(p.frames[1].compIndex, 1);
    EXPECT_EQ(p.frames[2].compJob, "102");
    EXPECT_EQ(p.frames[2].compIndex, 0);
    const std::string l = slurm.log();
    EXPECT_NE(l.find("[--array=0-1] [--dependency=afterany:42:43] [--job-name=deepfarm.out.comp] "
                     "[--requeue]"),
              std::string::npos)
        << l;
    EXPECT_NE(l.find("[--array=0-0] [--dependency=afterany:44] "), std::string::npos);
    EXPECT_NE(l.find("[" + p.out + "/scripts/comp.sh] [--array] [" + p.out + "/comp.tsv] [2]\n"),
              std::string::npos);
}

TEST_F(Comp, StatusWaitsForTheCompAndNamesItsFailure) {
    Plan p = planOf(1);
    p.mode = "local";
    for (const char* f : {"frame.0001.r0c0", "frame.0001.merge"})
        writeText(p.out + "/status/" + f + ".rc", "0 1 2 n\n");
    JobStates unknown;
    EXPECT_EQ(frameReport(p, p.frames[0], unknown).state, FrameState::Running);
    EXPECT_FALSE(frameReport(p, p.frames[0], unknown).final);
    writeText(p.out + "/status/frame.0001.comp.rc", "1 1 2 n\n");
    writeText(p.out + "/logs/frame.0001.comp.log", "exrdeepholdout: set.exr: missing\n");
    const FrameReport r = frameReport(p, p.frames[0], unknown);
    EXPECT_EQ(r.state, FrameState::Failed);
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_EQ(r.problems[0], "comp: status 1: exrdeepholdout: set.exr: missing (log " + p.out +
                                 "/logs/frame.0001.comp.log)");
    const ResumeWork w = resumeWork(p);
    EXPECT_TRUE(w.tiles.empty());
    EXPECT_TRUE(w.frames.empty());
    EXPECT_EQ(w.comps, (std::vector<std::size_t>{0}));
    writeText(p.out + "/status/frame.0001.comp.rc", "0 1 2 n\n");
    EXPECT_EQ(frameReport(p, p.frames[0], unknown).state, FrameState::Done);
}

} // namespace
} // namespace deepfarm
