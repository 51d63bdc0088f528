# SPDX-License-Identifier: MIT
# One render across MPI ranks (issue 24): `mpiexec -n 2` against one process, byte for byte.
# The test runs (and skips with its reason) whether or not gbgi was built with MPI; .ci/run sets
# GBGI_REQUIRE_MPI=1, which makes a skip a failure.
gb_add_test(mpi SOURCES test_mpi.c LABELS render TIMEOUT 900)
add_dependencies(test_mpi gbgi)
if(GB_MPI AND MPIEXEC_EXECUTABLE)
  # Open MPI runs 2 ranks on fewer cores only with --oversubscribe (MPICH's launcher always does).
  execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE GB_MPIEXEC_VERSION ERROR_QUIET)
  set(GB_MPIEXEC "${MPIEXEC_EXECUTABLE}")
  if(GB_MPIEXEC_VERSION MATCHES "Open MPI|OpenRTE")
    string(APPEND GB_MPIEXEC " --oversubscribe")
  endif()
  set_property(TEST mpi APPEND PROPERTY ENVIRONMENT "GBGI_MPIEXEC=${GB_MPIEXEC}")
endif()
