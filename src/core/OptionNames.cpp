// OptionNames: the front end's names for the fields libraries name in their messages.
#include "voxwall/core/OptionNames.h"

namespace voxwall {

namespace {

std::map<std::string, std::string, std::less<>>& installed() {
    static std::map<std::string, std::string, std::less<>> names;
    return names;
}

}  // namespace

void setOptionNames(std::map<std::string, std::string, std::less<>> names) {
    installed() = std::move(names);
}

std::string withOptionNames(std::string_view message) {
    const auto& names = installed();
    std::string out;
    out.reserve(message.size());
    size_t i = 0;
    while (i < message.size()) {
        const size_t open = message.find('`', i);
        if (open == std::string_view::npos) break;
        const size_t close = message.find('`', open + 1);
        if (close == std::string_view::npos) break;
        out.append(message, i, open - i);
        const auto it = names.find(message.substr(open + 1, close - open - 1));
        if (it != names.end()) {
            out += it->second;
            i = close + 1;
        } else {
            out += '`';  // not a field: keep it, and look for one from the next backquote on
            i = open + 1;
        }
    }
    out.append(message, i);
    return out;
}

}  // namespace voxwall
