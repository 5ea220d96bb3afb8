#pragma once
// What every output records about the program that wrote it: the version (CMake's
// PROJECT_VERSION) and the git revision of the source tree it was built from.
#include <nlohmann/json.hpp>

namespace aquatof {

const char* Version();      // "MAJOR.MINOR.PATCH"
const char* GitRevision();  // the commit, "-dirty" with uncommitted changes, or "unknown"
// {"name": "aquatof", "version": Version(), "git_revision": GitRevision()}
nlohmann::json GeneratorJson();

}  // namespace aquatof
