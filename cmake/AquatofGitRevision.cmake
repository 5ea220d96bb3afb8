# The git revision is recorded in every output directory. It is read at build
# time (not configure time) so that a rebuild after a commit picks it up.
set(AQUATOF_GIT_HEADER ${CMAKE_BINARY_DIR}/generated/aquatof_git_revision.h)
add_custom_target(aquatof_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${AQUATOF_GIT_HEADER}
          -P ${CMAKE_SOURCE_DIR}/cmake/WriteGitRevision.cmake
  BYPRODUCTS ${AQUATOF_GIT_HEADER}
  COMMENT "Recording git revision")

# The version of project() is written once, next to the revision, for every output to record
# (core's version.h); rewritten only when it changes.
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/generated/aquatof_version.h
     CONTENT "#pragma once\n#define AQUATOF_VERSION \"${PROJECT_VERSION}\"\n" @ONLY)
