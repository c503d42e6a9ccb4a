# remote: `voxwall view --remote`, the web remote-control page and its API, served by the
# front-end on a thread of its own (Boost.Beast: HTTP and WebSocket on Boost.Asio, header-only,
# Debian's libboost-dev) with pictures as JPEG (libturbojpeg). The page is a file of this folder
# (page/remote.html) compiled into the binary as a string: nothing is read from disk at run time.
find_package(Boost 1.74 REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
voxwall_module(NAME remote DEPENDS core render view
  LIBS nlohmann_json::nlohmann_json
  PRIVATE_LIBS Boost::headers PkgConfig::TURBOJPEG Threads::Threads)

set(page ${CMAKE_CURRENT_SOURCE_DIR}/page/remote.html)
set(page_cpp ${CMAKE_CURRENT_BINARY_DIR}/RemotePage.cpp)
add_custom_command(OUTPUT ${page_cpp}
  COMMAND ${CMAKE_COMMAND} -DIN=${page} -DOUT=${page_cpp} -P ${CMAKE_CURRENT_SOURCE_DIR}/EmbedPage.cmake
  DEPENDS ${page} ${CMAKE_CURRENT_SOURCE_DIR}/EmbedPage.cmake
  COMMENT "Embedding the remote page")
target_sources(voxwall_remote PRIVATE ${page_cpp})
# Beast's strings as std::string_view (Boost 1.74 defaults to boost::string_view).
target_compile_definitions(voxwall_remote PRIVATE BOOST_BEAST_USE_STD_STRING_VIEW)
