# The git revision is recorded in every output directory. It is read at build
# time (not configure time) so that a rebuild after a commit picks it up.
set(AQUATOF_GIT_HEADER ${CMAKE_BINARY_DIR}/generated/aquatof_git_revision.h)
add_custom_target(aquatof_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${AQUATOF_GIT_HEADER}
          -P ${CMAKE_SOURCE_DIR}/cmake/WriteGitRevision.cmake
  BYPRODUCTS ${AQUATOF_GIT_HEADER}
  COMMENT "Recording git revision")
