// app/Command.h — how subcommands plug into `voxwall`.
//
// A commands/<Name>Command.cpp defines a static CommandRegistration whose setup() adds a CLI11
// subcommand and returns the function to run when it is chosen. main() builds the app from all
// registrations (sorted by name), parses, runs the chosen one, and turns errors into one line.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "voxwall/core/Vec3.h"

namespace voxwall::app {

using CommandRun = std::function<int()>;
using CommandSetup = std::function<CommandRun(CLI::App& parent)>;

struct CommandRegistration {
    CommandRegistration(std::string name, CommandSetup setup);
};

struct RegisteredCommand {
    std::string name;
    CommandSetup setup;
};
std::vector<RegisteredCommand>& commandRegistry();

/// Parses "a,b,c" into exactly n numbers; ValueError naming the option otherwise.
std::vector<double> parseList(const std::string& option, const std::string& text, size_t n);

/// Parses n (2 or 3) positive integer extents "X,Y[,Z]"; a missing Z is 0. ValueError otherwise.
Vec3i parseDims(const std::string& option, const std::string& text, size_t n);

/// Installs, for `command`, the flags that set the fields libraries name in their messages
/// (core/OptionNames.h: `volume` -> --volume; `channels` is convert's --channel and the
/// viewing commands' --channels), so that every error line names the user's flag.
void installFlagNames(const std::string& command);

}  // namespace voxwall::app
