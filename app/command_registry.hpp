// Subcommands of the single `proxbase` executable register themselves here, one cmd_*.cpp file
// per command group, so each module's commands live beside each other without a central list.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace proxbase::app {

// Adds a subcommand (and its callback) to the root app. Called once at start-up.
using CommandAdder = std::function<void(CLI::App& root)>;

std::vector<CommandAdder>& command_adders();

struct CommandRegistrar {
  explicit CommandRegistrar(CommandAdder adder) { command_adders().push_back(std::move(adder)); }
};

// Exit code a subcommand wants the process to end with (set by its callback).
int& exit_code();

}  // namespace proxbase::app
