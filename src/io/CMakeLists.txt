# io: input readers. libtiff, libpng, GDCM, expat (OME-XML) and blosc (Zarr) stay private to this
# module. GDCM is not linked into voxwall_io: its side of the DICOM reader is the shared module
# libvoxwall_gdcm.so (gdcm/DicomGdcm.cpp), loaded on the first DICOM input (DicomGdcm.h: GDCM's
# libraries and dictionary would cost every process its start-up). It is built beside the
# executables' folder (CMAKE_BINARY_DIR), and the reader also finds it by its build path.
find_package(TIFF REQUIRED)
find_package(PNG REQUIRED)
find_package(GDCM REQUIRED)
find_package(EXPAT REQUIRED)
include(${GDCM_USE_FILE})
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
voxwall_module(NAME io DEPENDS core PRIVATE_LIBS ZLIB::ZLIB TIFF::TIFF PNG::PNG
  EXPAT::EXPAT PkgConfig::ZSTD PkgConfig::BLOSC nlohmann_json::nlohmann_json
  TEST_LIBS gdcmMSFF)

# SourceReader.cpp (scalar type names) is compiled into the module too: it links nothing of io.
add_library(voxwall_gdcm MODULE ${CMAKE_CURRENT_SOURCE_DIR}/gdcm/DicomGdcm.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/SourceReader.cpp)
target_include_directories(voxwall_gdcm PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/src/core/include)
target_link_libraries(voxwall_gdcm PRIVATE gdcmMSFF fmt::fmt)
set_target_properties(voxwall_gdcm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
  CXX_VISIBILITY_PRESET hidden)
add_dependencies(voxwall_io voxwall_gdcm)
target_compile_definitions(voxwall_io PRIVATE
  VOXWALL_GDCM_MODULE_BUILT="$<TARGET_FILE:voxwall_gdcm>")
target_link_libraries(voxwall_io PRIVATE ${CMAKE_DL_LIBS})
