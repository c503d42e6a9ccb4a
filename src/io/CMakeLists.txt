# io: input readers. libtiff, libpng and GDCM stay private to this module.
find_package(TIFF REQUIRED)
find_package(PNG REQUIRED)
find_package(GDCM REQUIRED)
include(${GDCM_USE_FILE})
voxwall_module(NAME io DEPENDS core PRIVATE_LIBS ZLIB::ZLIB TIFF::TIFF PNG::PNG gdcmMSFF)
