#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"
#include "aquatof/experiments/sweep.h"
#include "aquatof/recon/pipeline.h"
#include "aquatof/score/coloured_ply.h"
#include "aquatof/sim/snapshot.h"
#include "runner_util.h"

extern char** environ;

namespace aquatof {
namespace {

using nlohmann::json;
using runner::Duration;
using runner::LastLine;

pid_t Spawn(const std::vector<std::string>& args, const std::filesystem::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0].c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw RuntimeError("cannot start " + args[0] + ": " + std::strerror(rc));
  return pid;
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

SweepReport RunLocalSweep(const Experiment& e, const SweepOptions& o,
                          const std::function<void(const std::string&)>& progress) {
  SweepReport report;
  report.cells = e.num_cells();
  WriteExperimentRecord(e, o.results_dir);
  std::vector<std::size_t> pending;
  for (std::size_t i = 0; i < report.cells; ++i) {
    if (!o.force && CellDone(o.results_dir, i)) {
      ++report.skipped;
      continue;
    }
    if (o.force) std::filesystem::remove(CellDir(o.results_dir, i) / "cell.json");
    pending.push_back(i);
  }
  const int jobs = std::max(1, o.jobs);
  const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
  const int threads =
      o.threads_per_cell > 0 ? o.threads_per_cell : std::max(1, static_cast<int>(cores) / jobs);
  const auto t0 = std::chrono::steady_clock::now();
  std::map<pid_t, std::pair<std::size_t, int>> running;  // pid -> (cell, attempt)
  std::vector<std::pair<std::size_t, int>> queue;
  for (std::size_t i : pending) queue.emplace_back(i, 0);
  std::size_t next = 0, finished = 0;
  auto report_progress = [&] {
    if (!progress) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t total = pending.size();
    const int width = 30;
    const int filled =
        total ? static_cast<int>(width * static_cast<double>(finished) / static_cast<double>(total))
              : width;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar += std::string(static_cast<std::size_t>(width - filled), '-');
    std::ostringstream s;
    s << "sweep " << e.name << ": [" << bar << "] " << finished << "/" << total << " cells";
    if (report.skipped) s << " (+" << report.skipped << " done before)";
    if (report.failed) s << ", " << report.failed << " failed";
    s << ", " << running.size() << " running";
    if (finished > 0 && finished < total)
      s << ", ETA "
        << Duration(elapsed / static_cast<double>(finished) *
                    static_cast<double>(total - finished));
    else if (finished == total)
      s << ", " << Duration(elapsed);
    progress(s.str());
  };
  while (next < queue.size() || !running.empty()) {
    while (next < queue.size() && static_cast<int>(running.size()) < jobs) {
      const auto [cell, attempt] = queue[next++];
      const std::filesystem::path dir = CellDir(o.results_dir, cell);
      std::filesystem::create_directories(dir);
      std::vector<std::string> args = {
          o.executable.string(),  "sweep", e.file.string(),        "--cell",
          std::to_string(cell),   "--out", o.results_dir.string(), "--threads",
          std::to_string(threads)};
      for (const std::string& s : o.overrides) {
        args.push_back("--set");
        args.push_back(s);
      }
      running[Spawn(args, dir / "log.txt")] = {cell, attempt};
    }
    report_progress();
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const auto [cell, attempt] = it->second;
    running.erase(it);
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && CellDone(o.results_dir, cell);
    if (ok) {
      ++report.done;
      ++finished;
    } else if (attempt < e.retries) {
      queue.emplace_back(cell, attempt + 1);
    } else {
      ++report.failed;
      ++finished;
      const std::filesystem::path log = CellDir(o.results_dir, cell) / "log.txt";
      std::ostringstream msg;
      msg << CellDir(o.results_dir, cell).filename().string() << ": "
          << (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status))
                                : std::string("killed"))
          << " after " << attempt + 1 << " attempt(s): " << LastLine(log)
          << " (log: " << log.string() << ")";
      report.failures.push_back(msg.str());
    }
  }
  report_progress();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json failures = report.failures;
  WriteFileAtomic(o.results_dir / "failures.json", failures.dump(2) + "\n", true);
  return report;
}

void Collect(const Experiment& e, const std::filesystem::path& results_dir,
             const std::filesystem::path& source_dir) {
  // Columns: the grid, the pipeline, then fixed metrics; numbers with 6 significant digits.
  const std::vector<std::string> frame_cols = {
      "valid_fraction",      "centre_valid_fraction", "centre_hit_valid_fraction",
      "centre_reported_z_m", "centre_true_z_m",       "centre_temporal_std_m"};
  const std::vector<std::string> score_cols = {
      "n_points",     "mean_m",    "mean_abs_m",   "std_m",  "rms_m",
      "median_abs_m", "p95_abs_m", "completeness", "fscore", "flatness_rms_m"};
  bool calibration_cols =
      e.refractive_calibration &&
      std::find(e.pipelines.begin(), e.pipelines.end(), "exact") != e.pipelines.end();
  for (const std::string& p : e.pipelines) calibration_cols |= NeedsPinholeCalibration(p);
  std::ostringstream csv;
  csv << "cell";
  for (const GridAxis& a : e.grid) csv << ',' << a.name;
  if (!e.pipelines.empty()) csv << ",pipeline";
  for (const auto& c : frame_cols) csv << ',' << c;
  if (!e.pipelines.empty()) {
    for (const auto& c : score_cols) csv << ',' << c;
    csv << ",completeness_observed,fscore_observed,aligned_mean_abs_m,aligned_std_m,tracked,resets";
    if (calibration_cols) csv << ",calib_fx_ratio,reprojection_rms_px";
  }
  csv << '\n';
  std::vector<std::string> missing;
  std::ostringstream table;
  for (std::size_t i = 0; i < e.num_cells(); ++i) {
    const std::filesystem::path f = CellDir(results_dir, i) / "cell.json";
    if (!std::filesystem::exists(f)) {
      missing.push_back(CellDir(results_dir, i).filename().string());
      continue;
    }
    const json cell = ReadCellRecord(f, e);
    const json& fr = cell.at("frames");
    auto row_start = [&](std::ostringstream& out) {
      out << i;
      for (const auto& [k, v] : e.CellParameters(i)) out << ',' << v;
    };
    auto frame_values = [&](std::ostringstream& out) {
      for (const auto& c : frame_cols) out << ',' << Fmt(fr.value(c, 0.0));
    };
    if (e.pipelines.empty()) {
      row_start(csv);
      frame_values(csv);
      csv << '\n';
    } else {
      for (const std::string& p : e.pipelines) {
        row_start(csv);
        csv << ',' << p;
        frame_values(csv);
        const json& pj = cell.at("pipelines").at(p);
        const json& sc = pj.at("score");
        for (const auto& c : score_cols)
          csv << ',' << (sc.contains(c) && sc.at(c).is_number() ? Fmt(sc.at(c).get<double>()) : "");
        const json& ob = pj.contains("observed") ? pj.at("observed") : json();
        for (const char* c : {"completeness", "fscore"})
          csv << ',' << (ob.is_object() ? Fmt(ob.at(c).get<double>()) : "");
        const json& al = pj.contains("score_aligned") ? pj.at("score_aligned") : json();
        for (const char* c : {"mean_abs_m", "std_m"})
          csv << ',' << (al.is_object() && al.at(c).is_number() ? Fmt(al.at(c).get<double>()) : "");
        csv << ',' << pj.at("recon").value("tracked", 0) << ','
            << pj.at("recon").value("resets", 0);
        if (calibration_cols) {
          // The calibration this pipeline used (cell.json "calibration"): the fitted focal length
          // over the device's, and the model's reprojection error of the frame's true points.
          const json* model = nullptr;
          if (cell.contains("calibration")) {
            const json& c = cell.at("calibration");
            const char* key = NeedsPinholeCalibration(p) ? "pinhole"
                              : p == "exact"             ? "refractive"
                                                         : "";
            if (*key && c.contains(key)) model = &c.at(key);
          }
          const json* rep = model && model->at("reprojection").contains("rms_px")
                                ? &model->at("reprojection").at("rms_px")
                                : nullptr;
          csv << ',' << (model ? Fmt(model->at("fx_ratio").get<double>()) : "") << ','
              << (rep ? Fmt(rep->get<double>()) : "");
        }
        csv << '\n';
      }
    }
  }
  WriteFileAtomic(results_dir / "summary.csv", csv.str(), true);

  // A dataset-generation experiment (measure.keep_datasets): the manifest of the datasets.
  std::size_t manifest_frames = 0, manifest_datasets = 0;
  if (e.keep_datasets) {
    json manifest = {{"format", "aquatof-manifest/1"},
                     {"experiment", e.name},
                     {"seed", e.seed},
                     {"datasets", json::array()}};
    for (std::size_t i = 0; i < e.num_cells(); ++i) {
      const std::filesystem::path f = CellDir(results_dir, i) / "cell.json";
      if (!std::filesystem::exists(f)) continue;
      const json cell = ReadCellRecord(f, e);
      json params = json::object();
      for (const auto& [k, v] : e.CellParameters(i)) params[k] = v;
      const int frames = cell.at("frames").value("count", 0);
      manifest["datasets"].push_back(
          {{"cell", i},
           {"path",
            std::filesystem::relative(CellDir(results_dir, i) / "dataset", results_dir).string()},
           {"parameters", params},
           {"overrides", cell.at("overrides")},
           {"seed", cell.at("seed")},
           {"frames", frames},
           {"valid_fraction", cell.at("frames").value("valid_fraction", 0.0)}});
      manifest_frames += static_cast<std::size_t>(frames);
      ++manifest_datasets;
    }
    WriteFileAtomic(results_dir / "manifest.json", manifest.dump(2) + "\n", true);
  }

  // Figures: heat-map images of the meshes (Embree, sim/snapshot.h), then the plot scripts.
  std::filesystem::create_directories(results_dir / "figures");
  std::vector<std::string> figure_notes;
  if (e.heatmap_images) {
    SnapshotOptions so;
    so.view_direction = ViewDirectionFromName(e.heatmap_view);
    so.width = 480;
    so.height = 400;
    for (std::size_t i = 0; i < std::min<std::size_t>(e.num_cells(), 16); ++i) {
      if (!CellDone(results_dir, i)) continue;
      for (const std::string& p : e.pipelines) {
        const std::filesystem::path dir = CellDir(results_dir, i) / ("recon_" + p);
        std::filesystem::path ply = dir / "heatmap_aligned.ply";
        if (!std::filesystem::exists(ply)) ply = dir / "heatmap.ply";
        if (!std::filesystem::exists(ply)) continue;
        const ColouredMesh m = ReadColouredPly(ply);
        if (m.mesh.vertices.empty()) continue;
        const std::string name = CellDir(results_dir, i).filename().string() + "_" + p + "_" +
                                 ply.stem().string() + ".png";
        WritePngRgb8(results_dir / "figures" / name, RenderSnapshot(m.mesh, m.colours, so), true);
      }
    }
  }
  for (const std::string& script : e.plots) {
    if (source_dir.empty()) {
      figure_notes.push_back(script + " (not drawn: no source tree with plots/)");
      continue;
    }
    const std::filesystem::path s = source_dir / "plots" / script;
    const std::string cmd = "/usr/bin/python3 '" + s.string() + "' '" + results_dir.string() +
                            "' > '" + (results_dir / "figures" / (script + ".log")).string() +
                            "' 2>&1";
    const int rc = std::system(cmd.c_str());
    figure_notes.push_back(script + (rc == 0 ? "" : " (failed, see figures/" + script + ".log)"));
  }

  // README.md: what this is, how to regenerate it, the table next to the thesis's numbers.
  std::ostringstream md;
  md << "# " << e.title << "\n\n" << e.description << "\n\n";
  md << "Regenerate: `build/aquatof sweep "
     << (source_dir.empty() ? e.file : std::filesystem::relative(e.file, source_dir)).string()
     << " --out " << results_dir.filename().string()
     << "` (from the source directory; finished cells are kept).\n\n";
  if (e.keep_datasets) {
    md << "## The datasets (manifest.json)\n\n"
       << manifest_datasets << " datasets, " << manifest_frames
       << " frames in all, each in `cells/cell_NNNN/dataset/` in the dataset layout of "
          "design.md: `dataset.json` (sensor, housing, water, seed, the effective scene), "
          "`depth/` (16-bit Kinect-style Z in mm, 0 invalid), `ir/` (16-bit amplitude), `exr/` "
          "(float depth, amplitude, the true camera-frame point of every pixel and the reason a "
          "pixel is invalid), `groundtruth.txt` (TUM poses, world_from_camera), `depth.txt`, "
          "`truth.ply` (the scene geometry, world frame) and `scene.yaml`. `manifest.json` lists "
          "each dataset's path, grid parameters, scene overrides, seed, frame count and valid "
          "fraction; the table below has the frame statistics of each.\n\n";
  }
  md << "## Results (summary.csv)\n\n";
  std::istringstream rows(csv.str());
  std::string line;
  bool header = true;
  while (std::getline(rows, line)) {
    std::string cellsep;
    for (char c : line) cellsep += c == ',' ? std::string(" | ") : std::string(1, c);
    md << "| " << cellsep << " |\n";
    if (header) {
      const auto n = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',') + 1);
      md << "|";
      for (std::size_t k = 0; k < n; ++k) md << "---|";
      md << "\n";
      header = false;
    }
  }
  if (!e.thesis_rows.empty()) {
    md << "\n## The thesis's values";
    if (!e.thesis_source.empty()) md << " (" << e.thesis_source << ")";
    md << "\n\n";
    std::vector<std::string> cols;
    for (const auto& row : e.thesis_rows)
      for (const auto& [k, v] : row)
        if (std::find(cols.begin(), cols.end(), k) == cols.end()) cols.push_back(k);
    md << "|";
    for (const auto& c : cols) md << ' ' << c << " |";
    md << "\n|";
    for (std::size_t k = 0; k < cols.size(); ++k) md << "---|";
    md << "\n";
    for (const auto& row : e.thesis_rows) {
      md << "|";
      for (const auto& c : cols) {
        std::string v;
        for (const auto& [k, val] : row)
          if (k == c) v = val;
        md << ' ' << v << " |";
      }
      md << "\n";
    }
  }
  if (!figure_notes.empty()) {
    md << "\n## Figures\n\n";
    for (const auto& n : figure_notes) md << "- " << n << "\n";
    for (const auto& entry : std::filesystem::directory_iterator(results_dir / "figures"))
      if (entry.path().extension() == ".png" &&
          entry.path().filename().string().rfind("cell_", 0) != 0)  // not the single heat maps
        md << "\n![" << entry.path().stem().string() << "](figures/"
           << entry.path().filename().string() << ")\n";
  }
  if (!missing.empty()) {
    md << "\n## Missing or failed cells\n\n";
    for (const auto& m : missing) md << "- " << m << "\n";
  }
  WriteFileAtomic(results_dir / "README.md", md.str(), true);
}

std::string ReconstructionTable(const Experiment& e, const std::filesystem::path& results_dir,
                                std::size_t max_cells) {
  if (e.pipelines.empty()) return "";
  std::ostringstream t;
  char line[256];
  auto mm = [](const json& score, const char* key) {
    return score.contains(key) && score.at(key).is_number() ? 1e3 * score.at(key).get<double>()
                                                            : std::nan("");
  };
  // Column width per grid axis: its name or its longest label.
  std::vector<std::size_t> widths;
  std::string params_header;
  for (const GridAxis& a : e.grid) {
    std::size_t w = a.name.size();
    for (const std::string& l : a.labels) w = std::max(w, l.size());
    widths.push_back(w);
    params_header += a.name + std::string(w - a.name.size() + 2, ' ');
  }
  t << "  " << params_header
    << "pipeline  flatness_mm  mean_abs_mm  mean_mm   std_mm  aligned_abs_mm  completeness  "
       "fscore  frames/s  tracked\n";
  for (std::size_t i = 0; i < std::min(max_cells, e.num_cells()); ++i) {
    const std::filesystem::path f = CellDir(results_dir, i) / "cell.json";
    if (!std::filesystem::exists(f)) continue;
    const json cell = ReadCellRecord(f, e);
    std::string params;
    const auto values = e.CellParameters(i);
    for (std::size_t k = 0; k < values.size(); ++k)
      params += values[k].second + std::string(widths[k] - values[k].second.size() + 2, ' ');
    for (const std::string& p : e.pipelines) {
      const json& pj = cell.at("pipelines").at(p);
      const json& sc = pj.at("score");
      const json& ob = pj.contains("observed") ? pj.at("observed") : json();
      const json& al = pj.contains("score_aligned") && pj.at("score_aligned").is_object()
                           ? pj.at("score_aligned")
                           : sc;
      std::snprintf(line, sizeof line,
                    "%-8s  %11.2f  %11.2f  %7.2f  %7.2f  %14.2f  %12.3f  %6.3f  %8.1f  %3d/%d\n",
                    p.c_str(), mm(sc, "flatness_rms_m"), mm(sc, "mean_abs_m"), mm(sc, "mean_m"),
                    mm(sc, "std_m"), mm(al, "mean_abs_m"),
                    ob.is_object() ? ob.value("completeness", 0.0) : std::nan(""),
                    ob.is_object() ? ob.value("fscore", 0.0) : std::nan(""),
                    pj.at("recon").value("frames_per_s", 0.0), pj.at("recon").value("tracked", 0),
                    pj.at("recon").value("frames", 0));
      t << "  " << params << line;
    }
  }
  return t.str();
}

}  // namespace aquatof
