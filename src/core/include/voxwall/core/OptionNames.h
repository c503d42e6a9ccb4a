// voxwall/core/OptionNames.h — how a library's message names one of its caller's options.
//
// Libraries do not know the command line. A message about an option names it by the field that
// holds it, in backquotes: "`volume` 5 out of range" for ReaderOptions::volume, "`scale` 3: ..."
// for a render's scale. The front end that fills those fields from its own flags installs their
// names once (app: `volume` -> --volume, per command), and whatever prints an error to the user
// passes its text through withOptionNames(), so that the user reads "--volume 5 out of range".
// A field the front end did not name stays as it is, backquotes and all.
#pragma once

#include <map>
#include <string>
#include <string_view>

namespace voxwall {

/// Field name (without backquotes) -> what the user knows it as ("volume" -> "--volume").
/// Installed once, before any thread that may print an error starts.
void setOptionNames(std::map<std::string, std::string, std::less<>> names);

/// `message` with every "`field`" of an installed field replaced by its name.
std::string withOptionNames(std::string_view message);

}  // namespace voxwall
