// TiffLayout.cpp — ImageJ hyperstack descriptions (key=value lines) and OME-XML (expat) turned
// into a page map. Every number is checked against the pages the file has: a layout that cannot
// be told is refused with what was found.
#include "TiffLayout.h"

#include <expat.h>

#include <cmath>
#include <cstdlib>
#include <map>

#include "Spacing.h"
#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"

namespace voxwall::io {

namespace fs = std::filesystem;

int64_t TiffStackLayout::page(int64_t ci, int64_t zi, int64_t ti) const {
    auto index = [&](char a) { return a == 'C' ? ci : a == 'Z' ? zi : ti; };
    auto size = [&](char a) { return a == 'C' ? c : a == 'Z' ? z : t; };
    const int64_t linear =
        index(order[0]) + size(order[0]) * (index(order[1]) + size(order[1]) * index(order[2]));
    if (planePage.empty()) return first + linear;
    return planePage[size_t(linear)];
}

namespace {

// A count from a description: 1..kMaxDim, FormatError otherwise.
int64_t count(const fs::path& path, std::string_view kind, std::string_view key,
              const std::string& text) {
    char* end = nullptr;
    const long long v = std::strtoll(text.c_str(), &end, 10);
    if (text.empty() || end == text.c_str() || *end != '\0' || v < 1 || v > kMaxDim)
        fail<FormatError>(path, "{} with {}='{}': not a count of 1..{}", kind, key, text, kMaxDim);
    return v;
}

// c*z*t planes, or FormatError when that is more than any file can hold.
int64_t planes(const fs::path& path, const TiffStackLayout& l) {
    const auto ct = mulChecked(l.c, l.z);
    const auto n = ct ? mulChecked(*ct, l.t) : std::nullopt;
    if (!n || *n > kMaxDim) fail<FormatError>(path, "{}: {} planes is too many", l.found, l.kind);
    return *n;
}

std::optional<TiffStackLayout> imageJ(const fs::path& path, std::string_view desc, int64_t pages,
                                      int spp) {
    std::map<std::string, std::string> kv;
    size_t at = 0;
    while (at < desc.size()) {
        size_t nl = desc.find('\n', at);
        if (nl == std::string_view::npos) nl = desc.size();
        const std::string_view line = desc.substr(at, nl - at);
        const size_t eq = line.find('=');
        if (eq != std::string_view::npos)
            kv[std::string(line.substr(0, eq))] = std::string(line.substr(eq + 1));
        at = nl + 1;
    }
    TiffStackLayout l;
    l.kind = "ImageJ hyperstack";
    const bool any = kv.count("channels") || kv.count("slices") || kv.count("frames");
    if (kv.count("channels")) l.c = count(path, "ImageJ description", "channels", kv["channels"]);
    if (kv.count("slices")) l.z = count(path, "ImageJ description", "slices", kv["slices"]);
    if (kv.count("frames")) l.t = count(path, "ImageJ description", "frames", kv["frames"]);
    std::optional<int64_t> images;
    if (kv.count("images")) images = count(path, "ImageJ description", "images", kv["images"]);
    if (!any) l.z = images.value_or(pages);  // a plain ImageJ stack: one image per z
    l.found = fmt::format("ImageJ description channels={} slices={} frames={}", l.c, l.z, l.t);
    if (images) l.found += fmt::format(" images={}", *images);
    if (kv.count("order") && kv["order"] != "czt")
        fail<FormatError>(path, "{} order={}: only czt (the order ImageJ writes) is read", l.found,
                          kv["order"]);
    const int64_t n = planes(path, l);
    if (l.c > 1 && spp > 1)
        fail<FormatError>(path, "{} with {} samples per pixel: channels cannot be told apart",
                          l.found, spp);
    if ((images && *images != n) || pages != n)
        fail<FormatError>(path,
                          "{} means {} images, but the file has {} pages: the layout cannot be "
                          "told",
                          l.found, n, pages);
    return l;
}

// ---- OME-XML ----

struct OmeParse {
    int depth = 0;
    bool inImage = false, inPixels = false, done = false, inTiffData = false;
    int images = 0;
    std::map<std::string, std::string> pixels;
    std::vector<std::map<std::string, std::string>> channels, tiffData;
    XML_Parser parser = nullptr;
};

std::string_view localName(const XML_Char* name) {
    std::string_view n(name);
    const size_t colon = n.rfind(':');
    return colon == std::string_view::npos ? n : n.substr(colon + 1);
}

std::map<std::string, std::string> attributes(const XML_Char** a) {
    std::map<std::string, std::string> m;
    for (; a && a[0] && a[1]; a += 2) m[std::string(localName(a[0]))] = a[1];
    return m;
}

extern "C" void omeStart(void* user, const XML_Char* name, const XML_Char** atts) {
    auto& p = *static_cast<OmeParse*>(user);
    const std::string_view n = localName(name);
    if (p.done) return;
    if (n == "Image") {
        ++p.images;
        p.inImage = true;
    } else if (n == "Pixels" && p.inImage) {
        p.inPixels = true;
        p.pixels = attributes(atts);
    } else if (p.inPixels && n == "Channel") {
        p.channels.push_back(attributes(atts));
    } else if (p.inPixels && n == "TiffData") {
        p.tiffData.push_back(attributes(atts));
        p.inTiffData = true;
    } else if (p.inTiffData && n == "UUID") {
        auto u = attributes(atts);
        if (u.count("FileName")) p.tiffData.back()["FileName"] = u["FileName"];
    }
}

extern "C" void omeEnd(void* user, const XML_Char* name) {
    auto& p = *static_cast<OmeParse*>(user);
    const std::string_view n = localName(name);
    if (n == "TiffData") p.inTiffData = false;
    if (n == "Pixels" && p.inPixels) {
        p.inPixels = false;
        p.done = true;  // the first image's pixels are what is read
    }
    if (n == "Image") p.inImage = false;
}

std::optional<TiffStackLayout> ome(const fs::path& path, std::string_view desc, int64_t pages,
                                   int spp, int64_t width, int64_t height) {
    OmeParse p;
    XML_Parser parser = XML_ParserCreate(nullptr);
    if (!parser) throw std::bad_alloc();
    p.parser = parser;
    XML_SetUserData(parser, &p);
    XML_SetElementHandler(parser, omeStart, omeEnd);
    const bool ok = desc.size() < (size_t(1) << 30) &&
                    XML_Parse(parser, desc.data(), int(desc.size()), 1) != XML_STATUS_ERROR;
    const std::string err = ok ? "" : XML_ErrorString(XML_GetErrorCode(parser));
    const auto line = XML_GetCurrentLineNumber(parser);
    XML_ParserFree(parser);
    if (!ok)
        fail<FormatError>(path, "OME-XML description is not valid XML: {} (line {})", err, line);
    if (!p.done) fail<FormatError>(path, "OME-XML description without an Image's Pixels");
    auto& px = p.pixels;
    auto need = [&](const char* key) {
        if (!px.count(key)) fail<FormatError>(path, "OME-XML Pixels without {}", key);
        return count(path, "OME-XML Pixels", key, px[key]);
    };
    TiffStackLayout l;
    l.kind = "OME-TIFF";
    const int64_t sizeX = need("SizeX"), sizeY = need("SizeY");
    const int64_t sizeC = need("SizeC");
    l.z = need("SizeZ");
    l.t = need("SizeT");
    const std::string order = px.count("DimensionOrder") ? px["DimensionOrder"] : "";
    l.found = fmt::format("OME-XML SizeC={} SizeZ={} SizeT={} DimensionOrder={}", sizeC, l.z, l.t,
                          order.empty() ? "(none)" : order);
    if (p.images > 1) l.found += fmt::format(" (first of {} images)", p.images);
    const bool orderOk =
        order.size() == 5 && order.substr(0, 2) == "XY" && order.find('C') != std::string::npos &&
        order.find('Z') != std::string::npos && order.find('T') != std::string::npos;
    if (!orderOk) fail<FormatError>(path, "{}: DimensionOrder is not XY and C, Z, T", l.found);
    l.order = {order[2], order[3], order[4]};
    if (sizeX != width || sizeY != height)
        fail<FormatError>(path, "{}: SizeX={} SizeY={}, but the pages are {}x{}", l.found, sizeX,
                          sizeY, width, height);
    // SizeC counts samples: an RGB plane is one page of 3 samples.
    if (spp > 1 && sizeC != spp)
        fail<FormatError>(path, "{} with {} samples per pixel: the channels cannot be told apart",
                          l.found, spp);
    l.c = spp > 1 ? 1 : sizeC;
    const int64_t n = planes(path, l);
    // Every plane is one page of this file (TiffData naming other files is refused below), so
    // the page count bounds every count here before a list is sized by one.
    if (p.tiffData.empty() ? pages != n : n > pages)
        fail<FormatError>(path, "{} means {} pages, but the file has {}: the layout cannot be told",
                          l.found, n, pages);
    if (spp == 1) {
        for (size_t k = 0; k < size_t(l.c); ++k) {
            std::string name;
            std::optional<std::array<uint8_t, 3>> colour;
            if (k < p.channels.size()) {
                auto& ch = p.channels[k];
                if (ch.count("Name")) name = ch["Name"];
                if (ch.count("Color")) {
                    char* end = nullptr;
                    const long long v = std::strtoll(ch["Color"].c_str(), &end, 10);
                    if (end != ch["Color"].c_str() && *end == '\0' && v >= INT32_MIN &&
                        v <= UINT32_MAX) {
                        const uint32_t rgba = uint32_t(int64_t(v));  // signed RGBA, R high
                        colour = std::array<uint8_t, 3>{uint8_t(rgba >> 24), uint8_t(rgba >> 16),
                                                        uint8_t(rgba >> 8)};
                    }
                }
            }
            l.names.push_back(name);
            l.colours.push_back(colour);
        }
    }
    // Physical sizes (default unit: micrometres). One that is given must be a length: a size
    // left out beside given ones would make voxels of a made-up shape.
    std::array<double, 3> mm{1.0, 1.0, 1.0};
    bool any = false;
    const char* axes[3] = {"X", "Y", "Z"};
    for (int a = 0; a < 3; ++a) {
        const std::string key = std::string("PhysicalSize") + axes[a];
        if (!px.count(key)) continue;
        const std::string& text = px[key];
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const std::string unitName = px.count(key + "Unit") ? px[key + "Unit"] : "\xC2\xB5m";
        const auto unit = lengthUnitMm(unitName);
        if (text.empty() || end == text.c_str() || *end != '\0' || !std::isfinite(v) || !(v > 0))
            fail<FormatError>(path, "OME-XML Pixels {}='{}' is not a size above 0", key, text);
        if (!unit)
            fail<FormatError>(path, "OME-XML Pixels {}Unit='{}' is not a unit of length", key,
                              unitName);
        mm[size_t(a)] = v * *unit;
        any = true;
    }
    if (any) l.spacingMm = mm;
    if (p.tiffData.empty()) return l;
    // TiffData: runs of planes (in DimensionOrder) stored from page IFD on.
    l.planePage.assign(size_t(n), -1);
    const std::string self = path.filename().string();
    for (auto& td : p.tiffData) {
        if (td.count("FileName") && td["FileName"] != self)
            fail<FormatError>(path, "{}: planes stored in another file ({}) are not read", l.found,
                              td["FileName"]);
        auto num = [&](const char* key, int64_t dflt) {
            if (!td.count(key)) return dflt;
            char* end = nullptr;
            const long long v = std::strtoll(td[key].c_str(), &end, 10);
            if (end == td[key].c_str() || *end != '\0' || v < 0 || v > kMaxDim)
                fail<FormatError>(path, "OME-XML TiffData {}='{}' is not a count", key, td[key]);
            return int64_t(v);
        };
        const int64_t ifd = num("IFD", 0);
        const int64_t fc = num("FirstC", 0), fz = num("FirstZ", 0), ft = num("FirstT", 0);
        if (fc >= l.c || fz >= l.z || ft >= l.t)
            fail<FormatError>(path, "{}: TiffData FirstC={} FirstZ={} FirstT={} is outside it",
                              l.found, fc, fz, ft);
        TiffStackLayout probe = l;
        probe.planePage.clear();
        probe.first = 0;
        const int64_t start = probe.page(fc, fz, ft);
        const int64_t planeCount = num("PlaneCount", td.count("IFD") ? 1 : n - start);
        if (planeCount > n - start || ifd > pages || planeCount > pages - ifd)
            fail<FormatError>(path,
                              "{}: TiffData IFD={} PlaneCount={} does not fit {} planes in {} "
                              "pages",
                              l.found, ifd, planeCount, n, pages);
        for (int64_t k = 0; k < planeCount; ++k) l.planePage[size_t(start + k)] = ifd + k;
    }
    for (int64_t k = 0; k < n; ++k)
        if (l.planePage[size_t(k)] < 0)
            fail<FormatError>(path, "{}: no TiffData says which page holds plane {} of {}", l.found,
                              k, n);
    return l;
}

}  // namespace

std::optional<TiffStackLayout> tiffStackLayout(const fs::path& path, std::string_view description,
                                               int64_t pages, int spp, int64_t width,
                                               int64_t height) {
    if (description.rfind("ImageJ=", 0) == 0) return imageJ(path, description, pages, spp);
    const size_t lead = description.find_first_not_of(" \t\r\n");
    if (lead != std::string_view::npos && description.substr(lead, 1) == "<" &&
        description.find("OME") != std::string_view::npos &&
        description.find("Pixels") != std::string_view::npos)
        return ome(path, description, pages, spp, width, height);
    return std::nullopt;
}

}  // namespace voxwall::io
