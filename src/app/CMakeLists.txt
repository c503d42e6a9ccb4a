# The `voxwall` command. Each subcommand lives in its own commands/<Name>Command.cpp and
# registers itself (see Command.h), so modules add commands without touching main.cpp.
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_executable(voxwall ${app_srcs})
target_include_directories(voxwall PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set(app_modules core io wavelet store)
foreach(m wall view render render_gl render_cpu display node cluster remote viewer)
  if(TARGET voxwall_${m})
    list(APPEND app_modules ${m})
  endif()
endforeach()
foreach(m ${app_modules})
  target_link_libraries(voxwall PRIVATE voxwall::${m})
endforeach()
target_link_libraries(voxwall PRIVATE CLI11::CLI11)
target_compile_definitions(voxwall PRIVATE VOXWALL_VERSION="${PROJECT_VERSION}")

# Command-line tests: run the built executable, check exit codes, messages and outputs.
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*.cpp)
if(cli_tests)
  add_executable(app_tests ${cli_tests})
  set_target_properties(app_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # The tests craft input files themselves (gzip, TIFF, PNG, DICOM), with the libraries io keeps
  # private.
  find_package(TIFF REQUIRED)
  find_package(PNG REQUIRED)
  find_package(GDCM REQUIRED)
  target_link_libraries(app_tests PRIVATE GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
    ZLIB::ZLIB TIFF::TIFF PNG::PNG gdcmMSFF)
  target_include_directories(app_tests PRIVATE ${GDCM_INCLUDE_DIRS})
  target_include_directories(app_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
  foreach(m ${app_modules})
    target_link_libraries(app_tests PRIVATE voxwall::${m})
  endforeach()
  target_compile_definitions(app_tests PRIVATE
    VOXWALL_MRI_HEAD="${VOXWALL_MRI_HEAD}"
    VOXWALL_EXE="$<TARGET_FILE:voxwall>"
    VOXWALL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(app_tests voxwall)
  include(GoogleTest)
  gtest_discover_tests(app_tests PROPERTIES LABELS "cli" DISCOVERY_TIMEOUT 60)
  voxwall_xvfb_tests(ViewCli.FallbackWhileDraggingThenLevelsInOrderAndTheCacheWorks
    ViewCli.HullPrefetchMakesTheDragCheaper ViewCli.ErrorsAreOneLine
    RemoteCli.APostMovesTheWallAndRequestsWithoutTheTokenChangeNothing)
endif()

# The web remote's page in a real browser (headless Chromium through chromedriver and Selenium),
# against `voxwall view --remote` on an Xvfb of its own.
add_test(NAME RemotePage.InChromium
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/src/remote/test/remote_page_test.py $<TARGET_FILE:voxwall>)
set_tests_properties(RemotePage.InChromium PROPERTIES LABELS cli RESOURCE_LOCK xvfb TIMEOUT 180)
