# io: input readers. libtiff, libpng, GDCM and expat (OME-XML) stay private to this module.
find_package(TIFF REQUIRED)
find_package(PNG REQUIRED)
find_package(GDCM REQUIRED)
find_package(EXPAT REQUIRED)
include(${GDCM_USE_FILE})
voxwall_module(NAME io DEPENDS core PRIVATE_LIBS ZLIB::ZLIB TIFF::TIFF PNG::PNG gdcmMSFF EXPAT::EXPAT)
