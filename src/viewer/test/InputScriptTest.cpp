// InputScript: parsing, drags expanded one move per frame, waits, errors.
#include <gtest/gtest.h>

#include "voxwall/core/Error.h"
#include "voxwall/viewer/InputScript.h"

using voxwall::viewer::InputEvent;
using voxwall::viewer::InputScript;

TEST(InputScript, DragIsPressMovesRelease) {
    auto s = InputScript::fromJson(nlohmann::json::parse(R"({"events": [
        {"type": "drag", "from": [0.2, 0.5], "to": [0.6, 0.5], "frames": 4},
        {"type": "key", "key": "m"}]})"),
                                   "test");
    InputScript::Status st;
    auto e = s.poll(0, st);
    ASSERT_EQ(e.size(), 2u);
    EXPECT_EQ(e[0].kind, InputEvent::Kind::Press);
    EXPECT_DOUBLE_EQ(e[0].pos.x, 0.2);
    EXPECT_EQ(e[1].kind, InputEvent::Kind::Move);
    EXPECT_DOUBLE_EQ(e[1].pos.x, 0.3);
    EXPECT_EQ(s.poll(0.01, st).size(), 1u);
    EXPECT_EQ(s.poll(0.02, st).size(), 1u);
    e = s.poll(0.03, st);
    ASSERT_EQ(e.size(), 2u);
    EXPECT_EQ(e[0].kind, InputEvent::Kind::Move);
    EXPECT_DOUBLE_EQ(e[0].pos.x, 0.6);
    EXPECT_EQ(e[1].kind, InputEvent::Kind::Release);
    e = s.poll(0.04, st);  // the key comes in the next frame, after the release was handled
    ASSERT_EQ(e.size(), 1u);
    EXPECT_EQ(e[0].kind, InputEvent::Kind::Key);
    EXPECT_EQ(e[0].key, 'm');
    EXPECT_TRUE(s.finished());
}

TEST(InputScript, AfterAndWait) {
    auto s = InputScript::fromJson(nlohmann::json::parse(R"([
        {"type": "wheel", "notches": 2, "after": 0.5},
        {"type": "wait", "until": "idle", "timeout": 5},
        {"type": "quit"}])"),
                                   "test");
    InputScript::Status st;
    EXPECT_TRUE(s.poll(0, st).empty());
    EXPECT_TRUE(s.poll(0.4, st).empty());
    auto e = s.poll(0.5, st);
    ASSERT_EQ(e.size(), 1u);
    EXPECT_DOUBLE_EQ(e[0].wheel, 2);
    st.refined = true;
    EXPECT_TRUE(s.poll(1, st).empty());  // idle, not just refined
    st.idle = true;
    e = s.poll(1.1, st);
    ASSERT_EQ(e.size(), 1u);
    EXPECT_EQ(e[0].kind, InputEvent::Kind::Quit);
}

TEST(InputScript, WaitTimesOut) {
    auto s =
        InputScript::fromJson(nlohmann::json::parse(R"([{"type": "wait", "timeout": 1}])"), "test");
    InputScript::Status st;
    EXPECT_TRUE(s.poll(0, st).empty());
    EXPECT_THROW(s.poll(2, st), voxwall::RuntimeError);
}

TEST(InputScript, BadEventsNameTheEvent) {
    for (const char* bad :
         {R"([{"type": "jump"}])", R"([{"type": "drag", "from": [1], "to": [0, 0]}])",
          R"([{"type": "key", "key": "ab"}])", R"([{"type": "wait", "until": "never"}])",
          R"({"events": 3})",
          R"([{"type": "drag", "button": "middle", "from": [0,0], "to": [1,1]}])"}) {
        try {
            InputScript::fromJson(nlohmann::json::parse(bad), "s.json");
            ADD_FAILURE() << bad;
        } catch (const voxwall::FormatError& e) {
            EXPECT_NE(std::string(e.what()).find("s.json"), std::string::npos) << e.what();
        }
    }
}
