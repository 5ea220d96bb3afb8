// aquatof sweep EXPERIMENT.yaml: run an experiment's cells (local backend), or one cell (--cell),
// or only collect the finished cells (--collect). experiments/README.md documents the format.
#include <cstdio>
#include <filesystem>
#include <optional>

#include "aquatof/core/error.h"
#include "aquatof/experiments/slurm.h"
#include "aquatof/experiments/sweep.h"
#include "aquatof_demo_scene.h"
#include "command.h"

namespace aquatof::cli {
namespace {

class SweepCommand : public Command {
 public:
  CLI::App* Add(CLI::App& app, int* threads) override {
    threads_ = threads;
    CLI::App* sub = app.add_subcommand(
        "sweep", "run an experiment (experiments/*.yaml): its cells, then summary and figures");
    sub->add_option("experiment", file_, "experiment file (YAML)")->required();
    sub->add_option("--out", out_, "results directory (default results/NAME)");
    sub->add_option("--jobs", jobs_, "cells run at a time (local backend; default 1)")
        ->check(CLI::Range(1, 256));
    sub->add_option("--backend", backend_, "local (this machine) or slurm (a job array)")
        ->check(CLI::IsMember({"local", "slurm"}));
    sub->add_option("--partition", slurm_.partition, "Slurm partition (default: the cluster's)");
    sub->add_option("--account", slurm_.account, "Slurm account");
    sub->add_option("--sbatch-arg", slurm_.sbatch_args, "extra sbatch argument (repeatable)");
    sub->add_flag("--no-wait", no_wait_, "slurm: submit and return; collect later with --collect");
    sub->add_option("--poll-seconds", slurm_.poll_seconds,
                    "slurm: how often squeue is asked while waiting (default 2)")
        ->check(CLI::Range(0.05, 3600.0));
    sub->add_option("--cell", cell_, "run only this cell, in this process (what the runner spawns)")
        ->check(CLI::NonNegativeNumber);
    sub->add_option("--set", overrides_, "override an experiment key: key.path=value");
    sub->add_flag("--collect", collect_only_,
                  "only merge the finished cells into summary.csv, README.md and figures/");
    sub->add_flag("--force", force_, "re-run finished cells too");
    sub->add_option("--source-dir", source_dir_,
                    "source tree whose plots/ draws the figures (default: the tree the experiment "
                    "file is in, else the one aquatof was built from)");
    AddThreadsOption(sub, threads);
    return sub;
  }

  int Run() override {
    const Experiment e = LoadExperiment(file_, overrides_);
    const std::filesystem::path results =
        out_.empty() ? std::filesystem::path("results") / e.name : std::filesystem::path(out_);
    const std::filesystem::path source = PlotSourceDir();
    if (cell_) {
      RunCell(e, static_cast<std::size_t>(*cell_), results);
      std::printf("aquatof sweep: %s cell %d done (%s)\n", e.name.c_str(), *cell_,
                  CellDir(results, static_cast<std::size_t>(*cell_)).string().c_str());
      return kExitOk;
    }
    if (!collect_only_) {
      SweepOptions o;
      o.results_dir = results;
      o.jobs = jobs_;
      o.threads_per_cell = *threads_;
      o.executable = SelfExecutable();
      o.overrides = overrides_;
      o.force = force_;
      const auto progress = PrintStatusLine;
      SweepReport r;
      if (backend_ == "slurm") {
        slurm_.sweep = o;
        slurm_.wait = !no_wait_;
        r = RunSlurmSweep(e, slurm_, progress);
        if (no_wait_) {
          EndStatusLine();
          std::printf("aquatof sweep: %s: submitted to Slurm; collect with --collect\n",
                      e.name.c_str());
          return kExitOk;
        }
      } else {
        r = RunLocalSweep(e, o, progress);
      }
      EndStatusLine();
      std::printf(
          "aquatof sweep: %s: %zu cells: %zu run, %zu finished before, %zu failed (%.1f s)\n",
          e.name.c_str(), r.cells, r.done, r.skipped, r.failed, r.seconds);
      for (const std::string& f : r.failures) std::printf("  failed: %s\n", f.c_str());
      PrintFigureProblems(Collect(e, results, source));
      std::printf("%s", ReconstructionTable(e, results).c_str());
      PrintWhere(results);
      return r.failed ? kExitRuntime : kExitOk;
    }
    // Nothing to merge is a mistake (a wrong --out, or the sweep never ran), not an empty table.
    std::size_t finished = 0;
    for (std::size_t i = 0; i < e.num_cells(); ++i)
      finished += std::filesystem::exists(CellDir(results, i) / "cell.json");
    if (finished == 0)
      throw InputError(results.string(), 0, "--collect",
                       "no finished cell to collect (run the sweep into this directory first)");
    PrintFigureProblems(Collect(e, results, source));
    PrintWhere(results);
    return kExitOk;
  }

 private:
  // Where plots/ is: --source-dir (which must have one), else the source tree the experiment
  // file is in (experiments/NAME.yaml), else an installed aquatof's share/aquatof beside this
  // binary, else the tree this binary was built from; empty if none.
  std::filesystem::path PlotSourceDir() const {
    namespace fs = std::filesystem;
    if (!source_dir_.empty()) {
      if (!fs::is_directory(fs::path(source_dir_) / "plots"))
        throw InputError(source_dir_, 0, "--source-dir", "has no plots/ directory");
      return source_dir_;
    }
    const fs::path tree = fs::absolute(file_).parent_path().parent_path();
    if (fs::is_directory(tree / "plots")) return tree;
    if (const fs::path installed = InstalledDataDir(); !installed.empty()) return installed;
    if (fs::is_directory(fs::path(kSourceDir) / "plots")) return kSourceDir;
    return {};
  }
  static void PrintFigureProblems(const std::vector<std::string>& problems) {
    for (const std::string& p : problems) std::fprintf(stderr, "aquatof: warning: %s\n", p.c_str());
  }
  static void PrintWhere(const std::filesystem::path& results) {
    std::printf("  results:  %s/ (summary.csv, README.md, figures/, cells/)\n",
                results.string().c_str());
  }

  int* threads_ = nullptr;
  std::string file_, out_, source_dir_;
  int jobs_ = 1;
  std::string backend_ = "local";
  SlurmOptions slurm_;
  bool no_wait_ = false;
  std::optional<int> cell_;
  std::vector<std::string> overrides_;
  bool collect_only_ = false, force_ = false;
};

}  // namespace
}  // namespace aquatof::cli

AQUATOF_REGISTER_COMMAND(40, aquatof::cli::SweepCommand)
