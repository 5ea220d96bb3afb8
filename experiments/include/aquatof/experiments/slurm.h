#pragma once
// The Slurm backend of `aquatof sweep`: the unfinished cells of an experiment are
// submitted as one job array (sbatch --array); each task runs
// `aquatof sweep EXPERIMENT --cell N --out RESULTS`, so results land in the same layout as with
// the local backend, on a filesystem shared by the submitting host and the compute nodes.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "aquatof/experiments/sweep.h"

namespace aquatof {

struct SlurmOptions {
  SweepOptions sweep;     // results_dir, executable, overrides, force, threads_per_cell
  std::string partition;  // empty: the cluster's default
  std::string account;    // empty: none
  std::vector<std::string> sbatch_args;  // extra arguments passed to sbatch verbatim
  bool wait = true;                      // wait for the array (and its retries), then collect
  double poll_seconds = 2;               // squeue/sacct polling interval while waiting
};

// Submits the unfinished cells (array task ids below 1000: larger cell indices go to further
// arrays with an offset), waits for them (when options.wait; polling squeue), resubmits failed
// cells up to e.retries times, and reports like RunLocalSweep (failures.json). Cells still
// pending or running in a submission recorded in RESULTS/slurm/jobs.json are waited for, not
// submitted again. Writes RESULTS/slurm/ (batch scripts, jobs.json, logs/); does not collect.
// Throws InputError if sbatch or squeue is not on PATH (exit code 2 at the CLI), before writing
// anything; RuntimeError if sbatch refuses the job.
SweepReport RunSlurmSweep(const Experiment& e, const SlurmOptions& options,
                          const std::function<void(const std::string&)>& progress);

}  // namespace aquatof
