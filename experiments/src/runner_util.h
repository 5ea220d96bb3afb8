#pragma once
// Helpers shared by the sweep backends (backend.cpp: local, slurm.cpp: Slurm): the last line of a
// cell's log for failure reports, and durations for the progress line.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace aquatof::runner {

// `s` without leading and trailing blanks and line ends.
inline std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  while (!s.empty() && (s.front() == '\n' || s.front() == ' ')) s.erase(0, 1);
  return s;
}

// The last non-blank line of a log file, trimmed ("" if the file is missing or blank).
inline std::string LastLine(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!Trim(line).empty()) last = Trim(line);
  return last;
}

// "42s", "3m07s", "2h05m".
inline std::string Duration(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s) / 3600,
                  (static_cast<int>(s) / 60) % 60);
  return buf;
}

}  // namespace aquatof::runner
