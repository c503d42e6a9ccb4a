// Interaction.cpp — events to view changes and key actions.
#include "voxwall/viewer/Interaction.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "voxwall/render/TransferFunction.h"

namespace voxwall::viewer {

namespace {

glm::dvec2 wallPos(GLFWwindow* win, double x, double y, double wallFraction) {
    int ww = 1, wh = 1;
    glfwGetWindowSize(win, &ww, &wh);
    return {x / std::max(1, ww), y / std::max(1.0, wh * wallFraction)};
}

Interaction& self(GLFWwindow* win) {
    return *static_cast<Interaction*>(glfwGetWindowUserPointer(win));
}

}  // namespace

Interaction::Interaction(view::ViewParams v, render::RenderParams p, const std::string& tf,
                         double settle, bool hudOn, bool overlayOn)
    : view(v),
      initialView(v),
      params(p),
      tfNames(render::TransferFunction::presetNames()),
      settleMs(settle),
      hud(hudOn),
      levelOverlay(overlayOn),
      mTrackball(v.rotateDeg) {
    const auto it = std::find(tfNames.begin(), tfNames.end(), tf);
    if (it == tfNames.end()) {
        tfNames.insert(tfNames.begin(), tf);  // a file: first in the cycle
        tfIndex = 0;
    } else {
        tfIndex = size_t(it - tfNames.begin());
    }
}

void Interaction::attach(display::GlfwWindow& window, double wallFraction) {
    mWallFraction = wallFraction;
    GLFWwindow* w = window.handle();
    glfwSetWindowUserPointer(w, this);
    glfwSetCursorPosCallback(w, [](GLFWwindow* win, double x, double y) {
        auto& in = self(win);
        InputEvent e;
        e.kind = InputEvent::Kind::Move;
        e.pos = wallPos(win, x, y, in.mWallFraction);
        in.mPending.push_back(e);
    });
    glfwSetMouseButtonCallback(w, [](GLFWwindow* win, int button, int action, int) {
        if (button != GLFW_MOUSE_BUTTON_LEFT && button != GLFW_MOUSE_BUTTON_RIGHT) return;
        auto& in = self(win);
        double x = 0, y = 0;
        glfwGetCursorPos(win, &x, &y);
        InputEvent e;
        e.kind = action == GLFW_PRESS ? InputEvent::Kind::Press : InputEvent::Kind::Release;
        e.button =
            button == GLFW_MOUSE_BUTTON_LEFT ? InputEvent::Button::Left : InputEvent::Button::Right;
        e.pos = wallPos(win, x, y, in.mWallFraction);
        in.mPending.push_back(e);
    });
    glfwSetScrollCallback(w, [](GLFWwindow* win, double, double dy) {
        InputEvent e;
        e.kind = InputEvent::Kind::Wheel;
        e.wheel = dy;
        self(win).mPending.push_back(e);
    });
    glfwSetKeyCallback(w, [](GLFWwindow* win, int key, int, int action, int) {
        if (action != GLFW_PRESS) return;
        InputEvent e;
        e.kind = InputEvent::Kind::Key;
        if (key >= GLFW_KEY_A && key <= GLFW_KEY_Z)
            e.key = char('a' + (key - GLFW_KEY_A));
        else if (key >= GLFW_KEY_0 && key <= GLFW_KEY_9)
            e.key = char('0' + (key - GLFW_KEY_0));
        else if (key == GLFW_KEY_ESCAPE)
            e.key = 'q';
        else
            return;
        self(win).mPending.push_back(e);
    });
}

std::vector<InputEvent> Interaction::takePending() {
    std::vector<InputEvent> out(mPending.begin(), mPending.end());
    mPending.clear();
    return out;
}

void Interaction::moved(double nowMs, Changes& c) {
    c.began = c.began || !interacting;
    interacting = true;
    lastChangeMs = nowMs;
    c.view = true;
}

Interaction::Changes Interaction::apply(const InputEvent& e, double nowMs, double aspect,
                                        int frame) {
    using K = InputEvent::Kind;
    Changes c;
    auto ball = [&](glm::dvec2 p) { return glm::dvec2((2 * p.x - 1) * aspect, 1 - 2 * p.y); };
    switch (e.kind) {
        case K::Press:
            dragging = true;
            mMovedInDrag = false;
            mDragButton = e.button;
            mLastPos = e.pos;
            break;
        case K::Move:
            if (dragging && e.pos != mLastPos) {
                if (mDragButton == InputEvent::Button::Left) {
                    mTrackball.drag(ball(mLastPos), ball(e.pos));
                    view.rotateDeg = mTrackball.eulerDeg();
                } else {
                    // Pan in canvas widths / heights (y up): the window shows the whole canvas.
                    view.pan.x += e.pos.x - mLastPos.x;
                    view.pan.y -= e.pos.y - mLastPos.y;
                }
                mLastPos = e.pos;
                mMovedInDrag = true;
                moved(nowMs, c);
            }
            break;
        case K::Release:
            if (dragging) {
                dragging = false;
                // Released: refine now rather than after the wheel's settle time.
                if (mMovedInDrag) lastChangeMs = nowMs - settleMs;
            }
            break;
        case K::Wheel:
            if (e.wheel != 0) {
                view.zoom = std::clamp(view.zoom * std::pow(1.15, e.wheel), 1e-3, 1e3);
                moved(nowMs, c);
            }
            break;
        case K::Key:
            onKey(e.key, nowMs, frame, c);
            break;
        case K::Screenshot:
            screenshots.emplace_back(e.file, e.window);
            break;
        case K::Quit:
            quit = true;
            break;
    }
    return c;
}

void Interaction::onKey(char key, double nowMs, int frame, Changes& c) {
    using render::Method;
    using render::Mode;
    switch (key) {
        case 't':
            tfIndex = (tfIndex + 1) % tfNames.size();
            c.tf = true;
            break;
        case 'm':
            params.method = params.method == Method::Slice ? Method::Raycast : Method::Slice;
            c.params = true;
            break;
        case 'o':
            params.mode = params.mode == Mode::Composite ? Mode::Mip
                          : params.mode == Mode::Mip     ? Mode::Iso
                                                         : Mode::Composite;
            c.params = true;
            break;
        case 'l':
            levelOverlay = !levelOverlay;
            c.display = true;
            break;
        case 'h':
            hud = !hud;
            c.display = true;
            break;
        case 's':
            screenshots.emplace_back(fmt::format("voxwall-view-{:04d}.png", frame), false);
            break;
        case 'r':
            view = initialView;
            mTrackball.reset(initialView.rotateDeg);
            moved(nowMs, c);
            lastChangeMs -= settleMs;  // a reset is a finished interaction
            break;
        case 'q':
            quit = true;
            break;
        case 'c':
            if (channelCount <= 0) return;
            channels.active = (channels.active + 1) % channelCount;
            c.channels = true;
            break;
        case 'v':
            if (channelCount <= 0) return;
            channels.visible ^= 1u << channels.active;
            c.channels = true;
            break;
        case 'b':
            if (channelCount <= 0) return;
            channels.blend = channels.blend == render::ChannelBlend::Additive
                                 ? render::ChannelBlend::Max
                                 : render::ChannelBlend::Additive;
            c.channels = true;
            break;
        default:
            if (key >= '1' && key <= '9' && key - '1' < channelCount) {
                const int k = key - '1';
                channels.visible ^= 1u << k;
                channels.active = k;
                c.channels = true;
                break;
            }
            return;
    }
    c.key = true;
}

Interaction::Changes Interaction::jumpTo(const view::ViewParams& v, double nowMs) {
    Changes c;
    view = v;
    mTrackball.reset(v.rotateDeg);
    moved(nowMs, c);
    lastChangeMs -= settleMs;
    return c;
}

nlohmann::json Interaction::keyState(char key) const {
    nlohmann::json j{{"key", std::string(1, key)},
                     {"tf", tfName()},
                     {"method", render::methodName(params.method)},
                     {"mode", render::modeName(params.mode)},
                     {"overlay", levelOverlay},
                     {"hud", hud}};
    if (channelCount > 0) {
        nlohmann::json shown = nlohmann::json::array();
        for (int k = 0; k < channelCount; ++k)
            if (channels.shown(k)) shown.push_back(k);
        j["channels"] = std::move(shown);
        j["active"] = channels.active;
        j["blend"] = render::blendName(channels.blend);
    }
    return j;
}

}  // namespace voxwall::viewer
