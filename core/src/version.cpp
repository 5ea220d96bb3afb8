#include "aquatof/core/version.h"

#include <aquatof_git_revision.h>
#include <aquatof_version.h>

namespace aquatof {

const char* Version() {
  return AQUATOF_VERSION;
}

const char* GitRevision() {
  return AQUATOF_GIT_REVISION;
}

nlohmann::json GeneratorJson() {
  return {{"name", "aquatof"}, {"version", Version()}, {"git_revision", GitRevision()}};
}

}  // namespace aquatof
