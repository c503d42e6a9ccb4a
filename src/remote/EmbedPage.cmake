# Writes the remote page (IN) into a C++ source (OUT) as one raw string literal.
file(READ ${IN} text)
string(FIND "${text}" ")voxwallpage\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${IN} contains the raw string's delimiter")
endif()
file(WRITE ${OUT} "// Generated from src/remote/page/remote.html by EmbedPage.cmake.\n"
  "#include \"voxwall/remote/RemoteServer.h\"\n"
  "namespace voxwall::remote {\n"
  "std::string_view remotePage() {\n"
  "    return R\"voxwallpage(${text})voxwallpage\";\n"
  "}\n"
  "}  // namespace voxwall::remote\n")
