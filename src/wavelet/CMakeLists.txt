voxwall_module(NAME wavelet DEPENDS core LIBS PkgConfig::ZSTD)
