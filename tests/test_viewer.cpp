// `tandem view` as a user meets it: the real CLI writes the page of a real plan, and a real browser (headless
// Chromium with software WebGL, driven over the DevTools protocol) loads it from a file:// URL. The page must run
// without console errors, draw a non-blank 3-D view, redraw when the step slider moves, and show the plan's steps,
// precedence graph and verdicts. Screenshots and pages are kept in build/viewer/ as test artifacts.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>

#include "browser.h"
#include "tandem/planner/json.h"
#include "tandem/planner/robot/workcell.h"
#include "tandem/sim/verification.h"
#include "test_helpers.h"

using tandem::test::HeadlessChromium;
using tandem::test::read_json;
using tandem::test::read_text;
using tandem::test::TempDir;
using ::testing::HasSubstr;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void write_json(const fs::path& file, const json& doc) { tandem::test::write_text(file, doc.dump(1)); }

// build/viewer/: the pages and screenshots each test leaves for people (and CI) to look at.
fs::path artifact_dir() {
  const fs::path dir = fs::path(TANDEM_BIN_DIR).parent_path() / "viewer";
  fs::create_directories(dir);
  return dir;
}

void save_png(const std::vector<unsigned char>& png, const std::string& name) {
  std::ofstream(artifact_dir() / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
}

// The 3-D canvas after two more animation frames, drawn into a 2-D canvas and read back: 192 × 120 luminances.
const char* const kCanvasProbe = R"js((async () => {
  await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
  const c = document.querySelector('#canvas-host canvas');
  const t = document.createElement('canvas');
  t.width = 192; t.height = 120;
  const x = t.getContext('2d');
  x.drawImage(c, 0, 0, t.width, t.height);
  const d = x.getImageData(0, 0, t.width, t.height).data;
  const lum = [];
  for (let i = 0; i < d.length; i += 4) lum.push(Math.round(0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2]));
  return lum;
})())js";

struct Canvas {
  std::vector<int> lum;

  double stddev() const {
    double mean = 0.0, sq = 0.0;
    for (int v : lum) mean += v;
    mean /= static_cast<double>(lum.size());
    for (int v : lum) sq += (v - mean) * (v - mean);
    return std::sqrt(sq / static_cast<double>(lum.size()));
  }
  // Share of samples whose luminance differs by more than 8 of 255 (the same frame drawn again differs nowhere).
  double changed(const Canvas& o) const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < lum.size() && i < o.lum.size(); ++i) n += std::abs(lum[i] - o.lum[i]) > 8;
    return static_cast<double>(n) / static_cast<double>(lum.size());
  }
};

Canvas probe(HeadlessChromium& browser) { return {browser.evaluate(kCanvasProbe).get<std::vector<int>>()}; }

std::string url_of(const fs::path& file) { return "file://" + fs::absolute(file).string(); }

// Runs `tandem view out -o build/viewer/<name>.html` and returns the page's path.
fs::path view(const fs::path& out, const std::string& name) {
  const fs::path page = artifact_dir() / (name + ".html");
  const auto run = tandem::test::run_tandem("view " + out.string() + " -o " + page.string());
  EXPECT_EQ(run.code, 0) << run.output;
  return page;
}

// The data document inside a page `tandem view` wrote.
json page_document(const fs::path& page) {
  const std::string html = read_text(page);
  const std::string open = "<script type=\"application/json\" id=\"plan-data\">";
  const std::size_t from = html.find(open);
  if (from == std::string::npos) throw std::runtime_error(page.string() + ": no plan-data");
  const std::size_t begin = from + open.size();
  return json::parse(html.substr(begin, html.find("</script>", begin) - begin));
}

template <class T>
std::vector<T> decode_array(const json& b64) {
  const std::vector<unsigned char> bytes = tandem::test::base64_decode(b64.get<std::string>());
  std::vector<T> out(bytes.size() / sizeof(T));
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  return out;
}

Eigen::Isometry3d pose_of(const std::vector<float>& poses, std::size_t frame, std::size_t bodies, std::size_t body) {
  const float* p = &poses[(frame * bodies + body) * 7];
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  t.linear() = Eigen::Quaterniond(p[6], p[3], p[4], p[5]).normalized().toRotationMatrix();
  return t;
}

// What the page shows, read from its DOM and its tandemViewer state.
const char* const kPageState = R"js(({
  ready: tandemViewer.ready, error: tandemViewer.error, frames: tandemViewer.frameCount, frame: tandemViewer.frame,
  steps: tandemViewer.stepCount,
  stepRows: document.querySelectorAll('#steps tr.clickable').length,
  nodes: document.querySelectorAll('#graph .node').length,
  edges: document.querySelectorAll('#graph .edge').length,
  taskRows: document.querySelectorAll('#tasks tr.clickable').length,
  failRows: document.querySelectorAll('#tasks tr.clickable.fail').length,
  unstableRows: document.querySelectorAll('#steps tr.clickable.fail').length,
  handovers: document.querySelectorAll('#steps .badge.handover').length,
  verdict: (document.querySelector('#verdict .badge') || {}).textContent,
  verdictText: document.getElementById('verdict').textContent,
  notes: Array.from(document.querySelectorAll('#notes li')).map((li) => li.textContent).join(' | '),
  caption: document.getElementById('caption').textContent,
  slider: Number(document.getElementById('step').value), sliderMax: Number(document.getElementById('step').max),
  title: document.title
}))js";

// Plans of two examples through every registered stage: the peg (2 parts, 1 step) and the bracket (4 parts,
// 3 steps: the slider has somewhere to go). A plan whose motion stage ended failed would still be a folder to show.
// ctest's viewer_plan fixture made them ($TANDEM_VIEWER_PLANS), else they are made here. One browser for the suite.
class ViewerPage : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (const char* plans = std::getenv("TANDEM_VIEWER_PLANS"); plans && *plans) {
      plans_ = plans;
    } else {
      dir_ = std::make_unique<TempDir>();
      plans_ = dir_->path();
      for (const char* example : {"peg", "bracket"}) {
        const std::string folder = (plans_ / example).string();
        const auto ex = tandem::test::run_tandem(std::string("example ") + example + " --out " + folder);
        const auto plan = tandem::test::run_tandem("plan " + folder + " --out " + folder + "-out");
        if (ex.code != 0) setup_error_ += ex.output;
        if (plan.code != 0) std::printf("plan of the %s ended %d:\n%s", example, plan.code, plan.output.c_str());
      }
    }
    for (const char* example : {"peg", "bracket"})
      if (!fs::exists(out(example) / "report.json"))
        setup_error_ += (out(example) / "report.json").string() + ": no plan of the example " + example + "\n";
  }
  static void TearDownTestSuite() {
    browser_.reset();
    dir_.reset();
  }
  void SetUp() override { ASSERT_TRUE(setup_error_.empty()) << setup_error_; }

  static fs::path out(const std::string& example = "bracket") { return plans_ / (example + "-out"); }
  static HeadlessChromium& browser() {
    if (!browser_) {
      const fs::path binary = HeadlessChromium::find_binary();
      if (binary.empty())
        throw std::runtime_error("no chromium (scripts/setup.sh installs Debian's): set TANDEM_CHROMIUM");
      browser_ = std::make_unique<HeadlessChromium>(binary, 1400, 850);
    }
    return *browser_;
  }
  // Loads a page and checks it came up: ready, no error of its own, no console error.
  static json open(const fs::path& page) {
    HeadlessChromium& b = browser();
    b.navigate(url_of(page));
    const json state = b.evaluate(kPageState);
    EXPECT_TRUE(state.at("ready").get<bool>()) << state.dump(1);
    EXPECT_TRUE(state.at("error").is_null()) << state.at("error").dump();
    EXPECT_THAT(b.errors(), ::testing::IsEmpty());
    // Self-contained: the page is the only thing loaded (three.js, script, style and data are inline).
    EXPECT_THAT(b.requests(), ::testing::ElementsAre(url_of(page)));
    return state;
  }
  // Moves the step slider to its last step with the keyboard; returns the canvas before and after.
  static std::pair<Canvas, Canvas> slide_to_last_step() {
    HeadlessChromium& b = browser();
    const Canvas before = probe(b);
    b.evaluate("document.getElementById('step').focus()");
    b.press_key("End", 35);
    return {before, probe(b)};
  }

  static inline std::unique_ptr<TempDir> dir_;
  static inline fs::path plans_;
  static inline std::unique_ptr<HeadlessChromium> browser_;
  static inline std::string setup_error_;
};

}  // namespace

TEST_F(ViewerPage, FullPlanDrawsAnimatesAndShowsItsPanels) {
  const json sequence = read_json(out() / "sequence.json");
  const json precedence = read_json(out() / "precedence.json");
  const std::size_t steps = sequence.at("steps").size();
  ASSERT_GE(steps, 2u) << "the slider test needs two steps";
  const json state = open(view(out(), "bracket"));
  save_png(browser().screenshot_png(), "bracket.png");
  EXPECT_EQ(state.at("steps"), steps);
  EXPECT_EQ(state.at("stepRows"), steps);
  EXPECT_EQ(state.at("nodes"), precedence.at("parts").size());
  EXPECT_EQ(state.at("edges"), precedence.at("edges").size());
  EXPECT_THAT(state.at("caption").get<std::string>(), HasSubstr(sequence["steps"][0]["move_part"].get<std::string>()));
  if (fs::exists(out() / "motion.json")) {
    const json motion = read_json(out() / "motion.json");
    EXPECT_EQ(state.at("taskRows"), motion.at("tasks").size());
    if (motion.at("status") != "succeeded") {  // the page says why there is no motion
      EXPECT_THAT(state.at("verdictText").get<std::string>(), HasSubstr(motion.at("message").get<std::string>()));
    }
  }
  if (fs::exists(out() / "verification.json")) {
    const json v = read_json(out() / "verification.json");
    EXPECT_EQ(state.at("verdict"), v.at("verdict"));
    std::size_t failing = 0;
    for (const json& t : v.at("tasks")) failing += !t.at("pass").get<bool>();
    EXPECT_EQ(state.at("failRows"), failing);
  }

  // Play runs the animation (at 16×): awaited frame by frame until step 2 begins, however slow the machine; pause.
  const Canvas still = probe(browser());
  browser().evaluate("document.getElementById('speed').value = '16'; document.getElementById('play').click()");
  const int played = browser().evaluate(R"js(new Promise((r) => {
    const wait = () => {
      if (tandemViewer.frame < tandemViewer.stepStart[1]) return requestAnimationFrame(wait);
      if (tandemViewer.playing) document.getElementById('play').click();  // pause where it is
      r(tandemViewer.frame);
    };
    wait();
  }))js");
  EXPECT_GT(played, state.at("frame").get<int>());
  const json paused = browser().evaluate(kPageState);
  EXPECT_GE(paused.at("slider").get<int>(), 1) << "the step slider did not follow the animation";
  EXPECT_GT(probe(browser()).changed(still), 0.001) << "playing did not change the picture";
  browser().evaluate("document.getElementById('step').focus()");
  browser().press_key("Home", 36);  // back to the first step
  EXPECT_EQ(browser().evaluate(kPageState).at("slider"), 0);

  const auto [first, last] = slide_to_last_step();
  EXPECT_GT(first.stddev(), 8.0) << "the 3-D view is blank";
  EXPECT_GT(last.changed(first), 0.001) << "moving the step slider did not change the picture";
  const json moved = browser().evaluate(kPageState);
  EXPECT_EQ(moved.at("slider"), steps - 1);
  EXPECT_GT(moved.at("frame").get<int>(), state.at("frame").get<int>());
  EXPECT_THAT(moved.at("caption").get<std::string>(),
              HasSubstr("Step " + std::to_string(steps) + " of " + std::to_string(steps)));
  EXPECT_THAT(browser().errors(), ::testing::IsEmpty());
  save_png(browser().screenshot_png(), "bracket_last_step.png");
}

// The peg through every stage: the arms follow motion.json — in every frame of a task, the moving arm's gripper is
// where the planner's forward kinematics puts it for that sample's joints, and a part it holds sits at gripper pose ·
// pose_in_gripper (an oracle on another code path than the page's, which places held parts from their task-start
// poses) — and the page lists every task with verification.json's verdicts.
TEST_F(ViewerPage, PegArmsAndHeldPartsFollowTheMotionSamples) {
  const json motion = read_json(out("peg") / "motion.json");
  ASSERT_FALSE(motion.at("tasks").empty()) << "the peg's motion stage gave no tasks: " << motion.value("message", "");
  const tandem::planner::Workcell w =
      tandem::planner::load_workcell(read_json(out("peg") / "report.json").at("input").at("workcell"));
  const fs::path page = artifact_dir() / "peg.html";
  const auto run =
      tandem::test::run_tandem("view " + out("peg").string() + " --max-frames 1000000 -o " + page.string());
  ASSERT_EQ(run.code, 0) << run.output;
  const json doc = page_document(page);
  const json& bodies = doc.at("scene").at("bodies");
  const auto poses = decode_array<float>(doc.at("frames").at("poses"));
  const auto task_of = decode_array<std::int32_t>(doc.at("frames").at("task"));
  const auto body = [&](const std::string& kind, const std::string& name, const std::string& arm) {
    for (std::size_t b = 0; b < bodies.size(); ++b)
      if (bodies[b].at("kind") == kind && (name.empty() || bodies[b].at("name") == name) && bodies[b].at("arm") == arm)
        return b;
    throw std::runtime_error("no body " + kind + " " + name + " " + arm);
  };
  std::size_t checked = 0, carried = 0;
  for (std::size_t t = 0; t < motion.at("tasks").size(); ++t) {
    const json& task = motion.at("tasks")[t];
    const std::string arm = task.at("arm");
    const tandem::planner::Arm& a =
        w.arm(arm == "move" ? tandem::planner::ArmRole::Move : tandem::planner::ArmRole::Hold);
    const json& held = task.at("start_state").at(arm).at("held");
    std::size_t sample = 0;
    for (std::size_t f = 0; f < task_of.size(); ++f) {
      if (task_of[f] != static_cast<std::int32_t>(t) || task.at("positions").empty()) continue;
      const Eigen::Isometry3d g =
          a.gripper_pose_at(tandem::planner::codec::vector_from(task.at("positions")[sample++], "positions"));
      const Eigen::Isometry3d drawn = pose_of(poses, f, bodies.size(), body("gripper", "", arm));
      EXPECT_LT((drawn.translation() - g.translation()).norm(), 1e-5) << "task " << t << " frame " << f;
      EXPECT_LT(tandem::planner::rotation_angle_between(drawn.linear(), g.linear()), 1e-4) << "task " << t;
      if (!held.is_null()) {
        const Eigen::Isometry3d part = g * tandem::planner::codec::pose_from(held.at("pose_in_gripper"), "held");
        const Eigen::Isometry3d shown = pose_of(poses, f, bodies.size(), body("part", held.at("part"), ""));
        EXPECT_LT((shown.translation() - part.translation()).norm(), 1e-4) << "task " << t << " frame " << f;
        ++carried;
      }
      ++checked;
    }
    EXPECT_EQ(sample, task.at("positions").size()) << "task " << t << ": not every sample became a frame";
  }
  EXPECT_GT(checked, 0u);
  EXPECT_GT(carried, 0u) << "no frame carries a part";
  const json state = open(page);
  save_png(browser().screenshot_png(), "peg.png");
  EXPECT_EQ(state.at("taskRows"), motion.at("tasks").size());
  EXPECT_THAT(state.at("notes").get<std::string>(), ::testing::Not(HasSubstr("motion.json")));
  const json v = read_json(out("peg") / "verification.json");
  EXPECT_EQ(state.at("verdict"), v.at("verdict"));
  std::size_t failing = 0;
  for (const json& t : v.at("tasks")) failing += !t.at("pass").get<bool>();
  EXPECT_EQ(state.at("failRows"), failing);
}

// A run stopped after precedence (report.json and precedence.json only): the parts come in the reverse removal
// order, the page says what is absent.
TEST_F(ViewerPage, PrecedenceOnlyFolderPlaysTheRemovalOrderReversed) {
  TempDir only;
  for (const char* f : {"report.json", "precedence.json"}) fs::copy_file(out() / f, only / f);
  const json state = open(view(only.path(), "bracket_precedence_only"));
  const std::size_t parts = read_json(out() / "report.json").at("parts").size();
  EXPECT_EQ(state.at("stepRows"), parts - 1);  // every part but the first placed is one insertion
  EXPECT_THAT(state.at("notes").get<std::string>(), HasSubstr("sequence.json is absent"));
  EXPECT_THAT(state.at("notes").get<std::string>(), HasSubstr("the arms stay at rest"));
  const auto [first, last] = slide_to_last_step();
  EXPECT_GT(first.stddev(), 8.0);
  EXPECT_GT(last.changed(first), 0.001);
}

// A sequence in which the hold arm takes the part the move arm has just inserted (a handover): the page marks the
// step and its caption says so.
TEST_F(ViewerPage, HandoverStepIsMarked) {
  TempDir edited;
  for (const char* f : {"report.json", "precedence.json", "grasps.json", "sequence.json"})
    fs::copy_file(out() / f, edited / f);
  json sequence = read_json(out() / "sequence.json");
  const json grasps = read_json(out() / "grasps.json");
  json& steps = sequence.at("steps");
  const std::string given = steps[0].at("move_part");
  int hold_grasp = -1;
  for (const json& p : grasps.at("parts"))
    if (p.at("id") == given && !p.at("hold").empty()) hold_grasp = p.at("hold")[0].at("id");
  ASSERT_GE(hold_grasp, 0) << given << " has no hold grasp";
  steps[1]["hold_part"] = given;
  steps[1]["hold_grasp"] = hold_grasp;
  write_json(edited / "sequence.json", sequence);
  const json state = open(view(edited.path(), "bracket_handover"));
  EXPECT_EQ(state.at("handovers"), 1);
  browser().evaluate("tandemViewer.goStep(1)");
  EXPECT_THAT(browser().evaluate(kPageState).at("caption").get<std::string>(),
              HasSubstr("handover: the hold arm takes " + given + " from the move arm"));
}

// A verification that fails one task and finds the last sub-assembly unstable: the verdict says fail, that task's
// row and that step's row are red, and playing the task says why in the caption.
TEST_F(ViewerPage, FailingVerificationIsHighlighted) {
  TempDir copy;
  fs::copy(out("peg"), copy.path(), fs::copy_options::recursive);
  const json motion = read_json(out("peg") / "motion.json");
  ASSERT_FALSE(motion.at("tasks").empty()) << motion.value("message", "");
  tandem::sim::Verification v;
  for (std::size_t i = 0; i < motion.at("tasks").size(); ++i) {
    tandem::sim::TaskReport t;
    t.index = i;
    t.arm = motion.at("tasks")[i].at("arm");
    t.kind = motion.at("tasks")[i].at("kind");
    t.pass = true;
    v.tasks.push_back(t);
  }
  const std::size_t bad = v.tasks.size() / 2;
  v.tasks[bad].pass = false;
  v.tasks[bad].reason = "torque: joint 4 reaches 1.31 of its effort limit";
  const std::size_t steps = read_json(out("peg") / "sequence.json").at("steps").size();
  for (std::size_t k = 0; k < steps; ++k) {
    tandem::sim::StabilityReport step;
    step.stable = true;
    step.simulated = 1.0;
    step.steps = 200;
    v.steps.push_back(step);
  }
  v.steps.back().stable = false;
  v.steps.back().reason = "part peg moved 3.2 mm";
  write_json(copy / "verification.json", tandem::sim::verification_json(v));
  const json state = open(view(copy.path(), "peg_failing_verification"));
  EXPECT_EQ(state.at("verdict"), "fail");
  EXPECT_EQ(state.at("failRows"), 1);
  EXPECT_EQ(state.at("unstableRows"), 1);
  browser().evaluate("document.querySelectorAll('#tasks tr.clickable')[" + std::to_string(bad) + "].click()");
  EXPECT_THAT(browser().evaluate(kPageState).at("caption").get<std::string>(),
              HasSubstr("fails verification: torque: joint 4"));
  save_png(browser().screenshot_png(), "peg_failing_verification.png");
}

// A shared benchmark assembly (real meshes, thousands of triangles) after its precedence stage.
TEST_F(ViewerPage, SharedBeamAfterPrecedence) {
  TANDEM_REQUIRE_ASSET(beam, "fabrica/beam");
  TempDir dir;
  const auto plan =
      tandem::test::run_tandem("plan " + beam.string() + " --out " + (dir / "out").string() + " --stages precedence");
  ASSERT_EQ(plan.code, 0) << plan.output;
  const json state = open(view(dir / "out", "beam_precedence"));
  EXPECT_EQ(state.at("nodes"), read_json(dir / "out" / "precedence.json").at("parts").size());
  const auto [first, last] = slide_to_last_step();
  EXPECT_GT(first.stddev(), 8.0);
  EXPECT_GT(last.changed(first), 0.001);
  save_png(browser().screenshot_png(), "beam_precedence.png");
}

// The page is a function of the folder: writing it twice gives the same bytes (no time stamps, no addresses).
TEST_F(ViewerPage, SameFolderGivesTheSamePage) {
  TempDir dir;
  for (const char* name : {"a.html", "b.html"})
    ASSERT_EQ(tandem::test::run_tandem("view " + out().string() + " -o " + (dir / name).string()).code, 0);
  const std::string a = read_text(dir / "a.html");
  EXPECT_GT(a.size(), 100'000u);
  EXPECT_TRUE(a == read_text(dir / "b.html"));
}

TEST(ViewerCli, FolderWithoutReportIsRefusedNamingTheFile) {
  TempDir empty;
  const auto run = tandem::test::run_tandem("view " + empty.path().string());
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr((empty / "report.json").string() + ": not found"));
}

TEST(ViewerCli, MissingAssemblyFolderSaysWhereItLookedAndWhatToPass) {
  TempDir dir;
  write_json(dir / "out" / "report.json", {{"format", "tandem.report/1"},
                                           {"status", "succeeded"},
                                           {"input", {{"assembly_dir", "no/such/folder"}, {"workcell", "panda"}}}});
  const auto run = tandem::test::run_tandem("view " + (dir / "out").string());
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.output, HasSubstr("the assembly folder 'no/such/folder'"));
  EXPECT_THAT(run.output, HasSubstr("pass --assembly DIR"));
}
