voxwall_module(NAME wavelet DEPENDS core PRIVATE_LIBS PkgConfig::ZSTD)
