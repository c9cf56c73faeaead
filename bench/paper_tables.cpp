// The paper comparison (README "Paper comparison", issue #17): the whole pipeline on each assembly folder, run the way
// `tandem plan` runs a user's job (PlanRequest → plan_options → run_plan, no per-assembly settings), with the Fabrica
// paper's Table 1 (seconds per stage) and Table 2 (objectives, optimal / random) beside each row. Prints both tables
// as Markdown and writes them with the machine, worker count, seed and command line into the output folder, with a
// gnuplot bar chart of the stage times beside the paper's.
// Usage: build/bin/paper_tables [ASSEMBLY_DIR...] [--out DIR] [--workers N] [--seed S] [--workcell NAME|FILE]
//        (default: the five Fabrica assemblies of the shared assets, into ./paper_tables_out)
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_common.h"
#include "paper.h"
#include "progress.h"  // client/src: the progress bar of `tandem plan`
#include "tandem/planner/format.h"
#include "tandem/planner/sequence.h"
#include "tandem/planner/clock.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using tandem::bench::kPaper;
using tandem::bench::kPaperColumns;
using tandem::bench::kPaperStages;
using tandem::bench::Paper;
using tandem::planner::seconds_since;
using tandem::bench::paper_of;
using tandem::planner::format;
using tandem::planner::Status;

/// The project's headline target: a total at most this fraction of the paper's Table 1 total.
constexpr double kTargetFraction = 0.1;

/// How one stage of a run ended: `ran` false for a stage after the one that stopped the run; `timed` false for the
/// stage a run stopped in without a record (bad input, cancellation).
struct StageCell {
  bool ran = false;
  bool timed = false;
  Status status = Status::Succeeded;
  std::string message;
  double seconds = 0.0;
};

/// One assembly's run: the stage cells (by stage_names()), the wall time of run_plan and the sequence objectives.
struct Row {
  std::string name;
  fs::path dir;
  const Paper* paper = nullptr;
  Status status = Status::Succeeded;
  std::string stopped_at;  ///< the stage that did not succeed; empty when every stage did
  std::string message;     ///< its message
  double total_s = 0.0;
  std::vector<StageCell> stages;
  std::optional<Status> sequence_status;  ///< absent when the sequence stage did not run
  std::string sequence_message;
  tandem::planner::Objective optimal;
  std::optional<tandem::planner::BaselineObjective> random;
  json report;  ///< tandem.report/1 of the run (null when run_plan threw)
};

/// The CLI's progress bar with "[i/n] assembly" before each stage name.
class AssemblyProgress final : public tandem::planner::ProgressSink {
 public:
  AssemblyProgress(tandem::planner::ProgressSink& out, std::string prefix) : out_(out), prefix_(std::move(prefix)) {}
  void progress(const std::string& stage, double fraction, const std::string& message) override {
    out_.progress(prefix_ + " " + stage, fraction, message);
  }

 private:
  tandem::planner::ProgressSink& out_;
  std::string prefix_;
};

/// The assembly's name: its folder's name (a trailing '/' ignored).
std::string assembly_name(const fs::path& dir) {
  const fs::path d = dir.lexically_normal();
  return d.has_filename() ? d.filename().string() : d.parent_path().filename().string();
}

Row run_one(const fs::path& dir, const tandem::pipeline::PlanOptions& options, tandem::planner::Executor& executor,
            tandem::planner::ProgressSink& progress) {
  Row row;
  row.dir = dir;
  row.name = assembly_name(dir);
  row.paper = paper_of(row.name);
  const std::vector<std::string> names = tandem::pipeline::stage_names();
  row.stages.resize(names.size());
  tandem::planner::CancelToken cancel;
  tandem::pipeline::PlanResult r;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    r = tandem::pipeline::run_plan(dir, options, executor, cancel, progress);
  } catch (const std::exception& e) {  // not an input problem (run_plan turns those into a status): a bug to report
    r.status = Status::Failed;
    r.error = std::string("internal error: ") + e.what();
  }
  row.total_s = seconds_since(t0);
  row.status = r.status;
  if (r.context || !r.stages.empty()) row.report = tandem::pipeline::report_json(r);
  for (std::size_t i = 0; i < names.size(); ++i) {
    StageCell& cell = row.stages[i];
    if (const tandem::pipeline::StageRun* s = r.stage(names[i])) {
      cell.ran = cell.timed = true;
      cell.seconds = s->seconds;
      cell.status = s->outcome.status;
      cell.message = s->outcome.message;
    } else if (r.status != Status::Succeeded && row.stopped_at.empty()) {
      // The run stopped inside this stage without a record (bad input, cancellation): it carries the run's error.
      cell.ran = true;
      cell.status = r.status;
      cell.message = r.error;
    }
    if (cell.ran && cell.status != Status::Succeeded && row.stopped_at.empty()) {
      row.stopped_at = names[i];
      row.message = cell.message;
    }
  }
  if (const auto* s = r.get<tandem::planner::SequenceResult>("sequence")) {
    row.sequence_status = s->status;
    row.sequence_message = s->message;
    row.optimal = s->objective;
    row.random = s->random_baseline;
  }
  return row;
}

// ---------------------------------------------------------------------------------------------------------------
// Formatting

/// A message as one Markdown table cell: no newlines, '|' escaped, at most 160 characters.
std::string cell_text(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  if (s.size() > 160) s = s.substr(0, 157) + "...";
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string status_text(const Row& row) {
  if (row.status == Status::Succeeded) return "succeeded";
  return row.stopped_at + " " + to_string(row.status) + ": " + cell_text(row.message);
}

bool meets_time(const Row& row) {
  return row.paper && row.status == Status::Succeeded && row.total_s <= kTargetFraction * row.paper->total_s;
}

bool sequence_ok(const Row& row) { return row.sequence_status == Status::Succeeded; }

bool meets_objective(const Row& row) {
  return row.paper && sequence_ok(row) && row.optimal.f1 >= row.paper->f[0][0] && row.optimal.f2 <= row.paper->f[1][0];
}

/// Objective f (0..3) of the optimum and of the random baseline, f3 in cm.
double optimal_f(const tandem::planner::Objective& o, int f) {
  const double v[4] = {double(o.f1), double(o.f2), o.f3_m * 100.0, o.f4};
  return v[f];
}
double random_f(const tandem::planner::BaselineObjective& b, int f) {
  const double v[4] = {b.f1, b.f2, b.f3_m * 100.0, b.f4};
  return v[f];
}
const char* const kOptimalFormat[4] = {"%.0f", "%.0f", "%.2f", "%.1f"};
const char* const kRandomFormat[4] = {"%.2f", "%.2f", "%.2f", "%.1f"};

std::string table1_markdown(const std::vector<Row>& rows) {
  const std::vector<std::string> names = tandem::pipeline::stage_names();
  std::ostringstream md;
  md << "| assembly |";
  std::string rule = "|---|";
  for (const std::string& n : names) {
    md << ' ' << n << " s |";
    rule += "---|";
    for (std::size_t k = 0; k < kPaperStages.size(); ++k)
      if (n == kPaperStages[k]) {
        md << " paper " << kPaperColumns[k] << " |";
        rule += "---|";
      }
  }
  md << " total s | paper Total | paper/tandem | target s (paper/10) | meets | status |\n"
     << rule << "---|---|---|---|---|---|\n";
  for (const Row& row : rows) {
    md << "| " << row.name << " |";
    for (std::size_t i = 0; i < names.size(); ++i) {
      const StageCell& c = row.stages[i];
      if (!c.ran)
        md << " — |";
      else if (c.status != Status::Succeeded)
        md << " **" << to_string(c.status) << "**" << (c.timed ? format(" (%.2f s)", c.seconds) : "") << " |";
      else
        md << ' ' << format("%.2f", c.seconds) << " |";
      for (std::size_t k = 0; k < kPaperStages.size(); ++k)
        if (names[i] == kPaperStages[k]) md << ' ' << (row.paper ? format("%.1f", row.paper->seconds[k]) : "—") << " |";
    }
    const bool ok = row.status == Status::Succeeded;
    // A run that ended early still took this long: the time to its verdict, marked with the verdict.
    md << ' ' << format("%.2f", row.total_s) << (ok ? "" : " (" + std::string(to_string(row.status)) + ")") << " | "
       << (row.paper ? format("%.1f", row.paper->total_s) : "—") << " | "
       << (ok && row.paper ? format("%.1f×", row.paper->total_s / row.total_s) : "—") << " | "
       << (row.paper ? format("%.1f", kTargetFraction * row.paper->total_s) : "—") << " | "
       << (row.paper ? (meets_time(row) ? "yes" : "**no**") : "—") << " | " << status_text(row) << " |\n";
  }
  return md.str();
}

std::string table2_markdown(const std::vector<Row>& rows) {
  std::ostringstream md;
  md << "| assembly | f1 ↑ | paper f1 | f2 ↓ | paper f2 | f3 ↓ (cm) | paper f3 | f4 ↑ | paper f4 | random samples | "
        "meets | status |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& row : rows) {
    md << "| " << row.name << " |";
    for (int f = 0; f < 4; ++f) {
      if (sequence_ok(row))
        md << ' ' << format(kOptimalFormat[f], optimal_f(row.optimal, f)) << " / "
           << (row.random ? format(kRandomFormat[f], random_f(*row.random, f)) : "—") << " |";
      else
        md << " — |";
      if (row.paper)
        md << ' ' << format(kOptimalFormat[f], row.paper->f[f][0]) << " / "
           << format(kRandomFormat[f], row.paper->f[f][1]) << " |";
      else
        md << " — |";
    }
    md << ' ' << (sequence_ok(row) && row.random ? std::to_string(row.random->samples) : "—") << " | "
       << (row.paper ? (meets_objective(row) ? "yes" : "**no**") : "—") << " | ";
    if (!row.sequence_status)
      md << "not run (" << status_text(row) << ")";
    else if (!sequence_ok(row))
      md << "sequence " << to_string(*row.sequence_status) << ": " << cell_text(row.sequence_message);
    else
      md << "succeeded";
    md << " |\n";
  }
  return md.str();
}

// ---------------------------------------------------------------------------------------------------------------
// JSON

json objective_json(const Row& row) {
  json o;
  for (int f = 0; f < 4; ++f) o["f" + std::to_string(f + 1) + (f == 2 ? "_cm" : "")] = optimal_f(row.optimal, f);
  return o;
}

json paper_objective_json(const Paper& p, int which) {
  json o;
  for (int f = 0; f < 4; ++f) o["f" + std::to_string(f + 1) + (f == 2 ? "_cm" : "")] = p.f[f][which];
  return o;
}

json table1_json(const std::vector<Row>& rows) {
  const std::vector<std::string> names = tandem::pipeline::stage_names();
  json out = json::array();
  for (const Row& row : rows) {
    json j = {
        {"assembly", row.name}, {"dir", row.dir.string()}, {"status", to_string(row.status)}, {"total_s", row.total_s}};
    if (!row.stopped_at.empty()) {
      j["stopped_at"] = row.stopped_at;
      j["message"] = row.message;
    }
    json stages = json::object();
    for (std::size_t i = 0; i < names.size(); ++i) {
      const StageCell& c = row.stages[i];
      json s = {{"status", c.ran ? to_string(c.status) : "not run"}, {"seconds", nullptr}};
      if (c.ran) s["seconds"] = c.seconds;
      if (!c.message.empty()) s["message"] = c.message;
      stages[names[i]] = s;
    }
    j["stages"] = stages;
    if (row.paper) {
      json seconds = json::object();
      for (std::size_t k = 0; k < kPaperStages.size(); ++k) seconds[kPaperStages[k]] = row.paper->seconds[k];
      j["paper"] = {{"seconds", seconds}, {"total_s", row.paper->total_s}};
      j["target_s"] = kTargetFraction * row.paper->total_s;
      j["paper_over_tandem"] = row.status == Status::Succeeded ? json(row.paper->total_s / row.total_s) : json(nullptr);
      j["meets"] = meets_time(row);
    } else {
      j["paper"] = nullptr;
    }
    out.push_back(j);
  }
  return out;
}

json table2_json(const std::vector<Row>& rows) {
  json out = json::array();
  for (const Row& row : rows) {
    json j = {{"assembly", row.name},
              {"status", row.sequence_status ? to_string(*row.sequence_status) : "not run"},
              {"optimal", nullptr},
              {"random", nullptr}};
    if (row.sequence_status && !sequence_ok(row)) j["message"] = row.sequence_message;
    if (sequence_ok(row)) {
      j["optimal"] = objective_json(row);
      if (row.random) {
        json r;
        for (int f = 0; f < 4; ++f) r["f" + std::to_string(f + 1) + (f == 2 ? "_cm" : "")] = random_f(*row.random, f);
        r["samples"] = row.random->samples;
        r["draws"] = row.random->draws;
        j["random"] = r;
      }
    }
    if (row.paper) {
      j["paper"] = {{"optimal", paper_objective_json(*row.paper, 0)}, {"random", paper_objective_json(*row.paper, 1)}};
      j["meets"] = meets_objective(row);
    } else {
      j["paper"] = nullptr;
    }
    out.push_back(j);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------------------
// Chart

/// The gnuplot data: one stacked bar per assembly for tandem and one for the paper (when it has the assembly).
std::string chart_data(const std::vector<Row>& rows) {
  const std::vector<std::string> names = tandem::pipeline::stage_names();
  std::ostringstream d;
  d << "label";
  for (const std::string& n : names) d << ' ' << n;
  d << '\n';
  for (const Row& row : rows) {
    d << '"' << row.name << " (tandem"
      << (row.status == Status::Succeeded ? "" : ", " + row.stopped_at + " " + to_string(row.status)) << ")\"";
    for (const StageCell& c : row.stages) d << ' ' << format("%.3f", c.timed ? c.seconds : 0.0);
    d << '\n';
    if (!row.paper) continue;
    d << '"' << row.name << " (paper)\"";
    for (const std::string& n : names) {
      double s = 0.0;
      for (std::size_t k = 0; k < kPaperStages.size(); ++k)
        if (n == kPaperStages[k]) s = row.paper->seconds[k];
      d << ' ' << format("%.3f", s);
    }
    d << '\n';
  }
  return d.str();
}

std::string chart_script(std::size_t stages, const std::string& title) {
  std::ostringstream g;
  g << "# Stage seconds per assembly, tandem beside the Fabrica paper's Table 1 (written by paper_tables).\n"
       "# Run in this folder: gnuplot stage_times.gp\n"
       "set terminal pngcairo size 1400,700 noenhanced font \",10\"\n"
       "set output 'stage_times.png'\n"
       "set title \""
    << title
    << "\"\n"
       "set style data histograms\n"
       "set style histogram rowstacked\n"
       "set style fill solid 0.85 border -1\n"
       "set boxwidth 0.75\n"
       "set ylabel 'seconds'\n"
       "set grid ytics\n"
       "set key inside left top\n"
       "set xtics rotate by -35 left\n"
       "set bmargin 10\n"
       "set rmargin 22\n"
       "plot 'stage_times.dat' using 2:xtic(1) title columnheader(2)";
  if (stages > 1) g << ", for [i=3:" << stages + 1 << "] '' using i title columnheader(i)";
  g << '\n';
  return g.str();
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// ---------------------------------------------------------------------------------------------------------------

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        const auto start = line.find_first_not_of(' ', colon + 1);
        return start == std::string::npos ? "unknown" : line.substr(start);
      }
    }
  return "unknown";
}

void write_file(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out.flush()) throw std::runtime_error(file.string() + ": cannot write the file");
}

/// Prints the usage after `problem` (to stderr, exit code 2) or, for --help, to stdout (exit code 0).
int usage(const char* program, const std::string& problem, bool help = false) {
  std::fprintf(help ? stdout : stderr,
               "%s: %s\nusage: %s [ASSEMBLY_DIR...] [--out DIR] [--workers N] [--seed S] [--workcell NAME|FILE]\n",
               program, problem.c_str(), program);
  return help ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  const unsigned cores = std::thread::hardware_concurrency();
  std::size_t workers = cores ? cores : 1;
  tandem::pipeline::PlanRequest request;  // what `tandem plan` builds from its flags: defaults but these
  fs::path out = "paper_tables_out";
  std::vector<fs::path> dirs;
  std::string command = argv[0];
  for (int i = 1; i < argc; ++i) command += " " + std::string(argv[i]);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--help" || a == "-h")
      return usage(argv[0], "the whole pipeline per assembly beside the paper's tables", true);
    if (a == "--out" || a == "--workers" || a == "--seed" || a == "--workcell") {
      if (!has_value) return usage(argv[0], a + " needs a value");
      const std::string v = argv[++i];
      char* end = nullptr;
      if (a == "--out") {
        out = v;
      } else if (a == "--workcell") {
        request.workcell = v;
      } else if (a == "--workers") {
        workers = std::strtoul(v.c_str(), &end, 10);
        if (*end || workers == 0) return usage(argv[0], "--workers expects a positive integer, got '" + v + "'");
      } else {
        request.seed = std::strtoull(v.c_str(), &end, 10);
        if (*end || v.empty()) return usage(argv[0], "--seed expects a non-negative integer, got '" + v + "'");
      }
    } else if (a.rfind("--", 0) == 0) {
      return usage(argv[0], "unknown option '" + a + "'");
    } else {
      dirs.emplace_back(a);
    }
  }
  if (dirs.empty()) {
    const fs::path root = tandem::bench::fabrica_root(argv[0]);
    if (root.empty()) return 77;
    for (const Paper& p : kPaper) dirs.push_back(root / p.folder);
  }
  const tandem::pipeline::PlanOptions options = tandem::pipeline::plan_options(request);

  tandem::planner::ThreadPoolExecutor executor(workers);
  tandem::client::TerminalProgress bar;
  std::vector<Row> rows;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const std::string prefix =
        "[" + std::to_string(i + 1) + "/" + std::to_string(dirs.size()) + "] " + assembly_name(dirs[i]);
    AssemblyProgress progress(bar, prefix);
    rows.push_back(run_one(dirs[i], options, executor, progress));
    const Row& row = rows.back();
    progress.progress("total", 1.0, format("%.2f s, ", row.total_s) + status_text(row));
  }

  const std::string model = cpu_model();
  std::ostringstream md;
  md << "command: `" << command << "`\n\n"
     << "machine: " << cores << " cores (" << model << "), " << executor.concurrency() << " workers, seed "
     << request.seed << ", workcell " << request.workcell << "\n\n"
     << "### Table 1: planning seconds per stage (tandem beside the paper)\n\n"
     << "total: wall time of the whole run (load and verify included; the paper has neither). target: total ≤ 1/10 "
        "of the paper's total. A stage that did not succeed shows its status (and its seconds); later stages did not "
        "run (—), and the total is the time to that verdict.\n\n"
     << table1_markdown(rows) << "\n"
     << "### Table 2: objectives, optimal / random (tandem beside the paper)\n\n"
     << "f1 supportive holds ↑, f2 hold grasps taken ↓, f3 move torque ↓ (cm), f4 hold quality ↑; random: mean of "
        "the sampled feasible sequences. meets: f1 ≥ and f2 ≤ the paper's optimum.\n\n"
     << table2_markdown(rows);

  std::error_code ec;
  fs::create_directories(out / "reports", ec);
  if (ec) {
    std::fprintf(stderr, "%s: %s: cannot create the folder (%s)\n", argv[0], out.c_str(), ec.message().c_str());
    return 1;
  }
  const std::string title = "Planning seconds per stage: tandem (" + std::to_string(executor.concurrency()) +
                            " workers, " + model + ") beside the Fabrica paper (Table 1)";
  write_file(out / "stage_times.dat", chart_data(rows));
  write_file(out / "stage_times.gp", chart_script(tandem::pipeline::stage_names().size(), title));
  bool chart = false;
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    std::fprintf(stderr, "%s: gnuplot is not installed (Debian package gnuplot-nox): no stage_times.png\n", argv[0]);
  } else {
    chart = std::system(("cd " + shell_quote(out.string()) + " && gnuplot stage_times.gp").c_str()) == 0;
    if (!chart) std::fprintf(stderr, "%s: gnuplot failed on %s/stage_times.gp: no PNG\n", argv[0], out.c_str());
  }
  if (chart) md << "\n![stage seconds beside the paper's](stage_times.png)\n";
  write_file(out / "paper_tables.md", md.str());

  json doc = {{"format", "tandem.paper_tables/1"},
              {"command", command},
              {"machine", {{"cores", cores}, {"cpu_model", model}}},
              {"workers", executor.concurrency()},
              {"seed", request.seed},
              {"workcell", request.workcell},
              {"stages", tandem::pipeline::stage_names()},
              {"target_fraction", kTargetFraction},
              {"table1", table1_json(rows)},
              {"table2", table2_json(rows)},
              {"markdown", "paper_tables.md"},
              {"chart", chart ? json("stage_times.png") : json(nullptr)},
              {"reports", json::object()}};
  for (const Row& row : rows)
    if (!row.report.is_null()) {
      const std::string file = "reports/" + row.name + ".report.json";
      write_file(out / file, row.report.dump(2));
      doc["reports"][row.name] = file;
    }
  write_file(out / "paper_tables.json", doc.dump(2));

  std::printf("%s\nwrote %s (paper_tables.md, paper_tables.json, reports/, stage_times.dat, stage_times.gp%s)\n",
              md.str().c_str(), out.c_str(), chart ? ", stage_times.png" : "");
  return 0;
}
