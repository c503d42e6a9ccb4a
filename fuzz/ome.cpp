// fuzz/ome.cpp — the OME-XML and ImageJ page layouts (src/io TiffLayout, expat): the input's
// first two bytes are the file's page count (1 + byte 0 % 64) and samples per pixel (1 or 3, by
// byte 1's low bit), the rest is the first page's ImageDescription. The pages are 4 x 3, as in
// the seeds. Every accepted layout is then walked as TiffReader does (each plane's page), which
// must stay inside the pages.
#include <cstdint>
#include <string_view>

#include "TiffLayout.h"
#include "voxwall/core/Error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 2) return 0;
    const int64_t pages = 1 + data[0] % 64;
    const int spp = (data[1] & 1) ? 3 : 1;
    const std::string_view description(reinterpret_cast<const char*>(data + 2), size - 2);
    try {
        const auto l = voxwall::io::tiffStackLayout("input.ome.tif", description, pages, spp, 4, 3);
        if (!l) return 0;
        if (l->c < 1 || l->z < 1 || l->t < 1 || l->c * l->z * l->t > pages) __builtin_trap();
        // OME names every stored channel (empty where unnamed); ImageJ names none.
        if (l->kind == "OME-TIFF" && spp == 1 && int64_t(l->names.size()) != l->c) __builtin_trap();
        if (l->kind != "OME-TIFF" && !l->names.empty()) __builtin_trap();
        for (int64_t t = 0; t < l->t; ++t)
            for (int64_t z = 0; z < l->z; ++z)
                for (int64_t c = 0; c < l->c; ++c) {
                    const int64_t p = l->page(c, z, t);
                    if (p < 0 || p >= pages) __builtin_trap();
                }
    } catch (const voxwall::Error&) {
    }
    return 0;
}
