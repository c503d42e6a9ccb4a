// FlagNames: the command-line flag behind each field that libraries name in their messages.
#include <map>
#include <string>

#include "Command.h"
#include "voxwall/core/OptionNames.h"

namespace voxwall::app {

void installFlagNames(const std::string& command) {
    std::map<std::string, std::string, std::less<>> flags{
        // io::ReaderOptions (convert)
        {"format", "--format"},
        {"dims", "--dims"},
        {"type", "--type"},
        {"bigEndian", "--big-endian"},
        {"headerBytes", "--header-bytes"},
        {"window", "--window"},
        {"volume", "--volume"},
        {"time", "--time"},
        {"series", "--series"},
        {"scaleLevel", "--scale-level"},
        // store::ConvertOptions and StoreOutput (convert)
        {"levels", "--levels"},
        {"depth", "--depth"},
        {"zstdLevel", "--zstd-level"},
        {"background", "--background"},
        {"threads", "--threads"},
        {"threshold", "--threshold"},
        {"replace", "--force"},
        // the job and the node (render, view, plan, demo)
        {"wall", "--wall"},
        {"view", "--view"},
        {"scale", "--scale"},
        {"tiles", "--tiles"},
        {"blend", "--blend"},
        {"windowed", "--windowed"},
        {"remote", "--remote"},
    };
    // A reader's channels are convert's --channel K[,K...]; a job's shown channels --channels.
    flags["channels"] = command == "convert" ? "--channel" : "--channels";
    setOptionNames(std::move(flags));
}

}  // namespace voxwall::app
