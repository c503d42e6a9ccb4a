# cluster: MPI only — MpiSession and its deadline waits, the frame channel and swap barrier, the
# MPI transport, the render-node worker loop, the MPI front-end start-up and the nodes' windows
# (rank 0 the front-end, ranks 1..N-1 the render nodes). The MPI-free engine they drive is the
# node module. Only this module includes <mpi.h>, and only in its private sources: the public
# headers are MPI-free, and MPI is a private dependency.
find_package(MPI REQUIRED COMPONENTS CXX)
voxwall_module(NAME cluster DEPENDS core wall store node PRIVATE_DEPENDS render display
  PRIVATE_LIBS MPI::MPI_CXX nlohmann_json::nlohmann_json)

# Multi-rank tests: a driver that launches `mpirun ... voxwall render|view ...` and checks the
# outputs (the viewer's under its own Xvfb). Label "mpi" (not "unit": the ASan job skips them). RUN_SERIAL because five llvmpipe
# ranks already oversubscribe a 2-core machine.
file(GLOB mpi_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/mpi/*.cpp)
if(mpi_tests)
  add_executable(cluster_mpi_tests ${mpi_tests})
  set_target_properties(cluster_mpi_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(cluster_mpi_tests PRIVATE voxwall::render voxwall::store nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
  target_include_directories(cluster_mpi_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
  target_compile_definitions(cluster_mpi_tests PRIVATE
    VOXWALL_EXE="$<TARGET_FILE:voxwall>"
    VOXWALL_MPIRUN="${MPIEXEC_EXECUTABLE}"
    VOXWALL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(cluster_mpi_tests voxwall)
  include(GoogleTest)
  # One label only: a list here would be split into property/value pairs by gtest_discover_tests.
  gtest_discover_tests(cluster_mpi_tests
    PROPERTIES LABELS mpi RUN_SERIAL TRUE TIMEOUT 90 ENVIRONMENT LP_NUM_THREADS=1
    DISCOVERY_TIMEOUT 60)
endif()
voxwall_xvfb_tests(NodeWindowsTest.WindowedTilesSitWhereTheyAreOnTheWall
  NodeWindowsTest.FullscreenCoversTheMonitorAndAMissingOneIsAnError
  NodeWindowsTest.GlPicturesAreDrawnIntoTheWindowsWithoutAReadback)
