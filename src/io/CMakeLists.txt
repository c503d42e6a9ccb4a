voxwall_module(NAME io DEPENDS core LIBS ZLIB::ZLIB)
