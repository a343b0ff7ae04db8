// The `cemrrl` front-end's subcommands. Each command lives in its own cmd_*.cc and
// registers itself at static-initialisation time (the files are compiled into the
// executable, so none is dropped by the linker):
//   static const CommandRegistrar kReg{"eval", "Evaluate a policy", &SetUp, "cemrrl eval ..."};
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace cemrrl::deploy {

// Adds the subcommand's options to `sub` and returns the function to run when it is
// chosen; that function returns the process exit code (0 ok, 1 runtime failure, 2 bad
// configuration / input).
using CommandSetUp = std::function<std::function<int()>(CLI::App* sub)>;

struct CommandInfo {
  std::string name;
  std::string description;
  CommandSetUp set_up;
  std::string example;  // one command line, the last line of its --help
};

std::vector<CommandInfo>& Commands();

struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string description, CommandSetUp set_up,
                   std::string example) {
    Commands().push_back(
        {std::move(name), std::move(description), std::move(set_up), std::move(example)});
  }
};

}  // namespace cemrrl::deploy
