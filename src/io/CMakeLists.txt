# io: input readers. libtiff, libpng, GDCM, expat (OME-XML) and blosc (Zarr) stay private to this
# module.
find_package(TIFF REQUIRED)
find_package(PNG REQUIRED)
find_package(GDCM REQUIRED)
find_package(EXPAT REQUIRED)
include(${GDCM_USE_FILE})
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
voxwall_module(NAME io DEPENDS core PRIVATE_LIBS ZLIB::ZLIB TIFF::TIFF PNG::PNG gdcmMSFF
  EXPAT::EXPAT PkgConfig::ZSTD PkgConfig::BLOSC nlohmann_json::nlohmann_json)
