// voxwall/view/ViewParams.h — how the volume is placed in front of the wall, and how the wall
// looks at it: rotation, zoom, per-axis scale, pan, projection, eye. Also the view file (--view).
//
// Frames (docs/WALLS.md "The view"):
// - Object space: normalized volume coordinates [0,1]^3 over the whole level-0 volume, x along
//   dims.x, y along dims.y, z along dims.z.
// - World space: metres, origin at the centre of the wall's canvas, x right, y UP, z out of the
//   wall towards the viewer (right-handed). The wall's active areas lie in the plane z = 0.
// - Volume transform (object -> world), applied right to left:
//     M = T(pan) * R * S(s * extent * scale) * T(-0.5, -0.5, -0.5)
//   extent = dims * spacing (physical size, so anisotropic voxels come out right), scale = the
//   extra per-axis scale, s = zoom * canvasHeight / max(extent * scale), R = Rz * Ry * Rx
//   (rotate about world x first, then y, then z, degrees, right-handed: counter-clockwise seen from
//   the positive axis), T(pan) = (pan.x * canvasWidth, pan.y * canvasHeight, pan.z * canvasHeight).
//   So ZOOM 1 = the volume's longest (scaled) physical edge spans exactly the canvas height,
//   centred on the canvas, whatever the rotation; at rotation 0 object x points right, y up, z
//   towards the viewer.
// - Orthographic: parallel projection along -z of the canvas rectangle (the paper's glOrtho of
//   the whole wall). Perspective: an eye at `eye` (world metres; default (0, 0, viewing
//   distance)) looking along -z; each tile sees the off-axis frustum through its own rectangle.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace voxwall::view {

enum class Projection { Orthographic, Perspective };

const char* projectionName(Projection p);
/// "ortho"/"orthographic" or "perspective"/"persp"; nullopt otherwise.
std::optional<Projection> parseProjection(const std::string& text);

struct ViewParams {
    glm::dvec3 rotateDeg{0.0};  ///< degrees about world x, then y, then z
    double zoom = 1.0;          ///< > 0; 1 = longest edge spans the canvas height
    glm::dvec3 scale{1.0};      ///< extra per-axis scale of the volume (object axes), > 0
    glm::dvec3 pan{0.0};        ///< x: canvas widths, y: canvas heights (up), z: canvas heights
    Projection projection = Projection::Orthographic;
    std::optional<glm::dvec3> eye;  ///< perspective eye, world metres; z > 0
    /// A multichannel store's channels shown (indices 0..15, ascending, no repeats) and their
    /// blend ("additive" | "max"), as --channels and --blend set them (flags override these).
    std::optional<std::vector<int>> channels;
    std::optional<std::string> blend;

    /// ValueError naming `where` if a value is out of range (zoom <= 0, scale <= 0, ...).
    void validate(const std::string& where) const;

    nlohmann::json toJson() const;
    /// Keys: rotate [3], zoom, scale [3], pan [2 or 3], projection, eye [3], channels [K...],
    /// blend; all optional.
    static ViewParams fromJson(const nlohmann::json& j, const std::filesystem::path& where);
    static ViewParams load(const std::filesystem::path& path);
    bool operator==(const ViewParams&) const = default;
};

}  // namespace voxwall::view
